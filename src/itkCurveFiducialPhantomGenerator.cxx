/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialPhantomGenerator.h"

#include "cfrFileUtilities.h"

#include "itkCurveFiducialTransformFile.h"

#include "itkMetaDataObject.h"
#include "itkMultiThreaderBase.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <iomanip>
#include <random>
#include <sstream>


namespace itk
{
namespace
{
[[noreturn]] void
Fail(const std::string & message)
{
  throw ExceptionObject(__FILE__, __LINE__, message, "CurveFiducialPhantomGenerator");
}

constexpr double Pi = 3.14159265358979323846;

/** Intensities of one modality. */
struct Palette
{
  double air, tissue, plastic, cancellous, cortex, calcification, metal;
};

Palette
PaletteFor(CurveFiducialPhantomGenerator::Modality modality)
{
  if (modality == CurveFiducialPhantomGenerator::Modality::CT)
  {
    return { -1000, 40, 120, 300, 1400, 1000, 3000 };
  }
  return { 0, 300, 0, 600, 150, 900, 0 };
}

/** An ellipsoid (image frame) with an optional inner ellipsoid (a shell). */
struct Ellipsoid
{
  cfr::Vector3 center;
  cfr::Matrix3 axes; // columns: unit axes
  cfr::Vector3 radii;
  double       value = 0;
  double       innerOffset = 0; // > 0: the inner ellipsoid, radii − offset, has innerValue
  double       innerValue = 0;

  // A lower bound on the distance to the surface, signed (negative inside): the scaled
  // function is 1-Lipschitz, so it never overstates how far a boundary is.
  static double
  Signed(const cfr::Vector3 & local, const cfr::Vector3 & radii)
  {
    return (local.cwiseQuotient(radii).norm() - 1.0) * radii.minCoeff();
  }
  double
  BoundingRadius() const
  {
    return radii.maxCoeff();
  }
};

/** A metal piece's streaks: straight bands through it across the slices of its slab. */
struct MetalStreaks
{
  struct Band
  {
    cfr::Vector3 along, across; // unit, in the slice plane
    double       amplitude;     // at 30 mm from the metal; signed (bright or dark)
    double       width;         // σ of the profile across the band
  };
  cfr::Vector3      center;       // image frame
  double            radius = 0;   // of the metal piece
  double            halfSlab = 0; // the bands' slab along the slice normal
  std::vector<Band> bands;        // none in MR

  /** The streaks' value at p, a point of a slice within the slab. */
  double
  At(const cfr::Vector3 & p) const
  {
    const cfr::Vector3 d = p - center;
    double             sum = 0;
    for (const Band & b : bands)
    {
      const double e = d.dot(b.across) / b.width;
      if (std::abs(e) < 5)
      {
        sum += b.amplitude * std::exp(-0.5 * e * e) * 30.0 / (30.0 + std::abs(d.dot(b.along)));
      }
    }
    return sum;
  }
};

/** A capped cylinder or a box in the device frame. */
struct DeviceSolid
{
  enum Kind
  {
    None,
    Cylinder,
    Box
  } kind = None;
  cfr::Vector3 point = cfr::Vector3::Zero(); // cylinder: a point on the axis; box: centre
  cfr::Vector3 axis = cfr::Vector3::UnitZ();
  double       radius = 0, z0 = 0, z1 = 0;  // cylinder
  cfr::Vector3 half = cfr::Vector3::Zero(); // box

