/*=========================================================================
 *  CurveFiducialMonteCarlo: the robust solver's figures at full counts (not run by ctest).
 *  1. noise-free single slices, unknown correspondence, against the paper's algorithms 1
 *     and 2 (labels given, the naive MidLength start) on the same poses;
 *  2. stray points, and multi-slice sets whose end slices miss fiducials;
 *  3. centroid noise: RMS TRE over the Cramér–Rao bound, predicted over observed TRE.
 *  4. the Z-frame (7 rods, axial slices): the pose and its half-turn mirror both reported.
 *  5. sparse sets through the frame's ends (no slice fixes the pose), without and with strays;
 *  6. random coplanar points (16, 64, 256): no frame, refused within the budget.
 *  7. the symmetric frames, z001 (2 self-maps) and BRW (6), 10-slice sets with and without noise:
 *     every self-map of the truth reported, and the orientation hints (the frame's axis, then
 *     a plate's facing) never converging on a turned pose.
 *  Every row counts the poses reported converged and wrong (must be 0) and right poses refused.
 *  Usage: CurveFiducialMonteCarlo [poses=10000] [strayTrials=2000] [noiseTrials=2000] [zframeTrials=1000]
 *                                 [sparseSets=1000] [randomSets=20] [symmetricSets=500]
 *=========================================================================*/
#include "cfrCramerRao.h"
#include "cfrOrientationChoice.h"
#include "cfrPoseRefinement.h"
#include "cfrRobustSolver.h"
#include "cfrTestUtilities.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>

using namespace cfr;
using namespace cfr::testing;

namespace
{
constexpr double Pi = 3.14159265358979323846;

bool
Exact(const RigidTransform & truth, const PoseResult & r, double tol)
{
  const auto [e1, e2] = PoseErrors(truth, r.deviceFromImage);
  return (r.status == PoseStatus::Converged) && e1 <= tol && e2 <= tol;
}

// Converged away from the truth (noise-free rows): the worst outcome, which must never happen.
bool
WrongAndConverged(const RigidTransform & truth, const PoseResult & r)
{
  const auto [e1, e2] = PoseErrors(truth, r.deviceFromImage);
  return r.status == PoseStatus::Converged && (e1 > 1e-6 || e2 > 1e-6);
}

// Right (noise-free rows): Converged at the truth, or Ambiguous with the truth among the poses.
bool
RightOrHonest(const RigidTransform & truth, const PoseResult & r)
{
  const auto near = [&](const RigidTransform & a) {
    const auto [e1, e2] = PoseErrors(truth, a);
    return e1 <= 1e-6 && e2 <= 1e-6;
  };
  return (r.status == PoseStatus::Converged && near(r.deviceFromImage)) ||
         (r.status == PoseStatus::Ambiguous &&
          (near(r.deviceFromImage) || std::any_of(r.alternatives.begin(), r.alternatives.end(), near)));
}

std::vector<Vector3>
Targets()
{
  std::vector<Vector3> t;
  for (double z : { 0.0, 37.5, 75.0 })
  {
    for (double r : { 0.0, 30.0, 60.0 })
    {
      for (int k = 0; k < (r > 0 ? 4 : 1); ++k)
      {
        t.emplace_back(r * std::cos(k * Pi / 2), r * std::sin(k * Pi / 2), z);
      }
    }
  }
  return t;
}

double
Seconds(std::chrono::steady_clock::time_point since)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

void
NoiseFree(int poses)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::mt19937_64       rng(1);
  int                   robust = 0, paper1 = 0, paper2 = 0, labels = 0, wrong = 0, refused = 0;
  double                worstR = 0, worstB = 0;
  const auto            t0 = std::chrono::steady_clock::now();
  double                robustTime = 0;
  for (int trial = 0; trial < poses; ++trial)
  {
    const SlicePose               pose = RandomFullCut(pattern, rng, 45 * Pi / 180, 0, 75);
    std::vector<std::vector<int>> truth;
    std::vector<SliceObservation> slices =
      Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.0, rng, 0, 35, 3, &truth);
    const auto       ts = std::chrono::steady_clock::now();
    const PoseResult r = SolvePose(pattern, slices);
    robustTime += Seconds(ts);
    const auto [e1, e2] = PoseErrors(pose.deviceFromImage, r.deviceFromImage);
    if (r.status == PoseStatus::Converged)
    {
      worstR = std::max(worstR, e1);
      worstB = std::max(worstB, e2);
    }
    robust += Exact(pose.deviceFromImage, r, 1e-9);
    wrong += WrongAndConverged(pose.deviceFromImage, r);
    refused += r.status != PoseStatus::Converged;
    labels += r.slices[0].labels == truth[0];
    for (std::size_t p = 0; p < truth[0].size(); ++p)
    {
      slices[0].points[p].label = truth[0][p];
    }
    SolverOptions o;
    o.start = StartingPoint::MidLength;
    o.algorithm = Algorithm::PaperDistance;
    paper1 += Exact(pose.deviceFromImage, SolvePose(pattern, slices, o), 1e-6);
    o.algorithm = Algorithm::PaperJoint;
    paper2 += Exact(pose.deviceFromImage, SolvePose(pattern, slices, o), 1e-6);
  }
  std::printf("\n1. Noise-free single slices of \"paper\", every fiducial cut once, tilt <= 45 deg, any roll/position "
              "(%d poses, seed 1)\n",
              poses);
  std::printf("   %-44s %10s\n", "method", "recovered");
  std::printf("   %-44s %9.3f%%   (|R-R0|_F, |b-b0| <= 1e-9; labels right %.3f%%; worst %.1e, %.1e; %.2f ms/solve)\n",
              "robust, no labels, no start",
              100.0 * robust / poses,
              100.0 * labels / poses,
              worstR,
              worstB,
              1e3 * robustTime / poses);
  std::printf("   %-44s wrong and converged %d, right pose refused %d (%.3f%%)\n",
              "robust",
              wrong,
              refused,
              100.0 * refused / poses);
  std::printf("   %-44s %9.3f%%   (to 1e-6)\n", "paper algorithm 1, labels, MidLength start", 100.0 * paper1 / poses);
  std::printf("   %-44s %9.3f%%   (to 1e-6)\n", "paper algorithm 2, labels, MidLength start", 100.0 * paper2 / poses);
  std::printf("   (%.1f s)\n", Seconds(t0));
}

