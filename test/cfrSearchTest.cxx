/*=========================================================================
 *  The search: never a confident wrong pose, never an endless search. Sparse sets
 *  through the frame's ends, stray blobs, random points, the budget, a 400-slice Leksell
 *  volume with streaks, the BRP Z-frame, honest predicted TRE for single slices.
 *=========================================================================*/
#include "cfrCorrespondenceSearch.h"
#include "cfrRobustSolver.h"
#include "cfrTestUtilities.h"
#include "cfrTracks.h"
#include "cfrVerdict.h"

#include <gtest/gtest.h>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

bool
Near(const RigidTransform & a, const RigidTransform & b, double tol)
{
  const auto [e1, e2] = testing::PoseErrors(a, b);
  return e1 <= tol && e2 <= tol;
}

// Right: Converged at the truth, or Ambiguous with the truth among the poses.
bool
RightOrHonest(const PoseResult & r, const RigidTransform & truth, double tol)
{
  if (r.status == PoseStatus::Converged)
  {
    return Near(r.deviceFromImage, truth, tol);
  }
  return r.status == PoseStatus::Ambiguous &&
         (Near(r.deviceFromImage, truth, tol) ||
          std::any_of(r.alternatives.begin(), r.alternatives.end(), [&](const RigidTransform & a) {
            return Near(a, truth, tol);
          }));
}

TEST(Search, SparseSetsThroughTheFrameEndsAreAllRight)
{
  // Five parallel slices through an end of the paper's frame, no slice with more than three
  // points: no slice fixes the pose on its own; triangles across slices do.
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::mt19937_64       rng(71);
  int                   converged = 0;
  const int             sets = 1000;
  for (int set = 0; set < sets; ++set)
  {
    std::vector<ImagePlane>  planes;
    const testing::SlicePose pose = testing::SparseEndStack(pattern, rng, 5, 3, planes);
    const PoseResult         r = SolvePose(pattern, testing::Observe(pattern, pose.deviceFromImage, planes, 0.0, rng));
    converged += r.status == PoseStatus::Converged;
    ASSERT_TRUE(RightOrHonest(r, pose.deviceFromImage, 1e-6))
      << "set " << set << ": " << ToString(r.status) << ", " << r.message;
  }
  EXPECT_GE(converged, sets - 5);
}

TEST(Search, SparseSetsWithStraysAreRightOrRefused)
{
  const FiducialPattern              pattern = FiducialPattern::Paper();
  std::mt19937_64                    rng(72);
  std::uniform_int_distribution<int> strays(1, 5);
  int                                right = 0;
  const int                          sets = 60;
  for (int set = 0; set < sets; ++set)
  {
    std::vector<ImagePlane>       planes;
    const testing::SlicePose      pose = testing::SparseEndStack(pattern, rng, 5, 3, planes);
    std::vector<SliceObservation> slices;
    for (const ImagePlane & plane : planes)
    {
      slices.push_back(testing::Observe(pattern, pose.deviceFromImage, { plane }, 0.0, rng, strays(rng))[0]);
    }
    const PoseResult r = SolvePose(pattern, slices);
    ASSERT_FALSE(r.status == PoseStatus::Converged && !Near(r.deviceFromImage, pose.deviceFromImage, 1e-6))
      << "set " << set << ": a wrong pose reported converged: " << r.message;
    right += RightOrHonest(r, pose.deviceFromImage, 1e-6);
  }
  EXPECT_GE(right, sets - 3);
}

