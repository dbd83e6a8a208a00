/*=========================================================================
 *  The absolute verdict: a pose is Converged only if it fits within the expected
 *  noise, explains the frame and is significant against chance; otherwise it is refused with
 *  its own status and a message that says what is wrong.
 *=========================================================================*/
#include "cfrRobustSolver.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

TEST(Verdict, QuantilesAreCloseToTheExactValues)
{
  // χ² upper 1e-4 and F upper 1e-3 quantiles (numerical integration of the densities).
  const std::pair<int, double> chi2[] = {
    { 1, 15.137 }, { 2, 18.421 }, { 4, 23.513 }, { 10, 35.564 }, { 100, 161.319 }
  };
  for (const auto & [dof, exact] : chi2)
  {
    EXPECT_NEAR(ChiSquareQuantile(dof, 1e-4), exact, 0.08 * exact) << "dof " << dof;
  }
  // Paulson's approximation is poor for few denominator degrees of freedom, on the safe side.
  EXPECT_GE(FQuantile(4, 4, 1e-3), 53.44);
  EXPECT_LE(FQuantile(4, 4, 1e-3), 2.5 * 53.44);
  EXPECT_NEAR(FQuantile(10, 10, 1e-3), 8.754, 0.1 * 8.754);
  EXPECT_NEAR(FQuantile(20, 20, 1e-3), 4.290, 0.05 * 4.290);
}

TEST(Verdict, FalseAlarmsFallWithEvidenceAndRiseWithChance)
{
  EXPECT_EQ(Log10FalseAlarms(10, 3, 5, 1e-3), std::numeric_limits<double>::infinity())
    << "three points fit some pose exactly";
  EXPECT_LT(Log10FalseAlarms(10, 8, 5, 1e-3), Log10FalseAlarms(10, 6, 5, 1e-3));
  EXPECT_LT(Log10FalseAlarms(10, 6, 5, 1e-4), Log10FalseAlarms(10, 6, 5, 1e-2));
  EXPECT_LT(Log10FalseAlarms(10, 6, 5, 1e-2), Log10FalseAlarms(100, 6, 5, 1e-2))
    << "more points to choose from, more chance";
  EXPECT_LT(Log10FalseAlarms(10, 6, 5, 1e-2), Log10FalseAlarms(10, 6, 50, 1e-2)) << "more fiducials, more poses to try";
}

TEST(Verdict, ATubesPointsBetweenItsMatchedEndsAddNoSignificance)
{
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::mt19937_64                     rng(67);
  const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 20 * Pi / 180, 30, 45);
  const int                           count = 12;
  std::vector<std::vector<int>>       truth;
  const std::vector<SliceObservation> slices = testing::Observe(
    pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, count, 2.0), 0.0, rng, 2, 35.0, 3.0, &truth);
  const std::vector<Track> tracks = LinkTracks(slices);
  // The fiducials below `fiducials` matched in every slice, or in the lowest and highest only.
  const auto judge = [&](int fiducials, bool everySlice) {
    std::vector<LabelledPoint> points;
    for (int k = 0; k < count; ++k)
    {
      for (int p = 0; p < static_cast<int>(truth[k].size()); ++p)
      {
        if (truth[k][p] >= 0 && truth[k][p] < fiducials && (everySlice || k == 0 || k == count - 1))
        {
          points.push_back({ k, p, truth[k][p] });
        }
      }
    }
    EXPECT_EQ(points.size(), static_cast<std::size_t>(fiducials * (everySlice ? count : 2)));
    const std::vector<Vector2> residuals(points.size(), Vector2(0.1, 0.0));
    return JudgePose(pattern, slices, pose.deviceFromImage, points, residuals, tracks, 1.0, 0.2, "given", {});
  };
  const Verdict two = judge(2, true), twoEnds = judge(2, false), three = judge(3, true);
  EXPECT_EQ(two.pointsExplained, 2 * count);
  // Counted one by one, 24 points this close would be overwhelming; as two tubes they are not.
  EXPECT_GT(two.log10FalseAlarms, twoEnds.log10FalseAlarms - 10) << "a tube fitted at its ends fits between them";
  EXPECT_FALSE(two.significant) << "two tubes alone are no frame";
  EXPECT_LT(three.log10FalseAlarms, two.log10FalseAlarms - 5) << "a third tube is evidence";
}