void
Strays(int trials)
{
  const FiducialPattern              pattern = FiducialPattern::Paper();
  std::mt19937_64                    rng(2);
  std::uniform_int_distribution<int> strayCount(1, 3);
  for (int multi = 0; multi < 2; ++multi)
  {
    int correct = 0, wrong = 0, refused = 0, straysTotal = 0, straysFlagged = 0, fiducialPoints = 0,
        fiducialsLabelled = 0, partialSlices = 0;
    const int  n = multi ? trials / 4 : trials;
    const auto t0 = std::chrono::steady_clock::now();
    for (int trial = 0; trial < n; ++trial)
    {
      const SlicePose               pose = RandomFullCut(pattern, rng, 45 * Pi / 180, multi ? 20 : 0, multi ? 55 : 75);
      const std::vector<ImagePlane> planes =
        multi ? SliceStack(pose.plane, 12, 7.0) : std::vector<ImagePlane>{ pose.plane };
      std::vector<SliceObservation> slices;
      std::vector<std::vector<int>> truth;
      for (const ImagePlane & plane : planes)
      {
        std::vector<SliceObservation> one =
          Observe(pattern, pose.deviceFromImage, { plane }, 0.0, rng, strayCount(rng), 35, 3, &truth);
        slices.push_back(one[0]);
      }
      const PoseResult r = SolvePose(pattern, slices);
      correct += Exact(pose.deviceFromImage, r, 1e-9);
      wrong += WrongAndConverged(pose.deviceFromImage, r);
      refused += !RightOrHonest(pose.deviceFromImage, r);
      for (std::size_t k = 0; k < slices.size(); ++k)
      {
        int fid = 0;
        for (std::size_t p = 0; p < truth[k].size(); ++p)
        {
          const int got = k < r.slices.size() && p < r.slices[k].labels.size() ? r.slices[k].labels[p] : -2;
          if (truth[k][p] < 0)
          {
            ++straysTotal;
            straysFlagged += got == -1;
          }
          else
          {
            ++fid;
            ++fiducialPoints;
            fiducialsLabelled += got == truth[k][p];
          }
        }
        partialSlices += fid > 0 && fid < static_cast<int>(pattern.size());
      }
    }
    std::printf("\n2%s. %s with 1-3 stray points per slice (uniform within 35 mm of the axis, >= 3 mm from other "
                "points), noise-free (%d trials, seed 2)\n",
                multi ? "b" : "a",
                multi ? "12-slice sets 7 mm apart (end slices miss fiducials)" : "single slices",
                n);
    std::printf("   wrong and converged %d   right pose refused %d (%.3f%%)\n", wrong, refused, 100.0 * refused / n);
    std::printf(
      "   correct poses %.3f%%   strays flagged -1: %.3f%% of %d   fiducial points labelled right: %.3f%% of %d",
      100.0 * correct / n,
      100.0 * straysFlagged / std::max(1, straysTotal),
      straysTotal,
      100.0 * fiducialsLabelled / std::max(1, fiducialPoints),
      fiducialPoints);
    if (multi)
    {
      std::printf("   slices cutting only some fiducials: %d", partialSlices);
    }
    std::printf("   (%.1f s)\n", Seconds(t0));
  }
}

