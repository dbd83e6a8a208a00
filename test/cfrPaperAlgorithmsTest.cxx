/*=========================================================================
 *  The seed paper's section 4, reproduced for both of its algorithms.
 *=========================================================================*/
#include "cfrPaperAlgorithms.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

} // namespace

// Readable parameter names in ctest's list.
void
PrintTo(Algorithm algorithm, std::ostream * os)
{
  *os << ToString(algorithm);
}
void
PrintTo(StartingPoint start, std::ostream * os)
{
  const char * names[] = { "MidLength", "MidLengthHorn", "Given", "Robust" };
  *os << names[static_cast<int>(start)];
}

namespace
{
class PaperExperiment : public ::testing::TestWithParam<std::tuple<Algorithm, StartingPoint>>
{};

TEST_P(PaperExperiment, RecoversThePoseToTheTolerance)
{
  const auto [algorithm, start] = GetParam();
  const FiducialPattern pattern = FiducialPattern::Paper();
  SolverOptions         options;
  options.algorithm = algorithm;
  options.start = start;
  std::printf("%-7s %-8s %-12s %-12s %s\n", ToString(algorithm), "case", "eps1", "eps2", "iterations");
  for (const PaperCase & c : PaperSection4Cases())
  {
    const std::vector<SliceObservation> slices{ testing::SimulateSlice(pattern, c.deviceFromImage, ImagePlane()) };
    ASSERT_EQ(slices[0].points.size(), 5u) << c.name;
    const PoseResult r = SolvePose(pattern, slices, options);
    const auto [e1, e2] = testing::PoseErrors(c.deviceFromImage, r.deviceFromImage);
    std::printf("%-7s %-8s %-12.3e %-12.3e %d\n", ToString(algorithm), c.name.c_str(), e1, e2, r.iterations);
    EXPECT_EQ(r.status, PoseStatus::Converged) << c.name << ": " << r.message;
    EXPECT_LE(e1, 1e-6) << c.name;
    EXPECT_LE(e2, 1e-6) << c.name;
    EXPECT_LT(r.rmsResidual, 1e-6) << c.name;
    EXPECT_EQ(r.slices[0].pointsUsed, 5) << c.name;
  }
}

INSTANTIATE_TEST_SUITE_P(Section4, PaperExperiment,
                         ::testing::Values(std::make_tuple(Algorithm::PaperDistance, StartingPoint::MidLength),
                                           std::make_tuple(Algorithm::PaperJoint, StartingPoint::MidLengthHorn)),
                         [](const auto & info) { return std::string(ToString(std::get<0>(info.param))); });

TEST(PaperAlgorithms, JointFromIdentityFailsVisiblyForAHalfTurn)
{
  // The measured weakness of algorithm 2: from R = I a 180° roll is out of reach. It must say
  // so rather than hand back a wrong pose as converged.
  const FiducialPattern pattern = FiducialPattern::Paper();
  RigidTransform        truth;
  truth.R = testing::RotationZ(Pi);
  truth.b = Vector3(0, 0, 40);
  SolverOptions options;
  options.algorithm = Algorithm::PaperJoint;
  options.start = StartingPoint::MidLength;
  const PoseResult r = SolvePose(pattern, { testing::SimulateSlice(pattern, truth, ImagePlane()) }, options);
  const bool       right = testing::PoseErrors(truth, r.deviceFromImage).first < 1e-6;
  EXPECT_TRUE(right || r.status != PoseStatus::Converged) << "a wrong pose reported as converged";
}

TEST(PaperAlgorithms, ObliqueSlicesFromAGivenStartConvergeQuadratically)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::mt19937_64       rng(5);
  for (Algorithm algorithm : { Algorithm::PaperDistance, Algorithm::PaperJoint })
  {
    for (int trial = 0; trial < 20; ++trial)
    {
      RigidTransform truth;
      truth.R = RotationFromVector(Vector3(0.3 * std::sin(trial), 0.3 * std::cos(trial), 0.5 * trial));
      truth.b = Vector3(2, -1, 25 + trial);
      const SliceObservation slice = testing::SimulateSlice(pattern, truth, ImagePlane());
      if (slice.points.size() != 5)
      {
        continue;
      }
      SolverOptions options;
      options.algorithm = algorithm;
      options.start = StartingPoint::Given;
      options.initialDeviceFromImage.R = RotationFromVector(Vector3(0.02, -0.01, 0.03)) * truth.R;
      options.initialDeviceFromImage.b = truth.b + Vector3(0.5, -0.3, 1.0);
      const PoseResult r = SolvePose(pattern, { slice }, options);
      const auto [e1, e2] = testing::PoseErrors(truth, r.deviceFromImage);
      EXPECT_EQ(r.status, PoseStatus::Converged) << ToString(algorithm) << " trial " << trial << ": " << r.message;
      EXPECT_LT(e1, 1e-9) << ToString(algorithm) << " trial " << trial;
      EXPECT_LT(e2, 1e-7) << ToString(algorithm) << " trial " << trial;
      EXPECT_LT(r.iterations, 30) << "a tilted slice is not degenerate: Newton-fast";
    }
  }
}

