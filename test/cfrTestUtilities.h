/*=========================================================================
 *  CurveFiducialRegistration — shared helpers of the tests.
 *=========================================================================*/
#ifndef cfrTestUtilities_h
#define cfrTestUtilities_h

#include "cfrFiducialPattern.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace cfr
{
namespace testing
{
using cfr::SimulateSlice;

/** `N` draws of `dist`, the last element drawn first. C++ leaves the order of a call's arguments
 * unspecified: `Vector3(u(rng), u(rng), u(rng))` drew right to left with gcc and left to right
 * with clang, so every seeded set differed between the compilers. Drawn here in gcc's order, the
 * sets the tests were tuned on stay the same, on either compiler. */
template <std::size_t N, class Distribution>
std::array<double, N>
Draws(Distribution & dist, std::mt19937_64 & rng)
{
  std::array<double, N> d{};
  for (std::size_t i = N; i-- > 0;)
  {
    d[i] = dist(rng);
  }
  return d;
}

/** ε1 = ‖R_the − R_sim‖_F and ε2 = ‖b_the − b_sim‖, the paper's error measures. */
inline std::pair<double, double>
PoseErrors(const RigidTransform & truth, const RigidTransform & estimate)
{
  return { (truth.R - estimate.R).norm(), (truth.b - estimate.b).norm() };
}

inline Matrix3
RotationZ(double angle)
{
  return Eigen::AngleAxisd(angle, Vector3::UnitZ()).toRotationMatrix();
}

/** A uniformly random rotation. */
inline Matrix3
RandomRotation(std::mt19937_64 & rng)
{
  std::normal_distribution<double> g;
  const std::array<double, 4>      d = Draws<4>(g, rng);
  return Eigen::Quaterniond(d[0], d[1], d[2], d[3]).normalized().toRotationMatrix();
}


/** A slice pose of the paper's frame: the image plane z = 0 of a randomly oriented image
 * frame, cutting the frame axis at height `height` (mm) with the given tilt (rad) of the
 * slice normal from the axis, tilt direction `azimuth` and in-plane roll `roll`. */
struct SlicePose
{
  RigidTransform deviceFromImage;
  ImagePlane     plane;
};

inline SlicePose
MakeSlicePose(double height, double tilt, double azimuth, double roll, const Vector2 & offset,
              const RigidTransform & imageFrame)
{
  const Vector3  N(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
  const Vector3  U0 = (Vector3::UnitX() - Vector3::UnitX().dot(N) * N).normalized();
  const Vector3  V0 = N.cross(U0);
  const Vector3  U = std::cos(roll) * U0 + std::sin(roll) * V0, V = N.cross(U);
  RigidTransform deviceFromPlane; // plane coordinates (u, v, n) → device
  deviceFromPlane.R.col(0) = U;
  deviceFromPlane.R.col(1) = V;
  deviceFromPlane.R.col(2) = N;
  deviceFromPlane.b = Vector3(0, 0, height) + deviceFromPlane.R * Vector3(offset.x(), offset.y(), 0);
  SlicePose out;
  out.plane.origin = imageFrame.b; // imageFrame: image ← plane coordinates
  out.plane.u = imageFrame.R.col(0);
  out.plane.v = imageFrame.R.col(1);
  out.deviceFromImage = deviceFromPlane * imageFrame.Inverse();
  return out;
}

/** A random rigid placement of the device in the image: any rotation, within 100 mm. */
inline RigidTransform
RandomImageFrame(std::mt19937_64 & rng)
{
  std::uniform_real_distribution<double> u01(0, 1);
  RigidTransform                         imageFrame;
  imageFrame.R = RandomRotation(rng);
  const std::array<double, 3> d = Draws<3>(u01, rng);
  imageFrame.b = Vector3(200 * d[0] - 100, 200 * d[1] - 100, 200 * d[2] - 100);
  return imageFrame;
}

/** `n` points uniform in a square of ±`half` mm in the plane z = 0: a slice with no frame in it. */
inline SliceObservation
RandomCoplanarSlice(int n, std::mt19937_64 & rng, double half = 60)
{
  std::uniform_real_distribution<double> u(-half, half);
  SliceObservation                       slice;
  for (int p = 0; p < n; ++p)
  {
    ObservedPoint               o;
    const std::array<double, 2> d = Draws<2>(u, rng);
    o.position = Vector3(d[0], d[1], 0);
    slice.points.push_back(o);
  }
  return slice;
}

/** A random single-slice pose of `pattern` (seeded) whose slice cuts every fiducial exactly
 * once, the crossings at least a tube diameter apart: tilt up to maxTilt, any roll and azimuth, the axis point anywhere
 * along [z0, z1]. */
inline SlicePose
RandomFullCut(const FiducialPattern & pattern, std::mt19937_64 & rng, double maxTilt, double z0, double z1)
{
  std::uniform_real_distribution<double> u01(0, 1);
  const double                           pi = 3.14159265358979323846;
  for (;;)
  {
    const RigidTransform        imageFrame = RandomImageFrame(rng);
    const std::array<double, 6> d = Draws<6>(u01, rng); // height, tilt, azimuth, roll, offset
    const SlicePose             pose = MakeSlicePose(z0 + (z1 - z0) * d[0],
                                         std::acos(1 - (1 - std::cos(maxTilt)) * d[1]),
                                         2 * pi * d[2],
                                         2 * pi * d[3],
                                         Vector2(10 * d[4] - 5, 10 * d[5] - 5),
                                         imageFrame);
    const std::vector<Crossing> c = ComputeCrossings(pattern, pose.deviceFromImage, pose.plane);
    std::vector<int>            count(pattern.size(), 0);
    for (const Crossing & x : c)
    {
      ++count[x.fiducial];
    }
    // Distinct blobs: two crossings closer than a tube diameter would merge in an image.
    bool distinct = true;
    for (std::size_t a = 0; a < c.size(); ++a)
    {
      for (std::size_t b = a + 1; b < c.size(); ++b)
      {
        distinct = distinct && (c[a].imagePoint - c[b].imagePoint).norm() >= pattern.GetTubeDiameter();
      }
    }
    if (distinct && std::all_of(count.begin(), count.end(), [](int n) { return n == 1; }))
    {
      return pose;
    }
  }
}

/** A stack of `n` parallel slices `spacing` mm apart, centred on the pose's slice. */
inline std::vector<ImagePlane>
SliceStack(const ImagePlane & centre, int n, double spacing)
{
  std::vector<ImagePlane> planes;
  for (int k = 0; k < n; ++k)
  {
    ImagePlane p = centre;
    p.origin += (k - 0.5 * (n - 1)) * spacing * centre.Normal();
    planes.push_back(p);
  }
  return planes;
}

/** A stack of `n` parallel slices through an end of `pattern` (the paper's frame: its axis
 * from z = 0 to 75 mm), 2–7 mm apart and tilted 20–80°, in which no slice cuts more than
 * `maxPerSlice` fiducials and all of them together at least 6 (distinct blobs, a tube apart):
 * sparse data, where no single slice fixes the pose. */
inline SlicePose
SparseEndStack(const FiducialPattern & pattern, std::mt19937_64 & rng, int n, int maxPerSlice,
               std::vector<ImagePlane> & planes)
{
  std::uniform_real_distribution<double> u01(0, 1);
  const double                           pi = 3.14159265358979323846;
  for (;;)
  {
    const RigidTransform          imageFrame = RandomImageFrame(rng);
    const double                  height = u01(rng) < 0.5 ? 75 + 15 * (u01(rng) - 0.5) : 15 * (u01(rng) - 0.5);
    const std::array<double, 5>   d = Draws<5>(u01, rng); // tilt, azimuth, roll, offset
    const SlicePose               pose = MakeSlicePose(height,
                                         (20 + 60 * d[0]) * pi / 180,
                                         2 * pi * d[1],
                                         2 * pi * d[2],
                                         Vector2(10 * d[3] - 5, 10 * d[4] - 5),
                                         imageFrame);
    const std::vector<ImagePlane> stack = SliceStack(pose.plane, n, 2 + 5 * u01(rng));
    int                           total = 0, nonEmpty = 0;
    bool                          ok = true;
    for (const ImagePlane & plane : stack)
    {
      const std::vector<Crossing> c = ComputeCrossings(pattern, pose.deviceFromImage, plane);
      ok = ok && static_cast<int>(c.size()) <= maxPerSlice;
      for (std::size_t a = 0; a < c.size(); ++a)
      {
        for (std::size_t b = a + 1; b < c.size(); ++b)
        {
          ok = ok && (c[a].imagePoint - c[b].imagePoint).norm() >= pattern.GetTubeDiameter();
        }
      }
      total += static_cast<int>(c.size());
      nonEmpty += !c.empty();
    }
    if (ok && total >= 6 && nonEmpty >= 3)
    {
      planes = stack;
      return pose;
    }
  }
}

/** Unlabelled observations of `planes`, with in-plane Gaussian noise `sigma` on each centroid
 * (the truth labels, -1 for strays, in `truth` if given) and `strays` extra points (uniform in a disc of `strayRadius`
 * mm about `strayCentre`'s projection, at least `strayClearance` mm from every other point). */
inline std::vector<SliceObservation>
Observe(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const std::vector<ImagePlane> & planes,
        double sigma, std::mt19937_64 & rng, int strays = 0, double strayRadius = 35.0, double strayClearance = 3.0,
        std::vector<std::vector<int>> * truth = nullptr)
{
  std::normal_distribution<double>       g;
  std::uniform_real_distribution<double> u01(0, 1);
  std::vector<SliceObservation>          out;
  const RigidTransform                   imageFromDevice = deviceFromImage.Inverse();
  for (const ImagePlane & plane : planes)
  {
    SliceObservation s = SimulateSlice(pattern, deviceFromImage, plane, true);
    for (ObservedPoint & p : s.points)
    {
      const std::array<double, 2> d = Draws<2>(g, rng);
      p.position += sigma * (d[0] * plane.u + d[1] * plane.v);
    }
    // The frame's axis point in this slice: the centre of the stray disc.
    const Vector3 a = imageFromDevice(Vector3::Zero()), d = imageFromDevice.R * Vector3::UnitZ();
    const double  t = (plane.origin - a).dot(plane.Normal()) / d.dot(plane.Normal());
    const Vector2 centre = plane.ToPlane(a + t * d);
    for (int k = 0, tries = 0; k < strays && tries < 1000; ++tries)
    {
      const double  r = strayRadius * std::sqrt(u01(rng)), phi = 2 * 3.14159265358979323846 * u01(rng);
      const Vector3 y = plane.FromPlane(centre + Vector2(r * std::cos(phi), r * std::sin(phi)));
      if (std::all_of(s.points.begin(), s.points.end(), [&](const ObservedPoint & p) {
            return (p.position - y).norm() >= strayClearance;
          }))
      {
        ObservedPoint p;
        p.position = y;
        s.points.push_back(p);
        ++k;
      }
    }
    std::shuffle(s.points.begin(), s.points.end(), rng);
    std::vector<int> labels;
    for (ObservedPoint & p : s.points)
    {
      labels.push_back(p.label); // the truth, then hidden from the solver
      p.label = -1;
    }
    if (truth)
    {
      truth->push_back(labels);
    }
    out.push_back(s);
  }
  return out;
}

/** A stack of `n` parallel slices 1 mm apart through the middle of the paper's 75 mm frame (tilt
 * up to 30°; beyond 75 slices those past its ends hold strays only), 0.1 mm noise, stray blobs
 * added until each slice holds `blobs` (uniform within 60 mm of the axis, 3 mm apart). */
inline std::vector<SliceObservation>
CrowdedStack(const FiducialPattern & pattern, int n, int blobs, std::mt19937_64 & rng, SlicePose & pose)
{
  pose = RandomFullCut(pattern, rng, 30 * 3.14159265358979323846 / 180, 35, 40);
  std::vector<SliceObservation> slices;
  for (const ImagePlane & plane : SliceStack(pose.plane, n, 1.0))
  {
    const int crossings = static_cast<int>(ComputeCrossings(pattern, pose.deviceFromImage, plane).size());
    slices.push_back(
      Observe(pattern, pose.deviceFromImage, { plane }, 0.1, rng, std::max(0, blobs - crossings), 60.0, 3.0)[0]);
  }
  return slices;
}

} // namespace testing
} // namespace cfr

#endif