// Sets 781, 787 and 804 of the Monte Carlo's row 5b (seed 6), replayed: every true point was
// labelled right, but one stray just past a fiducial's end was taken for its crossing (the σ it
// inflated widened the end margin that admitted it): Converged 0.66–3.4 mm off at rms 0.30–0.48
// mm, within the default noise of a quarter tube. The winner without its worst point now
// competes (Rank), and fits too much better for both to be noise. Set 770: a pose 120 mm off,
// the truth's half-turn about the frame's axis, labelled its 8 points with the wrong helices at
// rms 0.11 mm and was Converged; the truth (rms 0) was never explained. The winner's twins under
// the pattern's near-symmetries now compete (ExplainTwins), and the truth wins.
TEST(Search, AStrayPastAFiducialsEndDoesNotPullASparseSetOff)
{
  const FiducialPattern              pattern = FiducialPattern::Paper();
  std::uniform_int_distribution<int> strayCount(1, 5);
  std::mt19937_64                    rng(6); // CurveFiducialMonteCarlo's row 5b
  for (int set = 0; set <= 804; ++set)
  {
    std::vector<ImagePlane>       planes;
    const testing::SlicePose      pose = testing::SparseEndStack(pattern, rng, 5, 3, planes);
    std::vector<SliceObservation> slices;
    for (const ImagePlane & plane : planes)
    {
      slices.push_back(testing::Observe(pattern, pose.deviceFromImage, { plane }, 0.0, rng, strayCount(rng))[0]);
    }
    if (set != 770 && set != 781 && set != 787 && set != 804)
    {
      continue;
    }
    const PoseResult r = SolvePose(pattern, slices);
    EXPECT_FALSE(r.status == PoseStatus::Converged && !Near(r.deviceFromImage, pose.deviceFromImage, 1e-6))
      << "set " << set << ": a wrong pose reported converged: " << r.message;
    EXPECT_TRUE(RightOrHonest(r, pose.deviceFromImage, 1e-6)) << "set " << set << ": " << r.message;
  }
}

// Dozens of stray blobs per slice (the SlicesBlobs benchmark's sets of 100 slices with 32 and 64
// blobs): chance tracks of strays made every slice look tracked, and in each seed slice a chance
// complete fit of strays among its first 12 points ended the seed's search before the frame's
// triangles were tried — both sets spent the 200,000-hypothesis budget. Seeds chosen by the
// length of their tracks, their first triangles among the tracked points, find the frame at once.
TEST(Search, DozensOfStraysPerSliceDoNotHideTheFrame)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  for (const int blobs : { 32, 64 })
  {
    const int          n = 100;
    std::mt19937_64    rng(1000 + 7 * n + blobs);
    testing::SlicePose pose;
    const PoseResult   r = SolvePose(pattern, testing::CrowdedStack(pattern, n, blobs, rng, pose));
    const auto [e1, e2] = testing::PoseErrors(pose.deviceFromImage, r.deviceFromImage);
    EXPECT_EQ(r.status, PoseStatus::Converged) << blobs << " blobs: " << r.message;
    EXPECT_LT(e1, 1e-2) << blobs << " blobs";
    EXPECT_LT(e2, 0.5) << blobs << " blobs";
    EXPECT_LE(r.search.hypotheses, 2000) << blobs << " blobs: " << r.message;
  }
}

// As Testing/noframe.py's volumes, at the points level: 40 axial slices 1.5 mm apart, `blobs`
// round objects 3–5 mm across at random (x, y, z) in a ±30 mm body, each seen at one place in
// the 2–4 slices it spans (short straight tracks along the normal, as a rod's), no frame.
std::vector<SliceObservation>
FramelessStack(int blobs, unsigned seed)
{
  std::mt19937_64                        rng(seed);
  std::uniform_real_distribution<double> u(-30, 30), z(0, 60), radius(1.5, 2.5);
  std::vector<std::array<double, 4>>     b;
  for (int i = 0; i < blobs; ++i)
  {
    const std::array<double, 2> d = testing::Draws<2>(u, rng);
    const double                height = z(rng);
    b.push_back({ d[0], d[1], height, radius(rng) });
  }
  std::vector<SliceObservation> slices;
  for (int k = 0; k < 40; ++k)
  {
    SliceObservation s;
    s.plane.origin = Vector3(0, 0, 1.5 * k);
    s.fieldMin = Vector2(-39, -39);
    s.fieldMax = Vector2(39, 39);
    for (const std::array<double, 4> & x : b)
    {
      if (std::abs(x[2] - 1.5 * k) < x[3])
      {
        ObservedPoint p;
        p.position = Vector3(x[0], x[1], 1.5 * k);
        s.points.push_back(p);
      }
    }
    slices.push_back(s);
  }
  return slices;
}

