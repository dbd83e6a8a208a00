/*=========================================================================
 *  Noise and model error apart, the split test, the scale judged in millimetres.
 *=========================================================================*/
#include "cfrPatternFile.h"
#include "cfrRegistrationReport.h"
#include "cfrRobustSolver.h"
#include "cfrTestUtilities.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

// A stack of `n` slices `spacing` mm apart through the middle of the N-localizer, tilted ≤ 10°.
testing::SlicePose
MiddleCut(const FiducialPattern & pattern, std::mt19937_64 & rng)
{
  return testing::RandomFullCut(pattern, rng, 10 * Pi / 180, 50, 70);
}

// The frame as built: each rod's ends displaced by `sd` mm per axis, its offset and tilt.
FiducialPattern
AsBuilt(const FiducialPattern & drawing, double sd, std::mt19937_64 & rng)
{
  std::normal_distribution<double> g(0.0, sd);
  std::vector<Fiducial>            f;
  for (const Fiducial & x : drawing.GetFiducials())
  {
    const Vector3 a = x.curve.Position(x.curve.GetS0()) + Vector3(g(rng), g(rng), g(rng));
    const Vector3 b = x.curve.Position(x.curve.GetS1()) + Vector3(g(rng), g(rng), g(rng));
    f.push_back({ x.name, FiducialCurve::Segment(a, b) });
  }
  return FiducialPattern(drawing.GetName(), drawing.GetTubeDiameter(), std::move(f));
}

// Where point y shows in an image whose pixel spacing is `inPlane` times, and slice spacing
// `through` times, the truth (about the first slice's origin).
std::vector<SliceObservation>
Miscalibrated(std::vector<SliceObservation> slices, double inPlane, double through)
{
  const ImagePlane first = slices.front().plane;
  const auto       move = [&](const Vector3 & y) -> Vector3 {
    const Vector3 d = y - first.origin;
    const double  h = d.dot(first.Normal());
    return first.origin + inPlane * (d - h * first.Normal()) + through * h * first.Normal();
  };
  for (SliceObservation & s : slices)
  {
    s.plane.origin = move(s.plane.origin);
    for (ObservedPoint & p : s.points)
    {
      p.position = move(p.position);
    }
  }
  return slices;
}

TEST(NoiseEstimate, TracksGiveTheCentroidNoiseWithinTwentyPercent)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::mt19937_64       rng(71);
  for (const double sigma : { 0.05, 0.2 })
  {
    const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 20 * Pi / 180, 30, 45);
    const std::vector<SliceObservation> slices =
      testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 30, 1.0), sigma, rng);
    const NoiseEstimate n = EstimateTrackNoise(slices, LinkTracks(slices));
    ASSERT_TRUE(n.estimated);
    EXPECT_GE(n.tracks, 4);
    EXPECT_NEAR(n.sigma, sigma, 0.2 * sigma) << n.differences << " differences";
  }
  // No tracks in single oblique slices: no estimate, not a guess.
  const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 20 * Pi / 180, 30, 45);
  const std::vector<SliceObservation> one = testing::Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.1, rng);
  EXPECT_FALSE(EstimateTrackNoise(one, LinkTracks(one)).estimated);
}