void
Noise(int trials)
{
  const FiducialPattern      pattern = FiducialPattern::Paper();
  const std::vector<Vector3> targets = Targets();
  std::printf(
    "\n3. Centroid noise (in-plane, per axis), targets within 60 mm of the axis at z = 0, 37.5, 75 (%zu points)\n",
    targets.size());
  std::printf(
    "   (ratio = RMS TRE / RMS CRB over trials and targets; pred/obs = RMS predicted TRE / RMS TRE; σ given in "
    "SolverOptions::noiseSigma or estimated;\n"
    "    ML = trials using every point whose sum of squares is within 1%% of (or below) that of the refinement started "
    "at the truth with the true labels;\n"
    "    truth-started = RMS TRE of that refinement / CRB: what the ML estimator itself reaches, without any search;\n"
    "    other-min = trials using every point with a sum of squares > 1%% below the truth-started one: the global ML "
    "estimate is another minimum;\n"
    "    ratio-rest = ratio over the other trials; wrong = converged with a target > 1 mm and > 6 CRB off;\n"
    "    refused = neither converged nor ambiguous: a right pose refused)\n");
  std::printf("   %-8s %-7s %-6s %7s %10s %10s %10s %9s %9s %9s %14s %9s %9s %10s %6s %8s\n",
              "slices",
              "sigma",
              "noise",
              "trials",
              "RMS TRE",
              "CRB",
              "ratio",
              "pred/obs",
              "converged",
              "ML",
              "truth-started",
              "ms/solve",
              "other-min",
              "ratio-rest",
              "wrong",
              "refused");
  for (const auto [slicesPerSet, sigmaGiven] : { std::pair<int, bool>{ 1, false }, { 1, true }, { 30, false } })
  {
    for (double sigma : { 0.1, 0.3, 0.5 })
    {
      std::mt19937_64 rng(3 + static_cast<int>(10 * sigma) + 100 * slicesPerSet);
      double          observed2 = 0, bound2 = 0, predicted2 = 0, truthStarted2 = 0;
      int             ok = 0, count = 0, ml = 0, otherMinima = 0, wrong = 0, rejected = 0;
      double          localObserved2 = 0, localBound2 = 0;
      double          time = 0;
      for (int trial = 0; trial < trials; ++trial)
      {
        const SlicePose pose =
          RandomFullCut(pattern, rng, 45 * Pi / 180, slicesPerSet > 1 ? 30 : 0, slicesPerSet > 1 ? 45 : 75);
        const std::vector<ImagePlane> planes =
          slicesPerSet > 1 ? SliceStack(pose.plane, slicesPerSet, 2.0) : std::vector<ImagePlane>{ pose.plane };
        std::vector<std::vector<int>>       truth;
        const std::vector<SliceObservation> slices =
          Observe(pattern, pose.deviceFromImage, planes, sigma, rng, 0, 35, 3, &truth);
        SolverOptions options;
        options.targets = targets;
        options.noiseSigma = sigmaGiven ? sigma : 0.0;
        const auto       ts = std::chrono::steady_clock::now();
        const PoseResult r = SolvePose(pattern, slices, options);
        time += Seconds(ts);
        const CramerRaoResult crb = CramerRaoBound(pattern, planes, pose.deviceFromImage, sigma, targets);
        // Wrong: converged, yet some target off by more than 1 mm and 6 times its bound.
        bool off = false;
        for (std::size_t t = 0; t < targets.size() && crb.determined && r.status == PoseStatus::Converged; ++t)
        {
          const double e = (r.deviceFromImage(pose.deviceFromImage.Inverse()(targets[t])) - targets[t]).norm();
          off = off || (e > 1.0 && e > 6 * crb.targetError[t]);
        }
        wrong += off;
        rejected +=
          r.status != PoseStatus::Converged && r.status != PoseStatus::Ambiguous; // refused, not merely undecided
        if (!(r.status == PoseStatus::Converged && crb.determined && r.predictedTRE.size() == targets.size()))
        {
          continue;
        }
        ++ok;
        std::vector<LabelledPoint> labelled;
        for (std::size_t k = 0; k < truth.size(); ++k)
        {
          for (std::size_t p = 0; p < truth[k].size(); ++p)
          {
            labelled.push_back({ static_cast<int>(k), static_cast<int>(p), truth[k][p] });
          }
        }
        const RefinementResult fromTruth = RefinePose(pattern, slices, pose.deviceFromImage, labelled);
        double                 found = 0;
        std::size_t            used = 0;
        for (const SliceResult & sr : r.slices)
        {
          used += sr.pointsUsed;
          for (double x : sr.residuals)
          {
            found += std::isfinite(x) ? x * x : 0.0;
          }
        }
        for (const Vector3 & x : targets)
        {
          truthStarted2 += (fromTruth.deviceFromImage(pose.deviceFromImage.Inverse()(x)) - x).squaredNorm();
        }
        ml += used == labelled.size() &&
              found <= fromTruth.sumSquares * (1 + 1e-2) + 1e-12; // the Huber loss moves the sum of squares a little
        // Every point used and a clearly lower sum of squares than the truth-started fit: the
        // global ML estimate lies in another minimum, which no search can (or should) avoid.
        const bool otherMinimum = used == labelled.size() && found < fromTruth.sumSquares * (1 - 1e-2);
        otherMinima += otherMinimum;
        for (std::size_t t = 0; t < targets.size(); ++t)
        {
          observed2 += (r.deviceFromImage(pose.deviceFromImage.Inverse()(targets[t])) - targets[t]).squaredNorm();
          if (!otherMinimum)
          {
            localObserved2 +=
              (r.deviceFromImage(pose.deviceFromImage.Inverse()(targets[t])) - targets[t]).squaredNorm();
            localBound2 += crb.targetError[t] * crb.targetError[t];
          }
          bound2 += crb.targetError[t] * crb.targetError[t];
          predicted2 += r.predictedTRE[t] * r.predictedTRE[t];
          ++count;
        }
      }
      const double obs = std::sqrt(observed2 / count), crb = std::sqrt(bound2 / count),
                   pred = std::sqrt(predicted2 / count);
      std::printf(
        "   %-8d %-7.1f %-6s %7d %10.4f %10.4f %10.3f %9.3f %8.2f%% %8.2f%% %14.3f %9.2f %8.2f%% %10.3f %6d %8d\n",
        slicesPerSet,
        sigma,
        sigmaGiven ? "given" : "est.",
        trials,
        obs,
        crb,
        obs / crb,
        pred / obs,
        100.0 * ok / trials,
        100.0 * ml / trials,
        std::sqrt(truthStarted2 / count) / crb,
        1e3 * time / trials,
        100.0 * otherMinima / trials,
        std::sqrt(localObserved2 / localBound2),
        wrong,
        rejected);
      std::fflush(stdout);
    }
  }
}
void
ZFrame(int trials)
{
  const FiducialPattern                  pattern = FiducialPattern::ZFrame();
  const Matrix3                          S = Eigen::AngleAxisd(Pi, Vector3::UnitY()).toRotationMatrix();
  std::mt19937_64                        rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int slicesPerSet : { 1, 10 })
  {
    int        both = 0, cut = 0, wrong = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int trial = 0; trial < trials; ++trial)
    {
      RigidTransform imageFrame;
      imageFrame.R = RandomRotation(rng);
      const std::array<double, 3> b = Draws<3>(u, rng);
      imageFrame.b = Vector3(100 * b[0], 100 * b[1], 100 * b[2]);
      // Axial slices: tilt up to 30 deg, any roll, anywhere along the rods.
      const std::array<double, 6> d = Draws<6>(u, rng); // height, tilt, azimuth, roll, offset
      const SlicePose             pose = MakeSlicePose(
        15 * d[0], std::abs(d[1]) * 30 * Pi / 180, Pi * d[2], Pi * d[3], Vector2(5 * d[4], 5 * d[5]), imageFrame);
      const std::vector<ImagePlane> planes =
        slicesPerSet > 1 ? SliceStack(pose.plane, slicesPerSet, 3.0) : std::vector<ImagePlane>{ pose.plane };
      const std::vector<SliceObservation> slices = Observe(pattern, pose.deviceFromImage, planes, 0.0, rng);
      if (slices[slicesPerSet / 2].points.size() != 7)
      {
        --trial;
        continue; // the centre slice must cut all seven rods
      }
      ++cut;
      const PoseResult r = SolvePose(pattern, slices);
      RigidTransform   mirrored;
      mirrored.R = S * pose.deviceFromImage.R;
      mirrored.b = S * pose.deviceFromImage.b;
      const auto near = [](const RigidTransform & a, const RigidTransform & b) {
        const auto [e1, e2] = PoseErrors(a, b);
        return e1 <= 1e-9 && e2 <= 1e-9;
      };
      bool truthFound = near(pose.deviceFromImage, r.deviceFromImage), mirrorFound = near(mirrored, r.deviceFromImage);
      for (const RigidTransform & a : r.alternatives)
      {
        truthFound = truthFound || near(pose.deviceFromImage, a);
        mirrorFound = mirrorFound || near(mirrored, a);
      }
      wrong += WrongAndConverged(pose.deviceFromImage, r); // the mirror reported as the pose
      both += r.status == PoseStatus::Ambiguous && r.alternatives.size() == 1 && truthFound && mirrorFound;
    }
    std::printf(
      "\n4. Z-frame z001, %d axial slice(s) (tilt <= 30 deg, any roll, 3 mm apart), noise-free (%d trials, seed 4)\n",
      slicesPerSet,
      trials);
    std::printf("   Ambiguous with exactly the true pose and its half-turn mirror (both to 1e-9): %.3f%%   wrong and "
                "converged %d   (%.1f s)\n",
                100.0 * both / cut,
                wrong,
                Seconds(t0));
  }
}
// 5. Sparse sets: five parallel slices through an end of the frame, no slice with more than
// three points (none fixes the pose alone), noise-free; then with 1-5 strays per slice.
void
Sparse(int trials)
{
  const FiducialPattern              pattern = FiducialPattern::Paper();
  std::uniform_int_distribution<int> strayCount(1, 5);
  for (int withStrays = 0; withStrays < 2; ++withStrays)
  {
    std::mt19937_64 rng(5 + withStrays);
    int             right = 0, converged = 0, wrong = 0;
    const auto      t0 = std::chrono::steady_clock::now();
    for (int trial = 0; trial < trials; ++trial)
    {
      std::vector<ImagePlane>       planes;
      const SlicePose               pose = SparseEndStack(pattern, rng, 5, 3, planes);
      std::vector<SliceObservation> slices;
      for (const ImagePlane & plane : planes)
      {
        slices.push_back(
          Observe(pattern, pose.deviceFromImage, { plane }, 0.0, rng, withStrays ? strayCount(rng) : 0)[0]);
      }
      const PoseResult r = SolvePose(pattern, slices);
      right += RightOrHonest(pose.deviceFromImage, r);
      converged += r.status == PoseStatus::Converged;
      if (WrongAndConverged(pose.deviceFromImage, r))
      {
        ++wrong;
        const auto [e1, e2] = PoseErrors(pose.deviceFromImage, r.deviceFromImage);
        std::printf(
          "   set %d: wrong and converged, |R-R0|_F %.2e, |b-b0| %.2e mm: %s\n", trial, e1, e2, r.message.c_str());
      }
    }
    std::printf("\n5%s. Five parallel slices through an end of \"paper\" (2-7 mm apart, tilt 20-80 deg, <= 3 points "
                "per slice)%s, noise-free (%d sets, seed %d)\n",
                withStrays ? "b" : "a",
                withStrays ? " with 1-5 strays per slice" : "",
                trials,
                5 + withStrays);
    std::printf("   right (converged at the truth, or ambiguous with it) %.3f%%   converged %.3f%%   wrong and "
                "converged %d   refused %d   (%.1f s)\n",
                100.0 * right / trials,
                100.0 * converged / trials,
                wrong,
                trials - right,
                Seconds(t0));
  }
}