TEST(Verdict, ARightPoseIsConvergedAndSaysHowWellItFits)
{
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::mt19937_64                     rng(61);
  const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 30 * Pi / 180, 30, 45);
  const std::vector<SliceObservation> slices =
    testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 12, 2.0), 0.2, rng, 2);
  const PoseResult r = SolvePose(pattern, slices);
  ASSERT_EQ(r.status, PoseStatus::Converged) << r.message;
  const Verdict & v = r.verdict;
  EXPECT_TRUE(v.Passed());
  EXPECT_EQ(v.expectedSigmaSource, "default");
  EXPECT_DOUBLE_EQ(v.expectedSigma, 0.75);
  EXPECT_EQ(v.residualDof, 2 * v.pointsExplained - 6);
  EXPECT_LT(v.residualChiSquare, v.residualBound);
  EXPECT_EQ(v.crossingsFound, v.crossingsPredicted);
  EXPECT_EQ(v.pointsTotal, v.pointsExplained + 24) << "the strays are left out";
  EXPECT_LT(v.log10FalseAlarms, -20);
}

TEST(Verdict, TheWrongPatternIsRefusedAndSaysWhy)
{
  // Seven axial slices of the Z-frame, solved with the paper's pattern: the rods make seven
  // straight tracks that no placement of the helices explains.
  const FiducialPattern zframe = FiducialPattern::ZFrame(), paper = FiducialPattern::Paper();
  std::mt19937_64       rng(62);
  RigidTransform        truth;
  truth.R = RotationFromVector(Vector3(0.05, -0.03, 0.4));
  truth.b = Vector3(3, -5, 2);
  std::vector<ImagePlane> planes;
  for (int k = 0; k < 7; ++k)
  {
    planes.push_back(ImagePlane::FromNormal(Vector3(0, 0, 2.4 * (k - 3)), Vector3::UnitZ()));
  }
  const std::vector<SliceObservation> slices = testing::Observe(zframe, truth, planes, 0.25, rng);
  const PoseResult                    r = SolvePose(paper, slices);
  ASSERT_TRUE(r.status == PoseStatus::PatternMismatch) << ToString(r.status) << ": " << r.message;
  EXPECT_NE(r.message.find("the pattern does not fit"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("is the pattern right?"), std::string::npos) << r.message;
  EXPECT_FALSE(r.Succeeded());
}

TEST(Verdict, AnOptimisticNoiseIsRefusedWithTheResidualItSaw)
{
  // σ = 0.4 mm in the data, 0.05 mm claimed: the residual test fails.
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::mt19937_64                     rng(63);
  const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 30 * Pi / 180, 30, 45);
  const std::vector<SliceObservation> slices =
    testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 10, 2.0), 0.4, rng);
  SolverOptions options;
  options.noiseSigma = 0.05;
  const PoseResult r = SolvePose(pattern, slices, options);
  ASSERT_EQ(r.status, PoseStatus::PatternMismatch) << r.message;
  EXPECT_FALSE(r.verdict.residualConsistent);
  EXPECT_NE(r.message.find("where 0.071 mm is expected"), std::string::npos) << r.message;
  options.noiseSigma = 0.4;
  EXPECT_EQ(SolvePose(pattern, slices, options).status, PoseStatus::Converged);
}

// 16 slices 2 mm apart across the middle of the frame (noise 0.1 mm, seeded), the points beyond
// the frame's axis cut off at plane coordinate x = `cut`.
testing::SlicePose
HalfCutFrame(const FiducialPattern & pattern, int seed, double & cut, std::vector<SliceObservation> & slices)
{
  std::mt19937_64          rng(seed);
  const testing::SlicePose pose = testing::RandomFullCut(pattern, rng, 20 * Pi / 180, 30, 45);
  slices = testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 16, 2.0), 0.1, rng);
  cut = pose.plane.ToPlane(pose.deviceFromImage.Inverse()(Vector3(0, 0, 37.5))).x();
  for (SliceObservation & s : slices)
  {
    s.points.erase(std::remove_if(s.points.begin(),
                                  s.points.end(),
                                  [&](const ObservedPoint & p) { return s.plane.ToPlane(p.position).x() > cut; }),
                   s.points.end());
  }
  return pose;
}

TEST(Verdict, OnlyTheImagedFieldCountsForTheCrossingsThatMustShow)
{
  // The frame half outside the field of view: its crossings there are not missing, they were
  // not imaged. With the field given the verdict counts only what it could see.
  const FiducialPattern         pattern = FiducialPattern::Paper();
  double                        cut = 0;
  std::vector<SliceObservation> slices;
  HalfCutFrame(pattern, 64, cut, slices);
  const PoseResult blind = SolvePose(pattern, slices);
  for (SliceObservation & s : slices)
  {
    s.fieldMin = Vector2(-1000, -1000);
    s.fieldMax = Vector2(cut - 1.5, 1000);
  }
  const PoseResult seen = SolvePose(pattern, slices);
  ASSERT_EQ(seen.status, PoseStatus::Converged) << seen.message;
  EXPECT_EQ(seen.verdict.crossingsFound, seen.verdict.crossingsPredicted);
  EXPECT_GT(blind.verdict.crossingsPredicted, blind.verdict.crossingsFound)
    << "without the field the cut-off crossings count as missing";
}