TEST(ErrorModel, AnExactFrameShowsNoModelErrorAndTheSplitHolds)
{
  const FiducialPattern pattern = FiducialPattern::NLocalizer();
  std::mt19937_64       rng(72);
  int                   explained = 0, splitsHeld = 0;
  const int             trials = 6;
  for (int trial = 0; trial < trials; ++trial)
  {
    const testing::SlicePose            pose = MiddleCut(pattern, rng);
    const std::vector<SliceObservation> slices =
      testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 40, 1.0), 0.1, rng);
    SolverOptions options;
    options.targets = { Vector3(0, 0, 60), Vector3(80, 80, 100) };
    const PoseResult r = SolvePose(pattern, slices, options);
    ASSERT_EQ(r.status, PoseStatus::Converged) << r.message;
    ASSERT_TRUE(r.errorModel.estimated);
    EXPECT_EQ(r.errorModel.noiseSource, "tracks");
    EXPECT_NEAR(r.errorModel.noiseSigma, 0.1, 0.02);
    EXPECT_TRUE(r.errorModel.withinTolerance);
    EXPECT_TRUE(r.verdict.withinTolerance);
    explained += r.errorModel.noiseExplainsResidual;
    ASSERT_TRUE(r.split.computed) << r.split.message;
    ASSERT_EQ(r.split.splits.size(), 2u);
    splitsHeld += r.split.maxRatio <= SplitTest::Limit;
    EXPECT_TRUE(r.verdict.warnings.empty()) << r.verdict.warnings.front();
  }
  EXPECT_EQ(explained, trials) << "noise alone explains an exact frame's residual";
  EXPECT_EQ(splitsHeld, trials) << "the halves of an exact frame agree within their predicted errors";
}

TEST(ErrorModel, ABuiltFramesErrorIsMeasuredAndItsPredictedTREHolds)
{
  // Rods 0.3 mm off their drawing, 0.05 mm noise: the white-noise error bar is several times too
  // small; the noise and model error apart must hold, at the targets and in the split test.
  const FiducialPattern      drawing = FiducialPattern::NLocalizer();
  std::mt19937_64            rng(73);
  const std::vector<Vector3> targets{ Vector3(0, 0, 60), Vector3(60, -60, 140), Vector3(-95, 60, 0) };
  double                     actual = 0, predicted = 0, white = 0;
  int                        warned = 0, splitHeld = 0, splitWhiteFailed = 0;
  const int                  trials = 12;
  for (int trial = 0; trial < trials; ++trial)
  {
    const FiducialPattern               built = AsBuilt(drawing, 0.3, rng);
    const testing::SlicePose            pose = MiddleCut(drawing, rng);
    const std::vector<SliceObservation> slices =
      testing::Observe(built, pose.deviceFromImage, testing::SliceStack(pose.plane, 60, 1.0), 0.05, rng);
    SolverOptions options;
    options.targets = targets;
    const PoseResult r = SolvePose(drawing, slices, options);
    ASSERT_TRUE(r.status == PoseStatus::Converged || r.status == PoseStatus::PatternMismatch) << r.message;
    ASSERT_TRUE(r.errorModel.estimated && r.hasCovariance);
    EXPECT_FALSE(r.errorModel.noiseExplainsResidual);
    EXPECT_NEAR(r.errorModel.noiseSigma, 0.05, 0.01);
    EXPECT_GT(r.errorModel.offsetSigma, 0.05);
    warned += !r.verdict.withinTolerance && !r.verdict.warnings.empty();
    for (std::size_t t = 0; t < targets.size(); ++t)
    {
      const double e = (r.deviceFromImage(pose.deviceFromImage.Inverse()(targets[t])) - targets[t]).norm();
      actual += e * e;
      predicted += r.predictedTRE[t] * r.predictedTRE[t];
      const double fit =
        r.errorModel.noiseTRE[t] * r.noiseSigma / r.errorModel.noiseSigma; // the fit's σ as white noise
      white += fit * fit;
    }
    splitHeld += r.split.computed && r.split.maxRatio <= SplitTest::Limit;
    splitWhiteFailed += r.split.computed && r.split.maxWhiteRatio > SplitTest::Limit;
  }
  const double ratio = std::sqrt(actual / predicted);
  std::cout << "actual / predicted TRE " << ratio << ", actual / white-noise prediction " << std::sqrt(actual / white)
            << "\n";
  EXPECT_GT(ratio, 0.5) << "the predicted TRE is not far too large";
  EXPECT_LT(ratio, 1.5) << "the predicted TRE holds";
  EXPECT_GT(std::sqrt(actual / white), 2.0) << "noise alone would not hold";
  EXPECT_EQ(warned, trials) << "a frame 0.3 mm off its drawing is beyond its 0.1 mm tolerance";
  EXPECT_GE(splitHeld, trials - 1);
  EXPECT_GE(splitWhiteFailed, trials / 2) << "the white-noise model fails the split test";
}