// 6. No frame: uniformly random coplanar points (no pattern in them), the budget 20000 hypotheses.
void
RandomPoints(int trials)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::printf(
    "\n6. Random coplanar points within 60 mm (no frame), budget 20000 hypotheses (%d sets per size, seeds 0..)\n",
    trials);
  std::printf("   %-8s %10s %10s %12s %14s %10s\n", "points", "no-frame", "budget", "converged", "max hyp.", "s/set");
  for (const int n : { 16, 64, 256 })
  {
    int        noFrame = 0, spent = 0, converged = 0;
    long long  most = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int trial = 0; trial < trials; ++trial)
    {
      std::mt19937_64        rng(trial);
      const SliceObservation slice = RandomCoplanarSlice(n, rng);
      SolverOptions          options;
      options.limits.maxHypotheses = 20000;
      const PoseResult r = SolvePose(pattern, { slice }, options);
      noFrame += r.status == PoseStatus::NoFrame;
      spent += r.status == PoseStatus::BudgetSpent;
      converged += r.status == PoseStatus::Converged;
      most = std::max(most, r.search.hypotheses);
    }
    std::printf("   %-8d %10d %10d %12d %14lld %10.2f\n", n, noFrame, spent, converged, most, Seconds(t0) / trials);
  }
}

// Whether two poses place every fiducial's midpoint within `mm` of each other.
bool
PlaceAlike(const FiducialPattern & p, const RigidTransform & a, const RigidTransform & b, double mm)
{
  for (std::size_t i = 0; i < p.size(); ++i)
  {
    const Vector3 x = p.Curve(i).Position(p.Curve(i).MidParameter());
    if ((a.Inverse()(x) - b.Inverse()(x)).norm() > mm)
    {
      return false;
    }
  }
  return true;
}