// The same frame with its far half cut off and no field given, over 16 seeds: the true pose
// explains every point but finds fewer than half the crossings it predicts (the cut-off ones
// count as missing), so it fails the verdict's (b). A search that dropped it for that would run to
// 140,000–200,000 hypotheses, and could end Converged 116 mm off (seed 64 as clang draws it)
// with a pose that leaves 9 of 33 points out yet finds 51% of its crossings. The true pose is
// always followed up, and a pose that explains the frame but
// fits the points worse than one ranked behind it is not trusted alone (Ambiguous). Each set must
// end well within the budget, never Converged away from the truth, and Ambiguous only with the
// truth among its poses, with σ unknown and with the σ the image allows given. (Seed 76, its true
// pose complete, spent the whole budget: the search's stopping rule with σ unknown asked a fit
// within 5% of a tube per point, this noise gives 4.7% rms; now 6%, or the image's σ.)
TEST(Verdict, AFrameHalfOutsideAnUnboundedFieldIsNeverConvergedWrong)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  for (int seed = 60; seed <= 76; ++seed)
  {
    double                        cut = 0;
    std::vector<SliceObservation> slices;
    const testing::SlicePose      pose = HalfCutFrame(pattern, seed, cut, slices);
    const auto                    right = [&](const RigidTransform & T) {
      double worst = 0;
      for (const Vector3 & x : { Vector3(0, 0, 0), Vector3(60, 0, 0), Vector3(0, 60, 75), Vector3(0, 0, 75) })
      {
        worst = std::max(worst, (T(pose.deviceFromImage.Inverse()(x)) - x).norm());
      }
      return worst < 1.0;
    };
    for (const double expected : { 0.0, 0.1 })
    {
      SolverOptions options;
      options.expectedNoiseSigma = expected; // unknown; then the σ the image allows
      const PoseResult  r = SolvePose(pattern, slices, options);
      const std::string which =
        "seed " + std::to_string(seed) + ", expected σ " + std::to_string(expected) + ": " + r.message;
      EXPECT_LE(r.search.hypotheses, 20000) << which;
      EXPECT_NE(r.status, PoseStatus::BudgetSpent) << which;
      if (r.status == PoseStatus::Converged)
      {
        EXPECT_TRUE(right(r.deviceFromImage)) << which;
      }
      if (r.status == PoseStatus::Ambiguous)
      {
        EXPECT_TRUE(right(r.deviceFromImage) || std::any_of(r.alternatives.begin(), r.alternatives.end(), right))
          << which;
      }
    }
  }
}

TEST(Verdict, AmbiguousResultsKeepEveryPoseWithItsFitAndPredictedTRE)
{
  const FiducialPattern pattern = FiducialPattern::ZFrame();
  std::mt19937_64       rng(65);
  RigidTransform        truth;
  truth.R = RotationFromVector(Vector3(0.1, 0.05, 2.0));
  truth.b = Vector3(-4, 6, 1);
  const std::vector<ImagePlane> planes =
    testing::SliceStack(ImagePlane::FromNormal(Vector3::Zero(), Vector3::UnitZ()), 6, 3.0);
  SolverOptions options;
  options.targets = { Vector3(0, 0, 0), Vector3(30, 30, 60) };
  const PoseResult r = SolvePose(pattern, testing::Observe(pattern, truth, planes, 0.2, rng), options);
  ASSERT_EQ(r.status, PoseStatus::Ambiguous) << r.message;
  ASSERT_EQ(r.alternativeFits.size(), r.alternatives.size());
  ASSERT_EQ(r.alternativeFits.size(), 1u);
  const AlternativePose & a = r.alternativeFits[0];
  EXPECT_EQ(a.pointsUsed, 42);
  EXPECT_NEAR(a.rmsResidual, r.rmsResidual, 0.2 * r.rmsResidual) << "the mirror fits as well";
  ASSERT_EQ(a.predictedTRE.size(), options.targets.size());
  EXPECT_TRUE(a.hasCovariance);
  EXPECT_TRUE(r.verdict.Passed()) << "each pose is a frame that fits; only which one is unknown";
}

} // namespace
} // namespace cfr