TEST(ErrorModel, APatternsToleranceCoversAFrameBuiltWithinIt)
{
  const FiducialPattern drawing = FiducialPattern::NLocalizer();
  std::mt19937_64       rng(74);
  FiducialPattern       tolerant = drawing;
  tolerant.SetTolerance(0.5);
  const FiducialPattern               built = AsBuilt(drawing, 0.3, rng);
  const testing::SlicePose            pose = MiddleCut(drawing, rng);
  const std::vector<SliceObservation> slices =
    testing::Observe(built, pose.deviceFromImage, testing::SliceStack(pose.plane, 60, 1.0), 0.05, rng);
  const PoseResult strict = SolvePose(drawing, slices);
  const PoseResult loose = SolvePose(tolerant, slices);
  EXPECT_FALSE(strict.verdict.withinTolerance);
  EXPECT_TRUE(loose.verdict.withinTolerance)
    << loose.errorModel.toleranceChiSquare << " > " << loose.errorModel.toleranceBound;
  EXPECT_NEAR(loose.errorModel.toleranceRms, 0.5, 1e-12);
}

// The scale judged in millimetres: exact geometry reads 1 within 0.1% with no warning; a 1%
// in-plane, a 1% through-plane and a 2% in-plane error are each flagged with the size in mm.
TEST(ScaleInMillimetres, ExactIsQuietAndEachSpacingErrorIsFlaggedInMillimetres)
{
  const FiducialPattern pattern = FiducialPattern::NLocalizer();
  std::mt19937_64       rng(75);
  for (int trial = 0; trial < 4; ++trial)
  {
    const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 30 * Pi / 180, 50, 70);
    const std::vector<SliceObservation> slices =
      testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 40, 1.0), 0.05, rng);
    const PoseResult exact = SolvePose(pattern, slices);
    ASSERT_EQ(exact.status, PoseStatus::Converged) << exact.message;
    ASSERT_TRUE(exact.scale.separate && exact.scale.inMillimetres);
    EXPECT_NEAR(exact.scale.inPlane, 1.0, 1e-3);
    EXPECT_NEAR(exact.scale.throughPlane, 1.0, 1e-3);
    EXPECT_FALSE(exact.scale.warning) << exact.scale.message;
    for (const auto & [inPlane, through] : { std::pair(1.01, 1.0), std::pair(1.0, 1.01), std::pair(1.02, 1.0) })
    {
      const PoseResult r = SolvePose(pattern, Miscalibrated(slices, inPlane, through));
      ASSERT_TRUE(r.scale.estimated) << r.message;
      EXPECT_TRUE(r.scale.warning) << inPlane << " " << through << ": " << r.scale.message;
      EXPECT_NE(r.scale.message.find(" mm (predicted TRE there"), std::string::npos) << r.scale.message;
      EXPECT_NE(r.scale.message.find("check the scanner's calibration / the slice positions"), std::string::npos);
      EXPECT_NE(r.scale.message.find(inPlane > 1 ? "in-plane" : "through-plane"), std::string::npos) << r.scale.message;
      EXPECT_GT(inPlane > 1 ? r.scale.inPlaneEffect : r.scale.throughPlaneEffect, r.scale.referenceTRE);
      const bool named = r.status == PoseStatus::Converged ||
                         r.message.find("the image's scale does not match the frame") != std::string::npos;
      EXPECT_TRUE(named) << ToString(r.status) << ": " << r.message;
    }
  }
}