  double
  Signed(const cfr::Vector3 & x) const
  {
    if (kind == Cylinder)
    {
      const cfr::Vector3 d = x - point;
      const double       z = d.dot(axis);
      const double       rho = (d - z * axis).norm();
      return std::max(rho - radius, std::max(z0 - z, z - z1));
    }
    const cfr::Vector3 q = (x - point).cwiseAbs() - half;
    const double       outside = q.cwiseMax(0.0).norm();
    return outside > 0 ? outside : q.maxCoeff();
  }
};

/** Closest parameter on a curve to p (device frame) by Newton on (x(s) − p)·x'(s) = 0. */
double
ClosestParameter(const cfr::FiducialCurve & c, const cfr::Vector3 & p, double s, int iterations)
{
  for (int it = 0; it < iterations; ++it)
  {
    const cfr::Vector3 r = c.Position(s) - p;
    const cfr::Vector3 t = c.Tangent(s);
    double             fp = t.squaredNorm() + r.dot(c.SecondDerivative(s));
    if (!(fp > 0))
    {
      fp = t.squaredNorm();
    }
    const double next = std::min(c.GetS1(), std::max(c.GetS0(), s - r.dot(t) / fp));
    const bool   done = std::abs(next - s) * std::sqrt(t.squaredNorm()) < 1e-7;
    s = next;
    if (done)
    {
      break;
    }
  }
  return s;
}


struct CurveSample
{
  double       s;
  cfr::Vector3 device;
  cfr::Vector3 image;
};

nlohmann::json
MatrixJson(const cfr::Matrix4 & m)
{
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i)
  {
    rows.push_back({ m(i, 0), m(i, 1), m(i, 2), m(i, 3) });
  }
  return rows;
}

/** One solid of the scene, in order of precedence (a later one wins where they overlap). */
struct Solid
{
  enum Kind
  {
    Tissue,
    Outer,
    Inner,
    Device
  } kind;
  Ellipsoid    ellipsoid; // Outer, Inner
  double       value;
  cfr::Vector3 center; // of a bounding sphere (Tissue: of the elliptic cylinder)
  double       radius; // of the bounding sphere
};

/** Everything Generate renders, fixed before the first voxel: the grid, the curves sampled,
 * the solids and how voxels are sampled. The steps below fill it in order. */
struct PhantomScene
{
  // The grid.
  cfr::Matrix3 D;
  cfr::Vector3 origin, u, v, n;
  double       sx = 0, sy = 0, sliceSpacing = 0, T = 0, halfDiagonal = 0;
  std::size_t  nx = 0, ny = 0;
  // The fiducials, sampled about a quarter of the smallest voxel dimension apart.
  const cfr::FiducialPattern *          pattern = nullptr;
  cfr::RigidTransform                   deviceFromImage;
  double                                tubeRadius = 0, step = 0, marker = 0;
  std::vector<std::vector<CurveSample>> samples;
  cfr::Vector3                          center;           // the device's, device frame
  double                                deviceRadius = 0; // in-plane-independent bound: 3D radius
  // The solids.
  Palette                   palette;
  cfr::Vector3              centerImage;
  double                    tissueA = 0, tissueB = 0; // the patient's elliptic cylinder
  DeviceSolid               body;
  std::vector<Ellipsoid>    distractors; // drawn in order: bones, calcifications, bubbles, metal
  std::vector<Solid>        solids;
  std::vector<MetalStreaks> streaks;
  bool                      fiducials = true;
  // The voxels: supersampling of boundary voxels, noise.
  unsigned ns = 1, nt = 1;
  double   noise = 0;
  bool     rician = false;
  unsigned seed = 1;
};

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

/** Places the patient's distractors at random around the device, clear of the tubes. */
class DistractorPlacer
{
public:
  DistractorPlacer(const PhantomScene & s, double fovZ, unsigned seed)
    : m_Scene(s)
    , m_FovZ(fovZ)
    , m_Rng(seed)
  {}

  /** A bone: a cortical shell around a cancellous core, elongated along the slice axis. */
  Ellipsoid
  Bone()
  {
    Ellipsoid    e;
    const double phi = 2 * Pi * U(m_Rng);
    // Drawn z first: the order gcc gave a call's arguments (unspecified in C++), so a seed gives
    // the same phantom with any compiler and as before.
    const double rz = U(m_Rng), ry = U(m_Rng), rx = U(m_Rng);
    e.radii = cfr::Vector3(6 + 8 * rx, 6 + 8 * ry, 20 + 30 * rz);
    e.center = Around(m_Scene.deviceRadius + e.radii.head<2>().maxCoeff() + 4 + 15 * U(m_Rng));
    e.axes.col(0) = std::cos(phi) * m_Scene.u + std::sin(phi) * m_Scene.v;
    e.axes.col(1) = -std::sin(phi) * m_Scene.u + std::cos(phi) * m_Scene.v;
    e.axes.col(2) = m_Scene.n;
    e.value = m_Scene.palette.cortex;
    e.innerOffset = 1.5 + U(m_Rng);
    e.innerValue = m_Scene.palette.cancellous;
    return e;
  }

