/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialPhantomScene.h"

#include "itkCurveFiducialPhantomDistractors.h"

#include <cmath>

namespace itk
{
namespace CurveFiducialPhantomDetail
{
Palette
PaletteFor(CurveFiducialPhantomGenerator::Modality modality)
{
  if (modality == CurveFiducialPhantomGenerator::Modality::CT)
  {
    return { -1000, 40, 120, 300, 1400, 1000, 3000 };
  }
  return { 0, 300, 0, 600, 150, 900, 0 };
}

/** The grid and the pattern's constants of the scene. */
PhantomScene
SceneGrid(const CurveFiducialPhantomGenerator & g)
{
  PhantomScene s;
  s.D = cfr::NearestRotation(g.GetDirection());
  s.origin = g.GetOrigin();
  s.deviceFromImage = g.GetImageFromDevice().Inverse();
  s.sx = g.GetSpacing()[0];
  s.sy = g.GetSpacing()[1];
  s.sliceSpacing = g.GetSpacing()[2];
  s.T = g.GetSliceThickness() > 0 ? g.GetSliceThickness() : g.GetSpacing()[2];
  s.pattern = &g.GetPattern();
  s.tubeRadius = 0.5 * g.GetPattern().GetTubeDiameter();
  s.halfDiagonal = 0.5 * std::sqrt(s.sx * s.sx + s.sy * s.sy + s.T * s.T);
  s.u = s.D.col(0);
  s.v = s.D.col(1);
  s.n = s.D.col(2);
  s.palette = PaletteFor(g.GetModality());
  s.marker = g.GetMarkerIntensity();
  s.nx = g.GetSize()[0];
  s.ny = g.GetSize()[1];
  s.ns = g.GetSupersampling();
  s.nt = std::max(1u, unsigned(std::lround(s.ns * s.T / std::min(s.sx, s.sy))));
  s.noise = g.GetNoiseSigma();
  s.rician = g.GetModality() == CurveFiducialPhantomGenerator::Modality::MR;
  s.seed = g.GetSeed();
  s.fiducials = g.GetFiducials();
  return s;
}

namespace
{
/** Curve samples, about a quarter of the smallest voxel dimension apart, and the device's radius. */
void
SampleCurves(const cfr::RigidTransform & imageFromDevice, PhantomScene & s)
{
  s.step = 0.25 * std::min({ s.sx, s.sy, s.T });
  s.samples.assign(s.pattern->size(), {});
  for (std::size_t f = 0; f < s.pattern->size(); ++f)
  {
    const cfr::FiducialCurve & c = s.pattern->Curve(f);
    for (double t = c.GetS0();;)
    {
      const cfr::Vector3 x = c.Position(t);
      s.samples[f].push_back({ t, x, imageFromDevice(x) });
      s.deviceRadius = std::max(s.deviceRadius, (x - s.center).norm());
      if (t >= c.GetS1())
      {
        break;
      }
      t = std::min(c.GetS1(), t + s.step / std::max(1e-9, c.Tangent(t).norm()));
    }
  }
}

/** A cylinder if every sample lies at one distance from a common axis (a helix's axis, or the
 * direction shared by all the lines); else nothing. */
DeviceSolid
CylinderBody(const PhantomScene & s)
{
  DeviceSolid  body;
  bool         found = false;
  cfr::Vector3 axisPoint = cfr::Vector3::Zero(), axis = cfr::Vector3::UnitZ();
  for (std::size_t f = 0; f < s.pattern->size() && !found; ++f)
  {
    if (s.pattern->Curve(f).GetKind() == cfr::FiducialCurve::Kind::Helix)
    {
      axisPoint = s.pattern->Curve(f).GetPoint();
      axis = s.pattern->Curve(f).GetDirection();
      found = true;
    }
  }
  if (!found)
  {
    return body;
  }
  double rmin = 1e300, rmax = 0, zmin = 1e300, zmax = -1e300;
  for (const auto & list : s.samples)
  {
    for (const CurveSample & cs : list)
    {
      const cfr::Vector3 d = cs.device - axisPoint;
      const double       z = d.dot(axis);
      const double       rho = (d - z * axis).norm();
      rmin = std::min(rmin, rho);
      rmax = std::max(rmax, rho);
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
  }
  if (rmax - rmin < 1e-6 * std::max(1.0, rmax) && rmin > s.tubeRadius)
  {
    body.kind = DeviceSolid::Cylinder;
    body.point = axisPoint;
    body.axis = axis;
    body.radius = rmin - s.tubeRadius;
    body.z0 = zmin;
    body.z1 = zmax;
  }
  return body;
}

/** The box of the fiducials shrunk by the tube radius, if that leaves a box. */
DeviceSolid
BoxBody(const PhantomScene & s)
{
  DeviceSolid  body;
  cfr::Vector3 lo = cfr::Vector3::Constant(1e300), hi = -lo;
  for (const auto & list : s.samples)
  {
    for (const CurveSample & cs : list)
    {
      lo = lo.cwiseMin(cs.device);
      hi = hi.cwiseMax(cs.device);
    }
  }
  const cfr::Vector3 half = (0.5 * (hi - lo)).array() - s.tubeRadius;
  if ((half.array() > s.tubeRadius).all())
  {
    body.kind = DeviceSolid::Box;
    body.point = 0.5 * (lo + hi);
    body.half = half;
  }
  return body;
}

/** The scene's solids in order of precedence: tissue, distractors (outer then inner), device. */
void
CollectSolids(bool tissue, PhantomScene & s)
{
  if (tissue)
  {
    s.solids.push_back({ Solid::Tissue, Ellipsoid(), s.palette.tissue, s.centerImage, 0.0 });
  }
  for (const Ellipsoid & e : s.distractors)
  {
    s.solids.push_back({ Solid::Outer, e, e.value, e.center, e.BoundingRadius() });
    if (e.innerOffset > 0)
    {
      s.solids.push_back({ Solid::Inner, e, e.innerValue, e.center, e.BoundingRadius() });
    }
  }
  if (s.body.kind != DeviceSolid::None)
  {
    double r = 0;
    for (const auto & list : s.samples)
    {
      for (const CurveSample & cs : list)
      {
        r = std::max(r, (cs.device - s.center).norm());
      }
    }
    s.solids.push_back({ Solid::Device, Ellipsoid(), s.palette.plastic, s.centerImage, r });
  }
}

} // namespace

PhantomScene
BuildScene(const CurveFiducialPhantomGenerator & g)
{
  PhantomScene s = SceneGrid(g);
  s.center = g.DeviceCenter();
  SampleCurves(g.GetImageFromDevice(), s);
  if (g.GetDeviceBodyKind() == CurveFiducialPhantomGenerator::DeviceBody::Automatic)
  {
    s.body = CylinderBody(s);
    if (s.body.kind == DeviceSolid::None)
    {
      s.body = BoxBody(s);
    }
  }
  s.centerImage = g.GetImageFromDevice()(s.center);
  PlacePatient(g, s);
  PlaceStreaks(g, s);
  CollectSolids(g.GetTissue(), s);
  return s;
}
} // namespace CurveFiducialPhantomDetail
} // namespace itk