TEST(PatternTolerance, ReadFromThePatternFileAndRefusedWhenNotPositive)
{
  const std::string head = R"({"format": "curve-fiducial-pattern", "version": 1, "name": "t", "units": "mm",
    "tube_diameter_mm": 2, )";
  const std::string rods =
    R"("fiducials": [{"name": "a", "type": "line", "point": [0,0,0], "direction": [0,0,1], "range": [0,50],
      "tolerance_mm": 0.3},
    {"name": "b", "type": "line", "point": [30,0,0], "direction": [0,0,1], "range": [0,50]},
    {"name": "c", "type": "line", "point": [0,30,0], "direction": [1,0,1], "range": [0,50]}]})";
  const FiducialPattern p = ParsePattern(head + R"("tolerance_mm": 0.2, )" + rods, "t.json");
  EXPECT_DOUBLE_EQ(p.GetTolerance(), 0.2);
  EXPECT_DOUBLE_EQ(p.ToleranceOf(0), 0.3);
  EXPECT_DOUBLE_EQ(p.ToleranceOf(1), 0.2);
  const FiducialPattern again = ParsePattern(PatternToJson(p), "again.json");
  EXPECT_DOUBLE_EQ(again.GetTolerance(), 0.2);
  EXPECT_DOUBLE_EQ(again.ToleranceOf(0), 0.3);
  EXPECT_DOUBLE_EQ(ParsePattern(head + rods, "d.json").GetTolerance(), FiducialPattern::DefaultTolerance);
  EXPECT_DOUBLE_EQ(FiducialPattern::BuiltIn("leksell-g").GetTolerance(), 0.1);
  try
  {
    ParsePattern(head + R"("tolerance_mm": -1, )" + rods, "bad.json");
    FAIL() << "a negative tolerance is refused";
  }
  catch (const PatternError & e)
  {
    EXPECT_NE(std::string(e.what()).find("bad.json: tolerance_mm: must be positive"), std::string::npos) << e.what();
  }
}

TEST(ErrorModelReport, TheReportGivesTheNoiseTheModelErrorAndTheSplitTest)
{
  const FiducialPattern               pattern = FiducialPattern::NLocalizer();
  std::mt19937_64                     rng(76);
  const testing::SlicePose            pose = MiddleCut(pattern, rng);
  const std::vector<SliceObservation> slices = testing::Observe(
    AsBuilt(pattern, 0.3, rng), pose.deviceFromImage, testing::SliceStack(pose.plane, 40, 1.0), 0.05, rng);
  const PoseResult     r = SolvePose(pattern, slices);
  const nlohmann::json j = nlohmann::json::parse(RegistrationReportToJson(pattern, slices, r, RegistrationContext()));
  ASSERT_TRUE(j["error_model"].is_object());
  EXPECT_EQ(j["error_model"]["noise_source"], "tracks");
  EXPECT_NEAR(j["error_model"]["noise_sigma_mm"].get<double>(), r.errorModel.noiseSigma, 1e-12);
  EXPECT_GT(j["error_model"]["systematic_rms_mm"].get<double>(), 0.05);
  EXPECT_FALSE(j["error_model"]["noise_explains_residual"].get<bool>());
  EXPECT_FALSE(j["error_model"]["within_tolerance"].get<bool>());
  ASSERT_TRUE(j["split_test"].is_object());
  EXPECT_EQ(j["split_test"]["limit"], 2.0);
  ASSERT_EQ(j["split_test"]["splits"].size(), 2u);
  EXPECT_EQ(j["split_test"]["splits"][1]["halves"], "lower-upper");
  EXPECT_NEAR(j["split_test"]["max_ratio"].get<double>(), r.split.maxRatio, 1e-12);
  EXPECT_FALSE(j["verdict"]["within_tolerance"].get<bool>());
  EXPECT_GE(j["verdict"]["warnings"].size(), 1u);
  EXPECT_TRUE(j["scale_check"]["judged_in_mm"].get<bool>());
  EXPECT_NE(RegistrationSummary(pattern, slices, r, RegistrationContext()).find("WARNING   the residual"),
            std::string::npos);
}

} // namespace
} // namespace cfr
