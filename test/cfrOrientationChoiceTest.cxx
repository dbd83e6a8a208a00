/*=========================================================================
 *  CurveFiducialRegistration — tests of the orientation choice for symmetric frames.
 *=========================================================================*/
#include "cfrOrientationChoice.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

#include <iostream>
#include <random>

using namespace cfr;

namespace
{
// The Z-frame, imaged axially with its +z toward the head (+S), centroids with 0.2 mm noise.
struct ZFrameScan
{
  FiducialPattern               pattern = FiducialPattern::ZFrame();
  RigidTransform                imageFromDevice;
  std::vector<SliceObservation> slices;
  ZFrameScan(double zSign)
  {
    imageFromDevice.R = Eigen::AngleAxisd(0.2, Vector3::UnitZ()).toRotationMatrix() *
                        Eigen::AngleAxisd(0.05, Vector3::UnitX()).toRotationMatrix();
    if (zSign < 0)
    {
      imageFromDevice.R = imageFromDevice.R * Eigen::AngleAxisd(3.14159265358979, Vector3::UnitY()).toRotationMatrix();
    }
    imageFromDevice.b = { 5, -10, -100 };
    std::mt19937_64                  rng(11);
    std::normal_distribution<double> noise(0.0, 0.2);
    for (double z : { -110.0, -105.0, -100.0, -95.0, -90.0 })
    {
      ImagePlane plane;
      plane.origin = { 0, 0, z };
      SliceObservation s = cfr::testing::SimulateSlice(pattern, imageFromDevice.Inverse(), plane, false);
      for (ObservedPoint & p : s.points)
      {
        const std::array<double, 2> d = cfr::testing::Draws<2>(noise, rng);
        p.position += d[0] * plane.u + d[1] * plane.v;
      }
      slices.push_back(s);
    }
  }
};

double
RotationError(const Matrix3 & a, const Matrix3 & b)
{
  return VectorFromRotation(a.transpose() * b).norm();
}
} // namespace

TEST(OrientationChoice, TheGivenDirectionPicksTheTruePoseOfTheSymmetricZFrame)
{
  for (double zSign : { 1.0, -1.0 })
  {
    ZFrameScan    scan(zSign);
    SolverOptions options;
    options.targets = { Vector3(0, 0, 0) };
    const PoseResult ambiguous = SolvePose(scan.pattern, scan.slices, options);
    ASSERT_EQ(ambiguous.status, PoseStatus::Ambiguous) << ambiguous.message;
    ASSERT_FALSE(ambiguous.alternatives.empty());

    const PoseResult chosen = ChooseOrientation(scan.pattern,
                                                scan.slices,
                                                ambiguous,
                                                Vector3::UnitZ(),
                                                AnatomicalDirection(zSign > 0 ? "superior" : "inferior"),
                                                options);
    ASSERT_EQ(chosen.status, PoseStatus::Converged) << chosen.message;
    const RigidTransform imageFromDevice = chosen.deviceFromImage.Inverse();
    EXPECT_LT(RotationError(imageFromDevice.R, scan.imageFromDevice.R), 0.01);
    EXPECT_LT((imageFromDevice.b - scan.imageFromDevice.b).norm(), 0.5);
    EXPECT_TRUE(chosen.alternatives.empty());
    EXPECT_GT(chosen.rmsResidual, 0.05);
    EXPECT_LT(chosen.rmsResidual, 0.5);
    EXPECT_TRUE(chosen.hasCovariance);
    ASSERT_EQ(chosen.predictedTRE.size(), 1u);
    EXPECT_LT(chosen.predictedTRE[0], 1.0);

    // A direction perpendicular to both poses' axes decides nothing.
    const PoseResult undecided =
      ChooseOrientation(scan.pattern, scan.slices, ambiguous, Vector3::UnitZ(), AnatomicalDirection("left"), options);
    EXPECT_EQ(undecided.status, PoseStatus::Ambiguous);
    EXPECT_NE(undecided.message.find("does not decide"), std::string::npos);
  }
  EXPECT_THROW(AnatomicalDirection("up"), std::invalid_argument);
}

TEST(OrientationChoice, ThePoseFacingTheGivenWayMustPassTheVerdictToo)
{
  // The alternative chosen by the direction is relabelled and refined on points that are not
  // where the frame puts them (1.5 mm off each, σ given as 0.2 mm): it must not be Converged.
  ZFrameScan    scan(1.0);
  SolverOptions options;
  options.noiseSigma = 0.2;
  const PoseResult ambiguous = SolvePose(scan.pattern, scan.slices, options);
  ASSERT_EQ(ambiguous.status, PoseStatus::Ambiguous) << ambiguous.message;
  ASSERT_EQ(ambiguous.alternativeFits.size(), 1u);
  EXPECT_TRUE(ambiguous.alternativeFits[0].verdict.Passed()) << "each alternative carries its own verdict";
  const RigidTransform & alternative = ambiguous.alternatives[0];
  const std::string      facing = (alternative.R.transpose() * Vector3::UnitZ()).z() > 0 ? "superior" : "inferior";

  const PoseResult chosen =
    ChooseOrientation(scan.pattern, scan.slices, ambiguous, Vector3::UnitZ(), AnatomicalDirection(facing), options);
  ASSERT_EQ(chosen.status, PoseStatus::Converged) << chosen.message;
  EXPECT_TRUE(chosen.verdict.Passed());
  EXPECT_TRUE(chosen.scale.estimated) << "the chosen pose's scale is checked";
  EXPECT_EQ(chosen.search.hypotheses, ambiguous.search.hypotheses);

  std::vector<SliceObservation>    moved = scan.slices;
  std::mt19937_64                  rng(12);
  std::normal_distribution<double> off(0.0, 1.5);
  for (SliceObservation & s : moved)
  {
    for (ObservedPoint & p : s.points)
    {
      const std::array<double, 2> d = cfr::testing::Draws<2>(off, rng);
      p.position += d[0] * s.plane.u + d[1] * s.plane.v;
    }
  }
  const PoseResult refused =
    ChooseOrientation(scan.pattern, moved, ambiguous, Vector3::UnitZ(), AnatomicalDirection(facing), options);
  std::cout << "  refused: " << ToString(refused.status) << ": " << refused.message << "\n";
  ASSERT_EQ(refused.status, PoseStatus::PatternMismatch) << refused.message;
  EXPECT_NE(refused.message.find("does not fit"), std::string::npos) << refused.message;
  EXPECT_FALSE(refused.verdict.residualConsistent);
  EXPECT_GE(refused.verdict.pointsExplained, 20) << "enough points relabelled that only the verdict can refuse it";
}