  /** A calcification: a sphere of about the tube's diameter, like a fiducial in one slice. */
  Ellipsoid
  Calcification()
  {
    Ellipsoid e;
    e.radii = cfr::Vector3::Constant(m_Scene.tubeRadius * (0.8 + 0.4 * U(m_Rng)));
    for (int attempt = 0; attempt < 50; ++attempt)
    {
      e.center = Around(m_Scene.deviceRadius + 3 + 20 * U(m_Rng));
      if (ClearOfTubes(e.center, e.radii[0]))
      {
        break;
      }
    }
    e.axes = cfr::Matrix3::Identity();
    e.value = m_Scene.palette.calcification;
    return e;
  }

  /** An air bubble near the device. */
  Ellipsoid
  AirBubble()
  {
    Ellipsoid e;
    e.radii = cfr::Vector3::Constant(2 + 3 * U(m_Rng));
    for (int attempt = 0; attempt < 50; ++attempt)
    {
      e.center = Around(m_Scene.deviceRadius + e.radii[0] + 2 + 8 * U(m_Rng));
      if (ClearOfTubes(e.center, e.radii[0]))
      {
        break;
      }
    }
    e.axes = cfr::Matrix3::Identity();
    e.value = m_Scene.palette.air;
    return e;
  }

private:
  // A random point at in-plane distance rho from the device's centre, anywhere along the slices.
  cfr::Vector3
  Around(double rho)
  {
    const double phi = 2 * Pi * U(m_Rng);
    return m_Scene.centerImage + rho * (std::cos(phi) * m_Scene.u + std::sin(phi) * m_Scene.v) +
           (U(m_Rng) - 0.5) * m_FovZ * m_Scene.n;
  }

  bool
  ClearOfTubes(const cfr::Vector3 & p, double radius) const
  {
    const cfr::Vector3 q = m_Scene.deviceFromImage(p);
    for (const auto & list : m_Scene.samples)
    {
      for (const CurveSample & cs : list)
      {
        if ((cs.device - q).norm() < radius + m_Scene.tubeRadius + 3.0)
        {
          return false;
        }
      }
    }
    return true;
  }

