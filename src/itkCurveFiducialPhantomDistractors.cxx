/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialPhantomDistractors.h"

#include <cmath>
#include <random>

namespace itk
{
namespace CurveFiducialPhantomDetail
{
namespace
{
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
    // Drawn z first, in statements of their own (a call's arguments have no order in C++): a
    // seed gives the same phantom with any compiler.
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

} // namespace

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

/** The metal pieces and their streaks, from their own generator (turning them on moves no
 * other distractor of a seed). Each draw is its own statement: the order is the same with any compiler. */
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

} // namespace CurveFiducialPhantomDetail
} // namespace itk