// Frameless stacks of 15–40 fiducial-sized blobs spent the whole 200,000-hypothesis budget for
// every pattern (triangles of three short tracks or of blobs that join none: cubic in them), and
// once ended under-determined. Through a stack a frame shows as tracks, so pairs of tracks are
// tried; a pose that finds under a quarter of its crossings with no frame-like track left over
// is no frame (a blob's points in neighbouring slices are not independent: chance can look
// significant). Each must end "no frame found" well within the budget.
TEST(Search, FramelessStacksOfManyBlobsAreNoFrameWithinTheBudget)
{
  for (const char * name : { "zframe-z001", "paper", "leksell-g" })
  {
    const FiducialPattern pattern = FiducialPattern::BuiltIn(name);
    for (const int blobs : { 15, 25, 40 })
    {
      SolverOptions options;
      options.expectedNoiseSigma = 0.3;
      const PoseResult r = SolvePose(pattern, FramelessStack(blobs, 2), options);
      EXPECT_EQ(r.status, PoseStatus::NoFrame)
        << name << ", " << blobs << " blobs: " << ToString(r.status) << ", " << r.message;
      EXPECT_LE(r.search.hypotheses, 100000) << name << ", " << blobs << " blobs";
    }
  }
}

// As CLI.leksell_norods140's volume at the points level: 140 axial slices 0.5 mm apart, a few
// blobs of tissue in each (3–4 slices tall), and in slices 26–43 metal streaks: bands that
// sweep about 2 mm across the slice per slice for 5–6 slices (tracks 10 mm long rising 3 mm).
std::vector<SliceObservation>
StreakedStack(unsigned seed)
{
  std::mt19937_64                        rng(seed);
  std::uniform_real_distribution<double> u(-110, 110), angle(0, 2 * Pi), sweep(1.6, 2.4), radius(0.8, 1.6);
  std::uniform_int_distribution<int>     start(26, 38), length(5, 6);
  std::vector<std::vector<Vector2>>      points(140);
  for (int b = 0; b < 60; ++b) // tissue: round blobs
  {
    const Vector2 c(u(rng), u(rng));
    const double  z = 70 * std::uniform_real_distribution<double>(0, 1)(rng), r = radius(rng);
    for (int k = 0; k < 140; ++k)
    {
      if (std::abs(0.5 * k - z) < r)
      {
        points[k].push_back(c);
      }
    }
  }
  for (int band = 0; band < 24; ++band) // streaks: bands sweeping across a few slices
  {
    const Vector2 c(u(rng), u(rng));
    const double  a = angle(rng), step = sweep(rng);
    const int     k0 = start(rng), n = length(rng);
    for (int k = k0; k < k0 + n; ++k)
    {
      points[k].push_back(c + (k - k0) * step * Vector2(std::cos(a), std::sin(a)));
    }
  }
  std::vector<SliceObservation> slices;
  for (int k = 0; k < 140; ++k)
  {
    SliceObservation s;
    s.plane.origin = Vector3(0, 0, 0.5 * k);
    s.fieldMin = Vector2(-128, -128);
    s.fieldMax = Vector2(128, 128);
    for (const Vector2 & x : points[k])
    {
      ObservedPoint p;
      p.position = Vector3(x.x(), x.y(), 0.5 * k);
      s.points.push_back(p);
    }
    slices.push_back(s);
  }
  return slices;
}

// A streak's track is long in the plane but rises only a few slices: it is no tube, and a
// volume of such tracks without rods is "no frame found" (exit 4), not "the pattern does not
// fit" (four such tracks left unexplained made it so). A rod's track through the same slices
// still counts: a wrong pose that leaves it out is told so.
TEST(Search, StreakTracksWithoutRodsAreNoFrameAndARodTrackStillCounts)
{
  const FiducialPattern pattern = FiducialPattern::LeksellG();
  {
    const unsigned seed = 4; // one volume: 1.2 s of CPU, 10-20x that under the sanitizers
    SolverOptions  options;
    options.expectedNoiseSigma = 0.5;
    const std::vector<SliceObservation> slices = StreakedStack(seed);
    const PoseResult                    r = SolvePose(pattern, slices, options);
    EXPECT_EQ(r.status, PoseStatus::NoFrame) << "seed " << seed << ": " << ToString(r.status) << ", " << r.message;
    EXPECT_GE(r.search.tracks, 10) << "seed " << seed; // the streaks and the tissue do make tracks
    EXPECT_FALSE(r.search.budgetSpent) << "seed " << seed;
  }
  // The verdict at an arbitrary pose: the streaks' tracks are not frame-like, a straight track
  // rising 20 mm is.
  std::vector<SliceObservation> slices = StreakedStack(3);
  const std::vector<Track>      streaks = LinkTracks(slices, TrackOptions{ 1.0 + 3 * std::sqrt(6.0) * 0.5 });
  RigidTransform                far;
  far.b = Vector3(0, 0, 1000);
  const Verdict none = JudgePose(pattern, slices, far, {}, {}, streaks, 2.0, 0.5, "given", VerdictOptions());
  EXPECT_LT(none.tracksUnexplained, 3);
  for (int k = 40; k < 80; ++k)
  {
    ObservedPoint p;
    p.position = Vector3(-100 + 0.2 * (k - 40), 90, 0.5 * k);
    slices[k].points.push_back(p);
  }
  const std::vector<Track> tracks = LinkTracks(slices, TrackOptions{ 1.0 + 3 * std::sqrt(6.0) * 0.5 });
  const Verdict            rod = JudgePose(pattern, slices, far, {}, {}, tracks, 2.0, 0.5, "given", VerdictOptions());
  EXPECT_EQ(rod.tracksUnexplained, none.tracksUnexplained + 1);
}