  const PhantomScene &                   m_Scene;
  double                                 m_FovZ;
  std::mt19937_64                        m_Rng;
  std::uniform_real_distribution<double> U{ 0.0, 1.0 };
};

/** The patient: an elliptic cylinder of soft tissue along the slice axis, with distractors. */
void
PlacePatient(const CurveFiducialPhantomGenerator & g, PhantomScene & s)
{
  const double fovX = g.GetSize()[0] * s.sx, fovY = g.GetSize()[1] * s.sy, fovZ = g.GetSize()[2] * s.sliceSpacing;
  s.tissueA = std::max(0.45 * fovX, s.deviceRadius + 25);
  s.tissueB = std::max(0.42 * fovY, s.deviceRadius + 20);
  if (!g.GetTissue())
  {
    return;
  }
  DistractorPlacer       place(s, fovZ, g.GetSeed());
  std::vector<Ellipsoid> distractors;
  for (unsigned i = 0; i < g.GetNumberOfBones(); ++i)
  {
    distractors.push_back(place.Bone());
  }
  for (unsigned i = 0; i < g.GetNumberOfCalcifications(); ++i)
  {
    distractors.push_back(place.Calcification());
  }
  for (unsigned i = 0; i < g.GetNumberOfAirBubbles(); ++i)
  {
    distractors.push_back(place.AirBubble());
  }
  s.distractors = std::move(distractors);
}

/** The metal pieces and their streaks, from their own generator (a seed's other distractors
 * stay as they were). Each draw is its own statement: the order is the same with any compiler. */
void
PlaceStreaks(const CurveFiducialPhantomGenerator & g, PhantomScene & s)
{
  std::mt19937_64                        rng(std::uint64_t(g.GetSeed()) * 2654435761ULL + 0x5354ULL);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double fovX = g.GetSize()[0] * s.sx, fovY = g.GetSize()[1] * s.sy, fovZ = g.GetSize()[2] * s.sliceSpacing;
  for (unsigned i = 0; i < g.GetNumberOfStreakSources(); ++i)
  {
    MetalStreaks m;
    const double a = U(rng);
    const double b = U(rng);
    const double c = U(rng);
    m.center = s.origin + (0.25 + 0.5 * a) * fovX * s.u + (0.25 + 0.5 * b) * fovY * s.v + c * fovZ / 3.0 * s.n;
    m.halfSlab = 1.0 + 2.0 * U(rng);
    m.radius = 2.5 + 1.5 * U(rng);
    Ellipsoid piece;
    piece.center = m.center;
    piece.axes = cfr::Matrix3::Identity();
    piece.radii = cfr::Vector3::Constant(m.radius);
    piece.value = s.palette.metal;
    s.distractors.push_back(piece);
    const int    count = s.rician ? 0 : 6 + int(5 * U(rng)); // MR: a void, no streaks
    const double phase = Pi * U(rng);
    for (int k = 0; k < count; ++k)
    {
      const double       theta = phase + Pi * (k + 0.6 * U(rng)) / count;
      MetalStreaks::Band band;
      band.along = std::cos(theta) * s.u + std::sin(theta) * s.v;
      band.across = -std::sin(theta) * s.u + std::cos(theta) * s.v;
      band.amplitude = (k % 2 == 0 ? 1.0 : -1.0) * (300.0 + 500.0 * U(rng));
      band.width = 0.6 + 0.9 * U(rng);
      m.bands.push_back(band);
    }
    s.streaks.push_back(std::move(m));
  }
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

/** A lower bound on the distance to the solid's surface, signed (negative inside). */
double
SignedDistance(const PhantomScene & s, const Solid & solid, const cfr::Vector3 & p)
{
  switch (solid.kind)
  {
    case Solid::Tissue: {
      const cfr::Vector3 d = p - s.centerImage;
      // An elliptic cylinder: no bound along n.
      return Ellipsoid::Signed(cfr::Vector3(d.dot(s.u), d.dot(s.v), 0), cfr::Vector3(s.tissueA, s.tissueB, 1e30));
    }
    case Solid::Outer:
      return Ellipsoid::Signed(solid.ellipsoid.axes.transpose() * (p - solid.center), solid.ellipsoid.radii);
    case Solid::Inner:
      return Ellipsoid::Signed(solid.ellipsoid.axes.transpose() * (p - solid.center),
                               solid.ellipsoid.radii.array() - solid.ellipsoid.innerOffset);
    case Solid::Device:
      break;
  }
  return s.body.Signed(s.deviceFromImage(p));
}

/** Renders one slice k of the scene: per voxel the tubes first (inside, outside or through
 * it), then the other solids at its centre, and where a boundary passes through the voxel the
 * average over its supersampling points; then the noise. */
class SliceRenderer
{
public:
  SliceRenderer(const PhantomScene & s, SizeValueType k)
    : m_Scene(s)
    , m_SliceOrigin(s.origin + double(k) * s.sliceSpacing * s.n)
    , m_NoiseRng(std::uint64_t(s.seed) * 1000003ULL + k)
  {
    this->FindActiveSolids();
    if (s.fiducials)
    {
      this->FindNearbyTubes();
    }
    for (const MetalStreaks & m : s.streaks)
    {
      if (std::abs((m_SliceOrigin - m.center).dot(s.n)) <= m.halfSlab)
      {
        m_Streaks.push_back(&m);
      }
    }
  }

  void
  Render(float * out)
  {
    const PhantomScene & s = m_Scene;
    for (std::size_t y = 0; y < s.ny; ++y)
    {
      for (std::size_t x = 0; x < s.nx; ++x)
      {
        const cfr::Vector3 c = m_SliceOrigin + double(x) * s.sx * s.u + double(y) * s.sy * s.v;
        double             value = this->VoxelValue(x, y, c);
        for (const MetalStreaks * m : m_Streaks)
        {
          value += m->At(c);
        }
        out[y * s.nx + x] = static_cast<float>(this->AddNoise(value));
      }
    }
  }

private:
  /** A pixel rectangle outside which a solid is certainly absent (and has no boundary within a voxel). */
  struct Window
  {
    const Solid * solid;
    long          x0, x1, y0, y1;
  };
  /** A tube's samples near this slab and the pixel rectangle they can reach. */
  struct TubeWindow
  {
    std::size_t              fiducial;
    std::vector<CurveSample> near;
    long                     x0, x1, y0, y1;
  };
  struct Near
  {
    const Solid * solid;
    bool          inside;
    bool          uncertain; // a boundary within the voxel
  };

  void
  FindActiveSolids()
  {
    const PhantomScene & s = m_Scene;
    const double         reach = 0.5 * s.T + s.halfDiagonal;
    for (const Solid & solid : s.solids)
    {
      const cfr::Vector3 d = solid.center - m_SliceOrigin;
      double             ru, rv;
      if (solid.kind == Solid::Tissue)
      {
        ru = s.tissueA + s.halfDiagonal;
        rv = s.tissueB + s.halfDiagonal;
      }
      else
      {
        if (std::abs(d.dot(s.n)) > solid.radius + reach)
        {
          continue;
        }
        ru = rv = solid.radius + s.halfDiagonal;
      }
      Window w{ &solid,
                long(std::floor((d.dot(s.u) - ru) / s.sx)),
                long(std::ceil((d.dot(s.u) + ru) / s.sx)),
                long(std::floor((d.dot(s.v) - rv) / s.sy)),
                long(std::ceil((d.dot(s.v) + rv) / s.sy)) };
      if (w.x1 >= 0 && w.y1 >= 0 && w.x0 < long(s.nx) && w.y0 < long(s.ny))
      {
        m_Active.push_back(w);
      }
    }
  }

  void
  FindNearbyTubes()
  {
    const PhantomScene & s = m_Scene;
    for (std::size_t f = 0; f < s.samples.size(); ++f)
    {
      TubeWindow w{ f, {}, 0, -1, 0, -1 };
      double     lx = 1e300, hx = -1e300, ly = 1e300, hy = -1e300;
      for (const CurveSample & cs : s.samples[f])
      {
        const cfr::Vector3 d = cs.image - m_SliceOrigin;
        if (std::abs(d.dot(s.n)) <= 0.5 * s.T + s.tubeRadius + s.halfDiagonal + s.step)
        {
          w.near.push_back(cs);
          lx = std::min(lx, d.dot(s.u));
          hx = std::max(hx, d.dot(s.u));
          ly = std::min(ly, d.dot(s.v));
          hy = std::max(hy, d.dot(s.v));
        }
      }
      if (w.near.empty())
      {
        continue;
      }
      const double m = s.tubeRadius + s.halfDiagonal + s.step;
      w.x0 = std::max(0L, long(std::floor((lx - m) / s.sx)));
      w.x1 = std::min(long(s.nx) - 1, long(std::ceil((hx + m) / s.sx)));
      w.y0 = std::max(0L, long(std::floor((ly - m) / s.sy)));
      w.y1 = std::min(long(s.ny) - 1, long(std::ceil((hy + m) / s.sy)));
      if (w.x0 <= w.x1 && w.y0 <= w.y1)
      {
        m_Tubes.push_back(std::move(w));
      }
    }
  }

  /** True if the voxel lies wholly inside a tube; else the tubes through it go to m_Partial. */
  bool
  InsideATube(std::size_t x, std::size_t y, const cfr::Vector3 & c)
  {
    const PhantomScene & s = m_Scene;
    m_Partial.clear();
    for (const TubeWindow & w : m_Tubes)
    {
      if (long(x) < w.x0 || long(x) > w.x1 || long(y) < w.y0 || long(y) > w.y1)
      {
        continue;
      }
      const cfr::FiducialCurve & curve = s.pattern->Curve(w.fiducial);
      const cfr::Vector3         q = s.deviceFromImage(c);
      const CurveSample *        best = &w.near.front();
      double                     bestDistance = 1e300;
      for (const CurveSample & cs : w.near)
      {
        const double dd = (cs.device - q).squaredNorm();
        if (dd < bestDistance)
        {
          bestDistance = dd;
          best = &cs;
        }
      }
      const double t = ClosestParameter(curve, q, best->s, 6);
      const double distance = (curve.Position(t) - q).norm();
      if (distance + s.halfDiagonal < s.tubeRadius)
      {
        return true;
      }
      if (distance - s.halfDiagonal < s.tubeRadius)
      {
        m_Partial.emplace_back(w.fiducial, t);
      }
    }
    return false;
  }

  /** The solids whose window holds the voxel, into m_Near; the value at its centre, and
   * whether a boundary passes through it. */
  double
  CentreValue(std::size_t x, std::size_t y, const cfr::Vector3 & c, bool & uncertain)
  {
    m_Near.clear();
    uncertain = false;
    double centre = m_Scene.palette.air;
    for (const Window & w : m_Active)
    {
      if (long(x) >= w.x0 && long(x) <= w.x1 && long(y) >= w.y0 && long(y) <= w.y1)
      {
        const double sd = SignedDistance(m_Scene, *w.solid, c);
        m_Near.push_back({ w.solid, sd < 0, std::abs(sd) <= m_Scene.halfDiagonal });
        uncertain = uncertain || m_Near.back().uncertain;
        if (sd < 0)
        {
          centre = w.solid->value;
        }
      }
    }
    return centre;
  }

  /** The scene without tubes at a point: the last solid holding it, else air. */
  double
  SceneValue(const cfr::Vector3 & p) const
  {
    for (auto it = m_Near.rbegin(); it != m_Near.rend(); ++it)
    {
      if (it->uncertain ? SignedDistance(m_Scene, *it->solid, p) < 0 : it->inside)
      {
        return it->solid->value;
      }
    }
    return m_Scene.palette.air;
  }

  /** The voxel's footprint averaged over ns × ns × nt points: marker inside a tube, else the scene. */
  double
  Supersampled(const cfr::Vector3 & c) const
  {
    const PhantomScene & s = m_Scene;
    double               sum = 0;
    for (unsigned a = 0; a < s.ns; ++a)
    {
      for (unsigned b = 0; b < s.ns; ++b)
      {
        for (unsigned t = 0; t < s.nt; ++t)
        {
          const cfr::Vector3 p = c + ((a + 0.5) / s.ns - 0.5) * s.sx * s.u + ((b + 0.5) / s.ns - 0.5) * s.sy * s.v +
                                 ((t + 0.5) / s.nt - 0.5) * s.T * s.n;
          bool inTube = false;
          if (!m_Partial.empty())
          {
            const cfr::Vector3 q = s.deviceFromImage(p);
            for (const auto & [f, s0] : m_Partial)
            {
              const cfr::FiducialCurve & curve = s.pattern->Curve(f);
              const double               st = ClosestParameter(curve, q, s0, 3);
              if ((curve.Position(st) - q).squaredNorm() < s.tubeRadius * s.tubeRadius)
              {
                inTube = true;
                break;
              }
            }
          }
          sum += inTube ? s.marker : SceneValue(p);
        }
      }
    }
    return sum / (s.ns * s.ns * s.nt);
  }

  double
  VoxelValue(std::size_t x, std::size_t y, const cfr::Vector3 & c)
  {
    if (this->InsideATube(x, y, c))
    {
      return m_Scene.marker;
    }
    bool         uncertain = false;
    const double centre = this->CentreValue(x, y, c, uncertain);
    return m_Partial.empty() && !uncertain ? centre : this->Supersampled(c);
  }

  /** Gaussian noise for CT; Rician (the magnitude of complex Gaussian noise) for MR. */
  double
  AddNoise(double value)
  {
    const double noise = m_Scene.noise;
    if (!(noise > 0))
    {
      return value;
    }
    const double n1 = noise * m_Gauss(m_NoiseRng);
    if (m_Scene.rician)
    {
      const double n2 = noise * m_Gauss(m_NoiseRng);
      return std::sqrt((value + n1) * (value + n1) + n2 * n2);
    }
    return value + n1;
  }

  const PhantomScene &                        m_Scene;
  const cfr::Vector3                          m_SliceOrigin;
  std::vector<Window>                         m_Active;
  std::vector<TubeWindow>                     m_Tubes;
  std::vector<const MetalStreaks *>           m_Streaks; // whose slab holds this slice
  std::vector<Near>                           m_Near;
  std::vector<std::pair<std::size_t, double>> m_Partial; // (fiducial, s) of tubes through the voxel
  std::mt19937_64                             m_NoiseRng;
  std::normal_distribution<double>            m_Gauss{ 0.0, 1.0 };
};

/** The empty volume on the generator's grid, with its slice thickness in the dictionary. */
CurveFiducialImageType::Pointer
AllocatePhantomImage(const CurveFiducialPhantomGenerator & g, const PhantomScene & s)
{
  auto                                  image = CurveFiducialImageType::New();
  CurveFiducialImageType::RegionType    region;
  CurveFiducialImageType::SizeType      size;
  CurveFiducialImageType::PointType     o;
  CurveFiducialImageType::SpacingType   spacing;
  CurveFiducialImageType::DirectionType direction;
  for (unsigned i = 0; i < 3; ++i)
  {
    size[i] = g.GetSize()[i];
    o[i] = s.origin[i];
    spacing[i] = g.GetSpacing()[i];
    for (unsigned j = 0; j < 3; ++j)
    {
      direction[i][j] = s.D(i, j);
    }
  }
  region.SetSize(size);
  image->SetRegions(region);
  image->SetOrigin(o);
  image->SetSpacing(spacing);
  image->SetDirection(direction);
  image->Allocate();
  std::ostringstream thickness;
  thickness << s.T;
  EncapsulateMetaData<std::string>(image->GetMetaDataDictionary(), "0018|0050", thickness.str());
  return image;
}
} // namespace

void
CurveFiducialPhantomGenerator::SetModality(Modality modality)
{
  m_Modality = modality;
  m_NoiseSigma = modality == Modality::CT ? 20.0 : 0.05 * m_MarkerIntensity;
  this->Modified();
}

cfr::Vector3
CurveFiducialPhantomGenerator::DeviceCenter() const
{
  cfr::Vector3 lo = cfr::Vector3::Constant(1e300), hi = -lo;
  for (std::size_t f = 0; f < m_Pattern.size(); ++f)
  {
    const cfr::FiducialCurve & c = m_Pattern.Curve(f);
    for (int i = 0; i <= 64; ++i)
    {
      const cfr::Vector3 x = c.Position(c.GetS0() + (c.GetS1() - c.GetS0()) * i / 64.0);
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  }
  return 0.5 * (lo + hi);
}

cfr::Vector3
CurveFiducialPhantomGenerator::GetOrigin() const
{
  if (!m_CenterOnDevice)
  {
    return m_Origin;
  }
  const cfr::Matrix3 D = cfr::NearestRotation(m_Direction);
  cfr::Vector3       halfExtent;
  for (int d = 0; d < 3; ++d)
  {
    halfExtent[d] = 0.5 * (m_Size[d] - 1) * m_Spacing[d];
  }
  return m_ImageFromDevice(DeviceCenter()) - D * halfExtent;
}

CurveFiducialImageType::Pointer
CurveFiducialPhantomGenerator::Generate() const
{
  m_Pattern.Validate("phantom pattern \"" + m_Pattern.GetName() + "\"");
  for (int d = 0; d < 3; ++d)
  {
    if (m_Size[d] == 0 || !(m_Spacing[d] > 0))
    {
      Fail("the phantom's size and spacing must be positive in every dimension");
    }
  }
  const PhantomScene scene = BuildScene(*this);
  auto               image = AllocatePhantomImage(*this, scene);
  float *            buffer = image->GetBufferPointer();
  auto               threader = MultiThreaderBase::New();
  threader->ParallelizeArray(
    0, m_Size[2], [&](SizeValueType k) { SliceRenderer(scene, k).Render(buffer + k * scene.nx * scene.ny); }, nullptr);
  return image;
}

void
CurveFiducialPhantomGenerator::WriteTruth(const std::string & jsonPath, const std::string & transformPath) const
{
  nlohmann::json j;
  j["description"] = "CurveFiducialRegistration phantom truth. x_image = image_from_device * x_device (LPS, mm).";
  j["pattern"] = m_Pattern.GetName();
  j["tube_diameter_mm"] = m_Pattern.GetTubeDiameter();
  j["modality"] = m_Modality == Modality::CT ? "CT" : "MR";
  j["size"] = { m_Size[0], m_Size[1], m_Size[2] };
  j["spacing_mm"] = { m_Spacing[0], m_Spacing[1], m_Spacing[2] };
  j["slice_thickness_mm"] = m_SliceThickness > 0 ? m_SliceThickness : m_Spacing[2];
  const cfr::Vector3 o = GetOrigin();
  j["origin_lps_mm"] = { o[0], o[1], o[2] };
  const cfr::Matrix3 D = cfr::NearestRotation(m_Direction);
  j["direction_columns"] = { { D(0, 0), D(1, 0), D(2, 0) },
                             { D(0, 1), D(1, 1), D(2, 1) },
                             { D(0, 2), D(1, 2), D(2, 2) } };
  j["noise_sigma"] = m_NoiseSigma;
  j["seed"] = m_Seed;
  j["tissue"] = m_Tissue;
  j["fiducials"] = m_Fiducials;
  PhantomScene scene = SceneGrid(*this);
  PlaceStreaks(*this, scene);
  j["streak_sources"] = nlohmann::json::array();
  for (const MetalStreaks & m : scene.streaks)
  {
    j["streak_sources"].push_back({ { "center_lps_mm", { m.center[0], m.center[1], m.center[2] } },
                                    { "radius_mm", m.radius },
                                    { "slab_half_thickness_mm", m.halfSlab },
                                    { "bands", m.bands.size() } });
  }
  j["image_from_device"] = MatrixJson(m_ImageFromDevice.Matrix());
  j["device_from_image"] = MatrixJson(m_ImageFromDevice.Inverse().Matrix());

  std::ostringstream text;
  text << std::setprecision(17) << j.dump(2) << "\n";
  try
  {
    cfr::WriteFileAtomically(jsonPath, text.str());
  }
  catch (const std::runtime_error & e)
  {
    Fail(std::string("cannot write the truth file: ") + e.what());
  }
  if (!transformPath.empty())
  {
    WriteRigidTransformFile(m_ImageFromDevice, transformPath);
  }
}

void
CurveFiducialPhantomGenerator::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "Pattern: " << m_Pattern.GetName() << std::endl;
  os << indent << "ImageFromDevice:\n" << m_ImageFromDevice.Matrix() << std::endl;
  os << indent << "Modality: " << (m_Modality == Modality::CT ? "CT" : "MR") << std::endl;
  os << indent << "Size: " << m_Size[0] << " " << m_Size[1] << " " << m_Size[2] << std::endl;
  os << indent << "Spacing: " << m_Spacing.transpose() << std::endl;
  os << indent << "Direction:\n" << m_Direction << std::endl;
  os << indent << "Origin: " << m_Origin.transpose() << std::endl;
  os << indent << "CenterOnDevice: " << m_CenterOnDevice << std::endl;
  os << indent << "SliceThickness: " << m_SliceThickness << std::endl;
  os << indent << "Supersampling: " << m_Supersampling << std::endl;
  os << indent << "DeviceBodyKind: " << (m_DeviceBodyKind == DeviceBody::None ? "None" : "Automatic") << std::endl;
  os << indent << "Tissue: " << m_Tissue << std::endl;
  os << indent << "NumberOfBones: " << m_NumberOfBones << std::endl;
  os << indent << "NumberOfCalcifications: " << m_NumberOfCalcifications << std::endl;
  os << indent << "NumberOfAirBubbles: " << m_NumberOfAirBubbles << std::endl;
  os << indent << "NumberOfStreakSources: " << m_NumberOfStreakSources << std::endl;
  os << indent << "Fiducials: " << m_Fiducials << std::endl;
  os << indent << "MarkerIntensity: " << m_MarkerIntensity << std::endl;
  os << indent << "NoiseSigma: " << m_NoiseSigma << std::endl;
  os << indent << "Seed: " << m_Seed << std::endl;
}

} // namespace itk
