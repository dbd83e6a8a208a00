/*=========================================================================
 *  CurveFiducialRegistration — shared helpers of the ITK-layer tests.
 *=========================================================================*/
#ifndef itkCurveFiducialTestUtilities_h
#define itkCurveFiducialTestUtilities_h

#include "cfrFiducialPattern.h"
#include "cfrTestUtilities.h"
#include "itkCurveFiducialPhantomGenerator.h"
#include "itkFiducialCandidateDetector.h"

#include <filesystem>
#include <random>

namespace itk
{
namespace testing
{
inline std::string
TempPath(const std::string & name)
{
  const std::filesystem::path dir = std::filesystem::path(CFR_TEST_TEMP) / "itk";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

/** A rotation by `tilt` radians about a random axis ⟂ z, after a roll of `roll` about z. */
inline cfr::Matrix3
TiltRoll(double tilt, double roll, double tiltAxisAngle)
{
  const cfr::Vector3 axis(std::cos(tiltAxisAngle), std::sin(tiltAxisAngle), 0);
  return Eigen::AngleAxisd(tilt, axis).toRotationMatrix() *
         Eigen::AngleAxisd(roll, cfr::Vector3::UnitZ()).toRotationMatrix();
}

/** A random image_from_device: tilt up to maxTilt (rad), any roll, a few mm of shift. */
inline cfr::RigidTransform
RandomPose(std::mt19937_64 & rng, double maxTilt)
{
  std::uniform_real_distribution<double> U(0, 1);
  cfr::RigidTransform                    imageFromDevice;
  // Each group drawn last value first: the order gcc gave a call's arguments (unspecified in
  // C++), so the seeded poses are the same with clang and as before.
  const double roll = U(rng), azimuth = U(rng), tilt = U(rng);
  imageFromDevice.R = TiltRoll(maxTilt * tilt, 2 * M_PI * azimuth, 2 * M_PI * roll);
  const double z = U(rng), y = U(rng), x = U(rng);
  imageFromDevice.b = cfr::Vector3(20 * x - 10, 20 * y - 10, 20 * z - 10);
  return imageFromDevice;
}

/** For each candidate, the in-plane distance to the nearest true crossing of its slice. */
inline std::vector<double>
CandidateErrors(const FiducialCandidateSet & set, const cfr::FiducialPattern & pattern,
                const cfr::RigidTransform & imageFromDevice)
{
  std::vector<double> errors;
  for (const FiducialCandidateSlice & s : set.GetSlices())
  {
    const auto crossings = cfr::ComputeCrossings(pattern, imageFromDevice.Inverse(), s.plane);
    for (const FiducialCandidate & c : s.candidates)
    {
      double best = 1e300;
      for (const cfr::Crossing & x : crossings)
      {
        best = std::min(best, (x.imagePoint - c.position).norm());
      }
      errors.push_back(best);
    }
  }
  return errors;
}

/** The corners of `image`'s voxel centres, taken into robot coordinates, that fall outside the
 * grid of `robot` (an image resampled into robot coordinates): none if it covers the input. */
template <typename TImage>
std::vector<int>
CornersOutside(const TImage * image, const TImage * robot, const cfr::RigidTransform & robotFromImage)
{
  std::vector<int> outside;
  const auto       size = image->GetLargestPossibleRegion().GetSize();
  for (int corner = 0; corner < 8; ++corner)
  {
    ContinuousIndex<double, 3> ci;
    for (unsigned d = 0; d < 3; ++d)
    {
      ci[d] = (corner >> d) & 1 ? size[d] - 1.0 : 0.0;
    }
    typename TImage::PointType p;
    image->TransformContinuousIndexToPhysicalPoint(ci, p);
    const cfr::Vector3         q = robotFromImage(cfr::Vector3(p[0], p[1], p[2]));
    typename TImage::PointType r;
    for (unsigned d = 0; d < 3; ++d)
    {
      r[d] = q[d];
    }
    ContinuousIndex<double, 3> ri;
    if (!robot->TransformPhysicalPointToContinuousIndex(r, ri))
    {
      outside.push_back(corner);
    }
  }
  return outside;
}

} // namespace testing
} // namespace itk

#endif