TEST(Search, RandomCoplanarPointsAreRefusedWithinTheBudget)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  for (const int n : { 16, 64, 256 })
  {
    for (unsigned seed = 0; seed < 2; ++seed)
    {
      std::mt19937_64        rng(seed);
      const SliceObservation slice = testing::RandomCoplanarSlice(n, rng);
      SolverOptions          options;
      options.limits.maxHypotheses = 20000;
      const PoseResult r = SolvePose(pattern, { slice }, options);
      EXPECT_TRUE(r.status == PoseStatus::NoFrame || r.status == PoseStatus::BudgetSpent)
        << n << " points, seed " << seed << ": " << ToString(r.status) << ", " << r.message;
      EXPECT_LE(r.search.hypotheses, options.limits.maxHypotheses);
    }
  }
}

TEST(Search, TheBudgetAndTheTimeLimitEndTheSearchWithTheirOwnStatus)
{
  // Twelve-slice sets with strays need a few thousand hypotheses; a budget of 50 is spent first.
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::mt19937_64                     rng(73);
  const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 40 * Pi / 180, 20, 55);
  const std::vector<SliceObservation> slices =
    testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 12, 7.0), 0.0, rng, 3);
  SolverOptions options;
  options.limits.maxHypotheses = 50;
  const PoseResult spent = SolvePose(pattern, slices, options);
  EXPECT_EQ(spent.status, PoseStatus::BudgetSpent) << spent.message;
  EXPECT_EQ(spent.search.hypotheses, 50);
  EXPECT_TRUE(spent.search.budgetSpent);
  EXPECT_NE(spent.message.find("the budget of 50 hypotheses"), std::string::npos) << spent.message;
  EXPECT_FALSE(spent.Succeeded());

  options.limits.maxHypotheses = 0;
  options.limits.timeLimit = 1e-9;
  const PoseResult late = SolvePose(pattern, slices, options);
  EXPECT_EQ(late.status, PoseStatus::BudgetSpent) << late.message;
  EXPECT_NE(late.message.find("the time limit"), std::string::npos) << late.message;

  options.limits = SearchLimits();
  const PoseResult full = SolvePose(pattern, slices, options);
  EXPECT_EQ(full.status, PoseStatus::Converged) << full.message;
  EXPECT_FALSE(full.search.budgetSpent);
  EXPECT_LT(full.search.hypotheses, 20000);
}

