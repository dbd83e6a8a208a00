/*=========================================================================
 *  CurveFiducialRegistration — the crossing-bias study on phantoms, shared by its test
 *  (itkCrossingBiasTest.cxx) and its program (itkCrossingBiasStudy.cxx): the centroids' bias
 *  along each fiducial, and the error at the frame's box corners against the predicted error.
 *=========================================================================*/
#ifndef itkCrossingBiasStudy_h
#define itkCrossingBiasStudy_h

#include "itkCurveFiducialTestUtilities.h"

#include "cfrCrossingModel.h"
#include "itkCurveFiducialImageRegistrationFilter.h"
#include "itkResampleIntoRobotFrameImageFilter.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <vector>

namespace itk
{
namespace testing
{
using BiasImageType = CurveFiducialImageType;
using BiasFilterType = CurveFiducialImageRegistrationFilter<BiasImageType>;

/** One phantom of the study: modality, grid, noise (< 0: the generator's default) and pose. */
struct BiasStudyCase
{
  CurveFiducialPhantomGenerator::Modality modality = CurveFiducialPhantomGenerator::Modality::CT;
  cfr::Vector3                            spacing = cfr::Vector3(0.5, 0.5, 1.0);
  std::array<unsigned, 3>                 size = { 150, 150, 90 };
  double                                  noise = -1;
  cfr::Matrix3                            direction = cfr::Matrix3::Identity();
  cfr::RigidTransform                     imageFromDevice;
  unsigned                                seed = 1;
};

inline BiasImageType::Pointer
RenderCase(const cfr::FiducialPattern & pattern, const BiasStudyCase & c)
{
  auto phantom = CurveFiducialPhantomGenerator::New();
  phantom->SetPattern(pattern);
  phantom->SetImageFromDevice(c.imageFromDevice);
  phantom->SetModality(c.modality);
  phantom->SetSize(c.size);
  phantom->SetSpacing(c.spacing);
  phantom->SetDirection(c.direction);
  phantom->SetSeed(c.seed);
  if (c.noise >= 0)
  {
    phantom->SetNoiseSigma(c.noise);
  }
  return phantom->Generate();
}

/** The eight corners of the frame's box (device frame: the tubes' extent, no margin). */
inline std::vector<cfr::Vector3>
FrameBoxCorners(const cfr::FiducialPattern & pattern)
{
  const auto [lo, hi] = FrameBoxInRobot(pattern, cfr::RigidTransform(), 0.0);
  std::vector<cfr::Vector3> corners;
  for (int k = 0; k < 8; ++k)
  {
    corners.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  }
  return corners;
}

/** The composite filter on `image`, the correction on or off, targets at the box corners; null
 * if it found no pose. */
inline BiasFilterType::Pointer
SolveCase(const BiasImageType * image, const cfr::FiducialPattern & pattern, bool correct)
{
  auto filter = BiasFilterType::New();
  filter->SetInput(image);
  filter->SetPattern(pattern);
  filter->SetTargets(FrameBoxCorners(pattern));
  filter->SetCorrectCrossingBias(correct);
  try
  {
    filter->Update();
  }
  catch (const ExceptionObject & e)
  {
    std::cout << "no pose (correction " << (correct ? "on" : "off") << "): " << e.GetDescription() << "\n";
    return nullptr;
  }
  return filter;
}

/** Per fiducial: the slope (mm per 10 mm of the device's axis z) of the centroids' in-plane
 * offset from the true crossing, uncorrected and corrected, and the points it is measured on. */
struct BiasSlopes
{
  bool                ok = false;
  std::vector<double> before, after;       ///< slopes, mm per 10 mm
  std::vector<double> rmsBefore, rmsAfter; ///< RMS offset from the true crossing, mm
  std::vector<int>    points;
};

inline double
RMS(const std::vector<cfr::Vector2> & d)
{
  double sum = 0;
  for (const cfr::Vector2 & x : d)
  {
    sum += x.squaredNorm();
  }
  return d.empty() ? 0.0 : std::sqrt(sum / d.size());
}

/** The slope's length of a least-squares line through the (z, offset) pairs, per 10 mm. */
inline double
SlopePer10mm(const std::vector<double> & z, const std::vector<cfr::Vector2> & d)
{
  if (z.size() < 2)
  {
    return std::numeric_limits<double>::quiet_NaN();
  }
  double mz = 0;
  for (double x : z)
  {
    mz += x / z.size();
  }
  double       szz = 0;
  cfr::Vector2 szd = cfr::Vector2::Zero(), md = cfr::Vector2::Zero();
  for (std::size_t i = 0; i < z.size(); ++i)
  {
    md += d[i] / z.size();
  }
  for (std::size_t i = 0; i < z.size(); ++i)
  {
    szz += (z[i] - mz) * (z[i] - mz);
    szd += (z[i] - mz) * (d[i] - md);
  }
  return 10 * (szd / szz).norm();
}

/** Each labelled candidate's offset from its fiducial's true crossing, and that crossing's z
 * (device frame), per fiducial; `corrected`: the candidates the second solve was given. */
inline void
CollectOffsets(const BiasFilterType & filter, const cfr::FiducialPattern & pattern,
               const cfr::RigidTransform & deviceFromImage, bool corrected, std::vector<std::vector<double>> & z,
               std::vector<std::vector<cfr::Vector2>> & d)
{
  const FiducialCandidateSet * set =
    corrected && filter.GetCorrectedCandidates() ? filter.GetCorrectedCandidates() : filter.GetCandidates();
  const cfr::PoseResult & r = filter.GetResult();
  z.assign(pattern.size(), {});
  d.assign(pattern.size(), {});
  for (std::size_t k = 0; k < set->GetSlices().size() && k < r.slices.size(); ++k)
  {
    const FiducialCandidateSlice & slice = set->GetSlices()[k];
    for (std::size_t i = 0; i < slice.candidates.size() && i < r.slices[k].labels.size(); ++i)
    {
      const int label = r.slices[k].labels[i];
      if (label < 0)
      {
        continue;
      }
      const cfr::CrossingFit fit = cfr::EvaluateCrossing(pattern.Curve(label),
                                                         deviceFromImage,
                                                         slice.plane,
                                                         slice.candidates[i].position,
                                                         std::numeric_limits<double>::quiet_NaN());
      if (fit.valid && pattern.Curve(label).Contains(fit.s, 0.0))
      {
        z[label].push_back(deviceFromImage(fit.imagePoint).z());
        d[label].push_back(-fit.residual); // observed − true crossing
      }
    }
  }
}

/** The bias slopes of one phantom, uncorrected (correction off) and corrected (on). */
inline BiasSlopes
MeasureBiasSlopes(const cfr::FiducialPattern & pattern, const BiasStudyCase & c)
{
  BiasSlopes                    out;
  const BiasImageType::Pointer  image = RenderCase(pattern, c);
  const BiasFilterType::Pointer off = SolveCase(image, pattern, false), on = SolveCase(image, pattern, true);
  const cfr::RigidTransform     truth = c.imageFromDevice.Inverse();
  if (!off || !on)
  {
    return out;
  }
  std::vector<std::vector<double>>       z0, z1;
  std::vector<std::vector<cfr::Vector2>> d0, d1;
  CollectOffsets(*off, pattern, truth, false, z0, d0);
  CollectOffsets(*on, pattern, truth, true, z1, d1);
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    out.before.push_back(SlopePer10mm(z0[f], d0[f]));
    out.after.push_back(SlopePer10mm(z1[f], d1[f]));
    out.rmsBefore.push_back(RMS(d0[f]));
    out.rmsAfter.push_back(RMS(d1[f]));
    out.points.push_back(int(z1[f].size()));
  }
  out.ok = true;
  return out;
}

/** A random phantom of the study: tilt up to 30°, any roll, an oblique grid, 0.6-1.0 mm pixels
 * and 1-3 mm slices (CT) or 0.8-1.2 mm pixels and 2-4 mm slices (MR), the generator's noise. */
inline BiasStudyCase
RandomCase(std::mt19937_64 & rng, CurveFiducialPhantomGenerator::Modality modality, unsigned seed)
{
  std::uniform_real_distribution<double> U(0, 1);
  BiasStudyCase                          c;
  const bool                             ct = modality == CurveFiducialPhantomGenerator::Modality::CT;
  c.modality = modality;
  c.seed = seed;
  c.imageFromDevice = RandomPose(rng, 30 * M_PI / 180);
  const double a = U(rng), b = U(rng), t = U(rng), p = U(rng);
  c.direction = Eigen::AngleAxisd(0.5 * (a - 0.5), cfr::Vector3(1, 2 * b - 1, 0).normalized()).toRotationMatrix();
  const double pixel = ct ? 0.6 + 0.4 * p : 0.8 + 0.4 * p, slice = ct ? 1.0 + 2.0 * t : 2.0 + 2.0 * t;
  c.spacing = cfr::Vector3(pixel, pixel, slice);
  const unsigned n = unsigned(std::ceil(100.0 / pixel)), m = unsigned(std::ceil(130.0 / slice));
  c.size = { n, n, m };
  return c;
}

/** The largest error at the frame's box corners over the largest predicted there; NaN with no pose. */
inline double
BoxRatio(const BiasFilterType * filter, const BiasStudyCase & c, const cfr::FiducialPattern & pattern)
{
  if (!filter || filter->GetResult().predictedTRE.empty())
  {
    return std::numeric_limits<double>::quiet_NaN();
  }
  double actual = 0, predicted = 0;
  for (const cfr::Vector3 & x : FrameBoxCorners(pattern))
  {
    actual = std::max(actual, (c.imageFromDevice(x) - filter->GetImageFromDevice()(x)).norm());
  }
  for (double p : filter->GetResult().predictedTRE)
  {
    predicted = std::max(predicted, p);
  }
  return actual / predicted;
}

inline double
Median(std::vector<double> v)
{
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty())
  {
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
} // namespace testing
} // namespace itk

#endif