// Every self-map of the truth among the reported poses, once each.
bool
EveryTurnReported(const FiducialPattern & p, const RigidTransform & truth, const PoseResult & r)
{
  std::vector<RigidTransform> poses{ r.deviceFromImage };
  poses.insert(poses.end(), r.alternatives.begin(), r.alternatives.end());
  return r.status == PoseStatus::Ambiguous && poses.size() == p.Symmetries().size() &&
         std::all_of(p.Symmetries().begin(), p.Symmetries().end(), [&](const PatternSymmetry & g) {
           return std::count_if(poses.begin(), poses.end(), [&](const RigidTransform & x) {
                    return PlaceAlike(p, x, g.motion * truth, 1.0);
                  }) == 1;
         });
}

// 7. The symmetric frames: 10 slices 3 mm apart (tilt up to 20°), noise-free and σ = 0.2 mm.
// Hints as a user gives them: the frame's +z, then (BRW) the side localizer 3's plate faces, each
// as the truth has it. Wrong: converged with a fiducial more than 1 mm from the truth's place.
void
Symmetric(int trials)
{
  for (const FiducialPattern & p : { FiducialPattern::ZFrame(), FiducialPattern::BRW() })
  {
    const bool brw = p.GetName() == "brw";
    for (const double sigma : { 0.0, 0.2 })
    {
      std::mt19937_64 rng(7);
      int             every = 0, wrong = 0, axisConverged = 0, bothRight = 0, refused = 0;
      const auto      t0 = std::chrono::steady_clock::now();
      for (int trial = 0; trial < trials; ++trial)
      {
        const SlicePose        pose = RandomFullCut(p, rng, 20 * Pi / 180, brw ? -60 : -12, brw ? 80 : 12);
        const auto             slices = Observe(p, pose.deviceFromImage, SliceStack(pose.plane, 10, 3.0), sigma, rng);
        const RigidTransform & truth = pose.deviceFromImage;
        const auto             isWrong = [&](const PoseResult & r) {
          return r.status == PoseStatus::Converged && !PlaceAlike(p, r.deviceFromImage, truth, 1.0);
        };
        const PoseResult r = SolvePose(p, slices);
        every += EveryTurnReported(p, truth, r);
        const OrientationHint axis{ Vector3::UnitZ(), truth.R.transpose() * Vector3::UnitZ() };
        const OrientationHint plate{ Vector3(0, -1, 0), truth.R.transpose() * Vector3(0, -1, 0) };
        const PoseResult      byAxis = ChooseOrientation(p, slices, r, { axis });
        const PoseResult      byBoth = ChooseOrientation(p, slices, r, { axis, plate });
        wrong += isWrong(r) + isWrong(byAxis) + isWrong(byBoth);
        axisConverged += byAxis.status == PoseStatus::Converged;
        bothRight += byBoth.status == PoseStatus::Converged && PlaceAlike(p, byBoth.deviceFromImage, truth, 1.0);
        refused += byBoth.status != PoseStatus::Converged;
      }
      std::printf(
        "\n7. %s, 10 slices 3 mm apart, sigma %.1f mm (%d sets, seed 7)\n", p.GetName().c_str(), sigma, trials);
      std::printf(
        "   every self-map of the truth reported (ambiguous, %zu poses): %.1f%%   converged on --frameAxis "
        "alone: %d   on both hints, right: %.1f%%   refused with both: %d   wrong and converged: %d   (%.1f s)\n",
        p.Symmetries().size(),
        100.0 * every / trials,
        axisConverged,
        100.0 * bothRight / trials,
        refused,
        wrong,
        Seconds(t0));
    }
  }
}
} // namespace

int
main(int argc, char * argv[])
{
  std::setvbuf(stdout, nullptr, _IOLBF, 0); // line by line, also into a file: long rows show progress
  const int poses = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int strays = argc > 2 ? std::atoi(argv[2]) : 2000;
  const int noise = argc > 3 ? std::atoi(argv[3]) : 2000;
  if (poses > 0)
  {
    NoiseFree(poses);
  }
  if (strays > 0)
  {
    Strays(strays);
  }
  if (noise > 0)
  {
    Noise(noise);
  }
  const int zframe = argc > 4 ? std::atoi(argv[4]) : 1000;
  if (zframe > 0)
  {
    ZFrame(zframe);
  }
  const int sparse = argc > 5 ? std::atoi(argv[5]) : 1000;
  if (sparse > 0)
  {
    Sparse(sparse);
  }
  const int random = argc > 6 ? std::atoi(argv[6]) : 20;
  if (random > 0)
  {
    RandomPoints(random);
  }
  const int symmetric = argc > 7 ? std::atoi(argv[7]) : 500;
  if (symmetric > 0)
  {
    Symmetric(symmetric);
  }
  return 0;
}