TEST(Search, TheSummarySaysWhatEndedTheSearch)
{
  // The set of the test above: a tiny budget, a tiny time limit, no limit; and too few points.
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::mt19937_64                     rng(73);
  const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 40 * Pi / 180, 20, 55);
  const std::vector<SliceObservation> slices =
    testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 12, 7.0), 0.0, rng, 3);
  SolverOptions options;
  options.limits.maxHypotheses = 50;
  const SearchSummary budget = SolvePose(pattern, slices, options).search;
  EXPECT_EQ(budget.end, SearchEnd::HypothesisBudget) << ToString(budget.end);
  EXPECT_TRUE(budget.budgetSpent);
  EXPECT_EQ(budget.spent, "the budget of 50 hypotheses");

  options.limits.maxHypotheses = 0;
  options.limits.timeLimit = 1e-9;
  const SearchSummary late = SolvePose(pattern, slices, options).search;
  EXPECT_EQ(late.end, SearchEnd::TimeLimit) << ToString(late.end);
  EXPECT_TRUE(late.budgetSpent);
  EXPECT_EQ(late.spent.rfind("the time limit of ", 0), 0u) << late.spent;

  options.limits = SearchLimits();
  const SearchSummary full = SolvePose(pattern, slices, options).search;
  EXPECT_EQ(full.end, SearchEnd::Finished) << ToString(full.end);
  EXPECT_FALSE(full.budgetSpent);
  EXPECT_TRUE(full.spent.empty()) << full.spent;

  SliceObservation few = slices.front(); // under 4 points in all: refused before any search
  few.points.resize(std::min<std::size_t>(3, few.points.size()));
  const PoseResult refused = SolvePose(pattern, { few }, options);
  EXPECT_EQ(refused.status, PoseStatus::UnderDetermined) << refused.message;
  EXPECT_EQ(refused.search.end, SearchEnd::NotRun) << ToString(refused.search.end);

  EXPECT_STREQ(ToString(SearchEnd::NotRun), "not-run");
  EXPECT_STREQ(ToString(SearchEnd::Finished), "finished");
  EXPECT_STREQ(ToString(SearchEnd::HypothesisBudget), "hypothesis-budget");
  EXPECT_STREQ(ToString(SearchEnd::TimeLimit), "time-limit");
}

// A head CT through a Leksell G frame: 400 slices 0.5 mm apart, the box's 120 mm in the middle,
// 40 mm above and below it with a few blobs of tissue and no rods, and metal streaks (many bright
// blobs) in the box's lowest 20 mm.
std::vector<SliceObservation>
LeksellVolume(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, int slices,
              std::mt19937_64 & rng)
{
  std::uniform_real_distribution<double> u(-125, 125);
  std::uniform_int_distribution<int>     streaks(20, 40), tissue(0, 3);
  std::vector<SliceObservation>          out;
  for (int k = 0; k < slices; ++k)
  {
    ImagePlane plane;
    plane.origin = Vector3(0, 0, -100 + 200.0 * k / slices);
    SliceObservation s = testing::Observe(pattern, deviceFromImage, { plane }, 0.15, rng)[0];
    const double     z = deviceFromImage(plane.origin).z();
    const int        extra = z > -60 && z < -40 ? streaks(rng) : tissue(rng);
    for (int e = 0; e < extra; ++e)
    {
      ObservedPoint               p;
      const std::array<double, 2> d = testing::Draws<2>(u, rng);
      p.position = plane.FromPlane(Vector2(d[0], d[1]));
      s.points.push_back(p);
    }
    s.fieldMin = Vector2(-128, -128);
    s.fieldMax = Vector2(128, 128);
    out.push_back(std::move(s));
  }
  return out;
}

TEST(Search, ALeksellVolumeWithStreaksRegistersWithoutARegion)
{
  const FiducialPattern pattern = FiducialPattern::LeksellG();
  std::mt19937_64       rng(74);
  RigidTransform        truth;
  truth.R = RotationFromVector(Vector3(0.08, -0.05, 0.03));
  truth.b = Vector3(2, -3, 5);
  long long hypotheses[2] = { 0, 0 };
  for (const int n : { 40, 400 })
  {
    const std::vector<SliceObservation> slices = LeksellVolume(pattern, truth, n, rng);
    const PoseResult                    r = SolvePose(pattern, slices);
    ASSERT_EQ(r.status, PoseStatus::Converged) << n << " slices: " << r.message;
    const double tre = std::sqrt(((r.deviceFromImage.R - truth.R) * Vector3(60, 60, 60)).squaredNorm()) +
                       (r.deviceFromImage.b - truth.b).norm();
    EXPECT_LT(tre, 0.2) << n << " slices";
    hypotheses[n == 400] = r.search.hypotheses;
  }
  // The search does not grow with the slices: it seeds from the slices whose blobs join tracks.
  EXPECT_LE(hypotheses[1], 2 * hypotheses[0] + 1000);
}