TEST(PaperAlgorithms, MultipleSlicesAreUsedJointly)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  RigidTransform        truth;
  truth.R = RotationFromVector(Vector3(0.1, -0.2, 2.0));
  truth.b = Vector3(1, 2, 30);
  std::vector<SliceObservation> slices;
  for (int k = 0; k < 5; ++k)
  {
    ImagePlane plane;
    plane.origin = Vector3(0, 0, 4.0 * k);
    slices.push_back(testing::SimulateSlice(pattern, truth, plane));
  }
  for (Algorithm algorithm : { Algorithm::PaperDistance, Algorithm::PaperJoint })
  {
    SolverOptions options;
    options.algorithm = algorithm;
    options.start = StartingPoint::MidLengthHorn;
    const PoseResult r = SolvePose(pattern, slices, options);
    ASSERT_EQ(r.status, PoseStatus::Converged) << ToString(algorithm) << ": " << r.message;
    const auto [e1, e2] = testing::PoseErrors(truth, r.deviceFromImage);
    EXPECT_LT(e1, 1e-7) << ToString(algorithm);
    EXPECT_LT(e2, 1e-5) << ToString(algorithm);
    for (const SliceResult & s : r.slices)
    {
      EXPECT_TRUE(s.used);
      EXPECT_EQ(s.pointsUsed, 5);
    }
  }
}

TEST(PaperAlgorithms, NoisyCentroidsConvergeAndAreJudgedByTheirInPlaneResiduals)
{
  const FiducialPattern            pattern = FiducialPattern::Paper();
  std::mt19937_64                  rng(9);
  std::normal_distribution<double> noise(0.0, 0.1);
  RigidTransform                   truth;
  truth.R = RotationFromVector(Vector3(0.15, -0.1, 0.8));
  truth.b = Vector3(1, -2, 30);
  std::vector<SliceObservation> slices;
  for (int k = 0; k < 10; ++k)
  {
    ImagePlane plane;
    plane.origin = Vector3(0, 0, 2.0 * k);
    SliceObservation slice = testing::SimulateSlice(pattern, truth, plane);
    for (ObservedPoint & p : slice.points)
    {
      const std::array<double, 2> d = testing::Draws<2>(noise, rng); // in one order under every compiler
      p.position += d[0] * plane.u + d[1] * plane.v;                 // centroids move in their plane
    }
    slices.push_back(slice);
  }
  SolverOptions options;
  options.algorithm = Algorithm::PaperJoint;
  options.start = StartingPoint::MidLengthHorn;
  const PoseResult r = SolvePose(pattern, slices, options);
  ASSERT_EQ(r.status, PoseStatus::Converged) << r.message;
  EXPECT_GT(r.rmsResidual, 0.03) << "noise shows in the residuals";
  EXPECT_LT(r.rmsResidual, 0.3);
  EXPECT_LT(testing::PoseErrors(truth, r.deviceFromImage).second, 1.0);
  // Asked for a fit tighter than the noise allows, it says Failed rather than Converged.
  options.residualTolerance = 0.01;
  EXPECT_EQ(SolvePose(pattern, slices, options).status, PoseStatus::Failed);
}

TEST(PaperAlgorithms, WithoutLabelsTheyRefuseInsteadOfGuessing)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  RigidTransform        truth;
  truth.b = Vector3(0, 0, 30);
  const std::vector<SliceObservation> slices{ testing::SimulateSlice(pattern, truth, ImagePlane(), false) };
  for (Algorithm algorithm : { Algorithm::PaperDistance, Algorithm::PaperJoint })
  {
    SolverOptions options;
    options.algorithm = algorithm;
    const PoseResult r = SolvePose(pattern, slices, options);
    EXPECT_EQ(r.status, PoseStatus::UnderDetermined) << ToString(algorithm);
    EXPECT_FALSE(r.message.empty());
    EXPECT_FALSE(r.slices[0].used);
  }
}

// Residuals use the robust solver's model: a crossing just past a fiducial's end (the line
// ends at z = 75 mm) counts up to two tube diameters on, and not beyond.
TEST(PaperAlgorithms, ResidualsCountCrossingsJustPastAnEnd)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  for (const double z : { 74.0, 76.0, 75.0 + 2.5 * pattern.GetTubeDiameter() })
  {
    SliceObservation slice;
    slice.plane = ImagePlane::FromNormal(Vector3(0, 0, z), Vector3::UnitZ());
    ObservedPoint point;
    point.position = pattern.Curve(0).Position(z) + Vector3(0.3, 0.4, 0); // the line continued, 0.5 mm off in the plane
    slice.points.push_back(point);
    PoseResult result; // deviceFromImage = identity
    result.slices.resize(1);
    result.slices[0].used = true;
    result.slices[0].labels = { 0 };
    ComputeResiduals(pattern, { slice }, result);
    if (z <= 75 + 2 * pattern.GetTubeDiameter())
    {
      EXPECT_NEAR(result.slices[0].residuals[0], 0.5, 1e-9) << "z " << z;
      EXPECT_EQ(result.slices[0].pointsUsed, 1);
    }
    else
    {
      EXPECT_TRUE(std::isnan(result.slices[0].residuals[0])) << "z " << z;
      EXPECT_EQ(result.slices[0].pointsUsed, 0);
    }
  }
}

TEST(PaperAlgorithms, IterationLimitIsReportedAsNotConverged)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  RigidTransform        truth;
  truth.R = testing::RotationZ(0.7);
  truth.b = Vector3(0, 0, 20);
  for (Algorithm algorithm : { Algorithm::PaperDistance, Algorithm::PaperJoint })
  {
    SolverOptions options;
    options.algorithm = algorithm;
    options.start = StartingPoint::MidLengthHorn;
    options.maxIterations = 2;
    const PoseResult r = SolvePose(pattern, { testing::SimulateSlice(pattern, truth, ImagePlane()) }, options);
    EXPECT_NE(r.status, PoseStatus::Converged) << ToString(algorithm);
    EXPECT_EQ(r.iterations, 2) << ToString(algorithm);
  }
}

} // namespace
} // namespace cfr
