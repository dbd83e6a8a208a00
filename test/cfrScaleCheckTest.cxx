/*=========================================================================
 *  The scale check: the frame's known dimensions check the scanner's.
 *=========================================================================*/
#include "cfrRobustSolver.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

// Where point y shows in an image whose pixel spacing is `inPlane` times, and slice spacing
// `through` times, the truth: positions grow about the image origin (`first`'s origin).
Vector3
Miscalibrated(const ImagePlane & first, const Vector3 & y, double inPlane, double through)
{
  const Vector3 d = y - first.origin;
  const double  h = d.dot(first.Normal());
  return first.origin + inPlane * (d - h * first.Normal()) + through * h * first.Normal();
}

std::vector<SliceObservation>
Miscalibrated(std::vector<SliceObservation> slices, double inPlane, double through)
{
  const ImagePlane first = slices.front().plane;
  for (SliceObservation & s : slices)
  {
    s.plane.origin = Miscalibrated(first, s.plane.origin, inPlane, through);
    for (ObservedPoint & p : s.points)
    {
      p.position = Miscalibrated(first, p.position, inPlane, through);
    }
  }
  return slices;
}

TEST(ScaleCheck, FindsAOnePercentSpacingErrorAndStaysQuietWithout)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::mt19937_64       rng(51);
  int                   quiet = 0, inPlaneFound = 0, throughFound = 0;
  const int             trials = 8;
  for (int trial = 0; trial < trials; ++trial)
  {
    // 20 slices 3 mm apart, tilted so that the slices' positions matter to the fit.
    const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 35 * Pi / 180, 30, 45);
    const std::vector<SliceObservation> slices =
      testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 20, 3.0), 0.15, rng);
    SolverOptions options;
    options.noiseSigma = 0.15;
    const PoseResult right = SolvePose(pattern, slices, options);
    ASSERT_EQ(right.status, PoseStatus::Converged) << right.message;
    ASSERT_TRUE(right.scale.estimated && right.scale.separate) << right.scale.message;
    quiet += !right.scale.warning;
    EXPECT_LE(std::abs(right.scale.scale - 1), 4 * right.scale.sigma) << right.scale.message;

    const PoseResult wide = SolvePose(pattern, Miscalibrated(slices, 1.01, 1.0), options);
    ASSERT_TRUE(wide.scale.estimated) << wide.message;
    EXPECT_NEAR(wide.scale.inPlane, 1.01, 4 * wide.scale.inPlaneSigma) << wide.scale.message;
    inPlaneFound += wide.scale.warning && wide.scale.message.find("in-plane") != std::string::npos;

    const PoseResult deep = SolvePose(pattern, Miscalibrated(slices, 1.0, 1.01), options);
    ASSERT_TRUE(deep.scale.estimated) << deep.message;
    EXPECT_NEAR(deep.scale.throughPlane, 1.01, 4 * deep.scale.throughPlaneSigma) << deep.scale.message;
    throughFound += deep.scale.warning;
  }
  EXPECT_EQ(quiet, trials) << "no warning without a calibration error";
  EXPECT_EQ(inPlaneFound, trials) << "a 1% pixel spacing error is found, in-plane";
  EXPECT_GE(throughFound, trials - 1) << "a 1% slice spacing error is found";
}

TEST(ScaleCheck, CalibrationUncertaintyIsFoldedIntoThePredictedTRE)
{
  // The predicted TRE with a 1% (1σ) pixel-spacing uncertainty must cover what a 1% error does.
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::mt19937_64                     rng(52);
  const std::vector<Vector3>          targets{ Vector3(60, 0, 40), Vector3(0, -60, 80), Vector3(0, 0, 37.5) };
  const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 20 * Pi / 180, 30, 45);
  const std::vector<SliceObservation> slices =
    testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 20, 2.0), 0.0, rng);
  SolverOptions options;
  options.noiseSigma = 0.05;
  options.targets = targets;
  const PoseResult plain = SolvePose(pattern, slices, options);
  options.calibration.inPlaneScale = 0.01;
  const PoseResult folded = SolvePose(pattern, slices, options);
  const PoseResult wrong = SolvePose(pattern, Miscalibrated(slices, 1.01, 1.0), options);
  ASSERT_EQ(plain.predictedTRE.size(), targets.size());
  ASSERT_EQ(folded.predictedTRE.size(), targets.size());
  for (std::size_t t = 0; t < targets.size(); ++t)
  {
    // Where a 1% error moves the target: its point in the miscalibrated image, through the pose found there.
    const Vector3 shown = Miscalibrated(slices.front().plane, pose.deviceFromImage.Inverse()(targets[t]), 1.01, 1.0);
    const double  error = (wrong.deviceFromImage(shown) - targets[t]).norm();
    EXPECT_GT(folded.predictedTRE[t], plain.predictedTRE[t]);
    EXPECT_GT(folded.predictedTRE[t], 0.5 * error) << "target " << t;
    EXPECT_LT(folded.predictedTRE[t], 3 * error + plain.predictedTRE[t]) << "target " << t;
  }
}

} // namespace
} // namespace cfr