TEST(Search, TheBRPZFrameIsReportedWithItsHalfTurnMirror)
{
  const FiducialPattern pattern = FiducialPattern::ZFrameZ003();
  std::mt19937_64       rng(75);
  const Matrix3         S = Eigen::AngleAxisd(Pi, Vector3::UnitY()).toRotationMatrix();
  for (int trial = 0; trial < 4; ++trial)
  {
    RigidTransform truth;
    truth.R = RotationFromVector(Vector3(0.1 * (trial - 1.5), 0.05, 0.5 * trial));
    truth.b = Vector3(2 * trial, -40, 3);
    const std::vector<ImagePlane> planes =
      testing::SliceStack(ImagePlane::FromNormal(Vector3::Zero(), Vector3::UnitZ()), 8, 4.0);
    const PoseResult r = SolvePose(pattern, testing::Observe(pattern, truth, planes, 0.2, rng));
    ASSERT_EQ(r.status, PoseStatus::Ambiguous) << "trial " << trial << ": " << r.message;
    RigidTransform mirror;
    mirror.R = S * truth.R;
    mirror.b = S * truth.b;
    const auto near = [](const RigidTransform & a, const RigidTransform & b) {
      const auto [e1, e2] = testing::PoseErrors(a, b);
      return e1 <= 0.01 && e2 <= 1.0; // σ = 0.2 mm noise
    };
    const bool found = (near(r.deviceFromImage, truth) && near(r.alternatives.at(0), mirror)) ||
                       (near(r.deviceFromImage, mirror) && near(r.alternatives.at(0), truth));
    EXPECT_TRUE(found) << "trial " << trial;
  }
}

TEST(Search, SingleSlicePredictedTREIsRarelyFarBelowTheError)
{
  // σ estimated from a single slice's 4 degrees of freedom is often far too small; the
  // predicted TRE carries the Student-t predictive factor (without it the prediction is below
  // half the error in about 10% of slices).
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::vector<Vector3>  targets;
  for (double z : { 0.0, 37.5, 75.0 })
  {
    for (double r : { 0.0, 30.0, 60.0 })
    {
      targets.emplace_back(r, 0, z);
    }
  }
  std::mt19937_64 rng(76);
  int             converged = 0, below = 0;
  for (int trial = 0; trial < 300; ++trial)
  {
    const testing::SlicePose pose = testing::RandomFullCut(pattern, rng, 45 * Pi / 180, 0, 75);
    SolverOptions            options;
    options.targets = targets;
    const PoseResult r =
      SolvePose(pattern, testing::Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.3, rng), options);
    if (r.status != PoseStatus::Converged)
    {
      continue;
    }
    ++converged;
    double actual = 0, predicted = 0;
    for (std::size_t t = 0; t < targets.size(); ++t)
    {
      actual += (r.deviceFromImage(pose.deviceFromImage.Inverse()(targets[t])) - targets[t]).squaredNorm();
      predicted += r.predictedTRE[t] * r.predictedTRE[t];
    }
    below += predicted < 0.25 * actual;
  }
  ASSERT_GE(converged, 270);
  EXPECT_LE(below, converged * 6 / 100) << below << " of " << converged << " slices";
}


// Trials 304 and 537 of the Monte Carlo's row 2a (seed 2), replayed: single noise-free slices of
// the paper frame with 1–3 strays each ended Ambiguous between wrong poses at rms 0.22 and
// 0.29 mm, the truth (rms 0) never tried: with σ unknown the search ended at the first fit within
// a tenth of a tube per point, which takes a stray in. Now 6%: 0.1 mm noise (4.7% rms) still ends it.
TEST(Search, NoiseFreeSingleSlicesWithStraysDoNotEndOnAFitThatTakesAStrayIn)
{
  const FiducialPattern              pattern = FiducialPattern::Paper();
  std::mt19937_64                    rng(2);
  std::uniform_int_distribution<int> strayCount(1, 3);
  for (int trial = 0; trial <= 537; ++trial)
  {
    const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 45 * Pi / 180, 0, 75);
    const int                           strays = strayCount(rng);
    const std::vector<SliceObservation> slices =
      testing::Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.0, rng, strays, 35, 3);
    if (trial == 304 || trial == 537)
    {
      const PoseResult r = SolvePose(pattern, slices);
      EXPECT_EQ(r.status, PoseStatus::Converged) << "trial " << trial << ": " << r.message;
      EXPECT_TRUE(Near(r.deviceFromImage, pose.deviceFromImage, 1e-9)) << "trial " << trial << ": " << r.message;
    }
  }
}

// Fifty rods and helices at random in a 180 mm square, none like another: the winner's twins
// (a motion for each ordered pair of fiducials of one kind, 2,400 here) are hypotheses of the
// budget, and each is first checked against the pattern's proximity. Explaining every twin from
// scratch cost 94% of the solve for 20 fiducials and over 100 s for 50; 200 never ended.
FiducialPattern
ManyFiducials(int n, std::mt19937_64 & rng)
{
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Fiducial>                  f;
  for (int i = 0; i < n; ++i)
  {
    const std::array<double, 6> d = testing::Draws<6>(u, rng);
    const Vector3               p(90 * d[0], 90 * d[1], 0);
    f.push_back(i % 2 == 0 ? Fiducial{ "rod" + std::to_string(i),
                                       FiducialCurve::Segment(p, p + Vector3(20 * d[2], 20 * d[3], 75)) }
                           : Fiducial{ "helix" + std::to_string(i),
                                       FiducialCurve::Helix(p,
                                                            Vector3::UnitZ(),
                                                            Vector3::UnitX(),
                                                            5 + 3 * std::abs(d[2]),
                                                            1,
                                                            2 * Pi / 75 * (1 + 0.3 * d[3]),
                                                            3 * d[4],
                                                            FiducialCurve::Handedness::Right,
                                                            0,
                                                            75) });
  }
  return FiducialPattern("many", 3.0, f);
}

TEST(Search, APatternOfFiftyFiducialsChargesItsTwinsToTheBudget)
{
  std::mt19937_64          rng(5);
  const FiducialPattern    pattern = ManyFiducials(50, rng);
  const testing::SlicePose pose =
    testing::MakeSlicePose(37.5, 0.2, 1.0, 0.5, Vector2(1, 2), testing::RandomImageFrame(rng));
  const std::vector<SliceObservation> slices =
    testing::Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 10, 3), 0.05, rng);
  const PoseResult r = SolvePose(pattern, slices);
  ASSERT_EQ(r.status, PoseStatus::Converged) << r.message;
  EXPECT_TRUE(Near(r.deviceFromImage, pose.deviceFromImage, 0.05));
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    EXPECT_EQ(r.slices[k].pointsUsed, static_cast<int>(slices[k].points.size())) << "slice " << k;
  }
  const long long twins = 2 * 2 * 25 * 24; // ordered pairs of rods and of helices, either way along
  SolverOptions   options;
  options.limits.maxHypotheses = r.search.hypotheses - twins / 2; // the search's own and half the twins: spent
  const PoseResult spent = SolvePose(pattern, slices, options);
  EXPECT_EQ(spent.status, PoseStatus::BudgetSpent) << spent.message;
  EXPECT_EQ(spent.search.hypotheses, options.limits.maxHypotheses);
}

// A slice of 60 fiducials with perfect data: the seed search's first dear triangle ends at its
// first complete hypothesis and the second confirms it with the triple it gives the corners. It
// used to try every triple of both triangles (12,809 hypotheses; now 297).
TEST(Search, ASeedSliceOfSixtyFiducialsEndsAtItsFirstCompleteFit)
{
  std::mt19937_64          rng(5);
  const FiducialPattern    pattern = ManyFiducials(60, rng);
  const testing::SlicePose pose =
    testing::MakeSlicePose(37.5, 0.2, 1.0, 0.5, Vector2(1, 2), testing::RandomImageFrame(rng));
  const SliceObservation slice = testing::Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.05, rng).front();
  SearchStop             stop;
  stop.quick = true; // as for a seed of several slices
  SearchBudget                      budget(0, 0);
  const std::vector<PoseHypothesis> found =
    SearchSlice(pattern, slice, 2 * pattern.GetTubeDiameter(), pattern.GetTubeDiameter(), stop, budget);
  ASSERT_FALSE(found.empty());
  EXPECT_FALSE(budget.Spent());
  EXPECT_EQ(found.front().inliers, static_cast<int>(slice.points.size()));
  EXPECT_TRUE(Near(found.front().deviceFromImage, pose.deviceFromImage, 0.05));
  EXPECT_LE(budget.Used(), 2000);
}

} // namespace
} // namespace cfr
