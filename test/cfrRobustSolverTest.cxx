/*=========================================================================
 *  The robust solver: no labels, no start, stray points, all slices jointly,
 *  covariance, predicted TRE and the Cramér–Rao bound. Seeded and small; the full counts
 *  are in the CurveFiducialMonteCarlo bench program.
 *=========================================================================*/
#include "cfrCramerRao.h"
#include "cfrCorrespondenceSearch.h"
#include "cfrDistanceTriangle.h"
#include "cfrPoseRefinement.h"
#include "cfrRobustSolver.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

using testing::Observe;
using testing::PoseErrors;
using testing::RandomFullCut;
using testing::SlicePose;

// Targets within 60 mm of the frame axis, along its length.
std::vector<Vector3>
Targets()
{
  std::vector<Vector3> t;
  for (double z : { 0.0, 37.5, 75.0 })
  {
    for (double r : { 0.0, 30.0, 60.0 })
    {
      t.emplace_back(r, 0, z);
      if (r > 0)
      {
        t.emplace_back(0, r, z);
      }
    }
  }
  return t;
}

double
TargetErrorSquared(const RigidTransform & truth, const RigidTransform & estimate, const std::vector<Vector3> & targets)
{
  double sum = 0;
  for (const Vector3 & x : targets)
  {
    sum += (estimate(truth.Inverse()(x)) - x).squaredNorm();
  }
  return sum;
}

TEST(CrossingModel, JacobianMatchesFiniteDifferences)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::mt19937_64       rng(11);
  const SlicePose       pose = RandomFullCut(pattern, rng, 40 * Pi / 180, 0, 75);
  const Vector3         observed = pose.plane.FromPlane(Vector2(3, -4));
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    const CrossingFit fit =
      EvaluateCrossing(pattern.Curve(f), pose.deviceFromImage, pose.plane, observed, std::nan(""));
    ASSERT_TRUE(fit.valid);
    for (int c = 0; c < 6; ++c)
    {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      const double                h = c < 3 ? 1e-6 : 1e-4;
      d(c) = h;
      const CrossingFit plus =
        EvaluateCrossing(pattern.Curve(f), PerturbPose(pose.deviceFromImage, d), pose.plane, observed, fit.s);
      d(c) = -h;
      const CrossingFit minus =
        EvaluateCrossing(pattern.Curve(f), PerturbPose(pose.deviceFromImage, d), pose.plane, observed, fit.s);
      const Vector2 numeric = (plus.residual - minus.residual) / (2 * h);
      EXPECT_LT((numeric - fit.jacobian.col(c)).norm(), 1e-5 * std::max(1.0, numeric.norm()))
        << "fiducial " << f << " column " << c;
    }
  }
}

// RefinePose written plainly (a Jacobian for every trial, every trial evaluated to its end,
// Newton's first step evaluated afresh): the reference the cheaper steps must repeat bit for bit.
struct ReferenceEvaluation
{
  bool                     valid = true;
  std::vector<CrossingFit> fits;
  double                   cost = 0.0, sumSquares = 0.0;
};

ReferenceEvaluation
ReferenceEvaluate(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                  const RigidTransform & pose, const std::vector<LabelledPoint> & points, double k)
{
  ReferenceEvaluation e;
  for (const LabelledPoint & p : points)
  {
    const SliceObservation & slice = slices[p.slice];
    e.fits.push_back(
      EvaluateCrossing(pattern.Curve(p.fiducial), pose, slice.plane, slice.points[p.point].position, p.s));
    if (!e.fits.back().valid)
    {
      e.valid = false;
      return e;
    }
    const double r = e.fits.back().residual.norm();
    e.cost += (k <= 0 || r <= k) ? 0.5 * r * r : k * r - 0.5 * k * k;
    e.sumSquares += r * r;
  }
  return e;
}

RefinementResult
ReferenceRefinePose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                    const RigidTransform & start, std::vector<LabelledPoint> & points,
                    const RefinementOptions & options)
{
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  RefinementResult out;
  out.deviceFromImage = start;
  const double        k = options.huberThreshold;
  ReferenceEvaluation current = ReferenceEvaluate(pattern, slices, start, points, k);
  if (!current.valid || points.empty())
  {
    return out;
  }
  out.valid = true;
  Vector3 centre = Vector3::Zero();
  for (const CrossingFit & f : current.fits)
  {
    centre += f.imagePoint / static_cast<double>(points.size());
  }
  double spread = 1.0;
  for (const CrossingFit & f : current.fits)
  {
    spread = std::max(spread, (f.imagePoint - centre).norm());
  }
  double lambda = 1e-6;
  int    it = 0;
  while (it < options.maxIterations)
  {
    Matrix6 H = Matrix6::Zero();
    Vector6 g = Vector6::Zero();
    for (std::size_t i = 0; i < points.size(); ++i)
    {
      const CrossingFit & f = current.fits[i];
      const double        r = f.residual.norm(), w = (k <= 0 || r <= k) ? 1.0 : k / r;
      H += w * f.jacobian.transpose() * f.jacobian;
      g += w * f.jacobian.transpose() * f.residual;
    }
    double cosine = 0.0;
    for (int c = 0; c < 6; ++c)
    {
      if (H(c, c) > 0)
      {
        cosine = std::max(cosine, std::abs(g(c)) / std::sqrt(H(c, c) * std::max(2 * current.cost, 1e-300)));
      }
    }
    if (cosine <= options.gradientTolerance || current.cost == 0.0)
    {
      out.converged = true;
      break;
    }
    bool accepted = false, tinyStep = false;
    while (lambda < 1e16)
    {
      Matrix6 A = H;
      A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12 * H.diagonal().maxCoeff());
      const Vector6 delta = A.ldlt().solve(-g);
      const double  stepSize = delta.tail<3>().norm() + spread * delta.head<3>().norm();
      if (!delta.allFinite())
      {
        lambda *= 10;
        continue;
      }
      if (stepSize <= options.stepTolerance * spread)
      {
        tinyStep = true;
        break;
      }
      std::vector<LabelledPoint> trial = points;
      const RigidTransform       pose = PerturbPose(out.deviceFromImage, delta);
      for (std::size_t i = 0; i < trial.size(); ++i)
      {
        trial[i].s = current.fits[i].s;
      }
      ReferenceEvaluation next = ReferenceEvaluate(pattern, slices, pose, trial, k);
      if (next.valid && next.cost < current.cost)
      {
        tinyStep = current.cost - next.cost <= 1e-15 * current.cost;
        out.deviceFromImage = pose;
        current = std::move(next);
        for (std::size_t i = 0; i < points.size(); ++i)
        {
          points[i].s = current.fits[i].s;
        }
        lambda = std::max(1e-12, lambda / 10);
        accepted = true;
        ++it;
        break;
      }
      lambda *= 10;
    }
    if (tinyStep || !accepted)
    {
      out.converged = true;
      break;
    }
  }
  out.iterations = it;
  out.cost = current.cost;
  out.sumSquares = current.sumSquares;
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const CrossingFit & f = current.fits[i];
    out.residuals.push_back(f.residual);
    out.information += f.jacobian.transpose() * f.jacobian;
    points[i].s = f.s;
  }
  return out;
}

// RefinePose saves work (Jacobians for kept steps only, a rejected step's evaluation cut
// short, the plane at the pose once per slice, Newton's first step from the last root's
// point and tangent): the same steps, so the same pose, residuals and information, bit for bit.
TEST(PoseRefinement, TheCheaperStepsAreTheReferencesBitForBit)
{
  const FiducialPattern            pattern = FiducialPattern::Paper();
  std::mt19937_64                  rng(71);
  std::normal_distribution<double> g;
  int                              stepped = 0;
  for (int trial = 0; trial < 24; ++trial)
  {
    const SlicePose                     pose = RandomFullCut(pattern, rng, 45 * Pi / 180, 20, 55);
    std::vector<std::vector<int>>       truth;
    const std::vector<SliceObservation> slices = Observe(pattern,
                                                         pose.deviceFromImage,
                                                         testing::SliceStack(pose.plane, 1 + trial % 8, 6.0),
                                                         0.05 + 0.05 * (trial % 4),
                                                         rng,
                                                         0,
                                                         35,
                                                         3,
                                                         &truth);
    std::vector<LabelledPoint>          points;
    for (std::size_t k = 0; k < slices.size(); ++k)
    {
      for (std::size_t i = 0; i < truth[k].size(); ++i)
      {
        if (truth[k][i] >= 0)
        {
          LabelledPoint p;
          p.slice = static_cast<int>(k);
          p.point = static_cast<int>(i);
          p.fiducial = truth[k][i];
          points.push_back(p);
        }
      }
    }
    Eigen::Matrix<double, 6, 1> d;
    for (int c = 0; c < 6; ++c)
    {
      d(c) = (c < 3 ? 0.01 : 1.0) * g(rng);
    }
    const RigidTransform start = PerturbPose(pose.deviceFromImage, d);
    RefinementOptions    options;
    options.huberThreshold = trial % 3 == 0 ? 0.0 : 0.1 * (trial % 3);
    std::vector<LabelledPoint> a = points, b = points;
    const RefinementResult     actual = RefinePose(pattern, slices, start, a, options);
    const RefinementResult     expected = ReferenceRefinePose(pattern, slices, start, b, options);
    EXPECT_EQ(actual.valid, expected.valid) << "trial " << trial;
    if (!expected.valid)
    {
      continue; // a fiducial that does not cross its slice at the start
    }
    EXPECT_EQ(actual.converged, expected.converged) << "trial " << trial;
    EXPECT_EQ(actual.iterations, expected.iterations) << "trial " << trial;
    EXPECT_EQ(actual.deviceFromImage.R, expected.deviceFromImage.R) << "trial " << trial; // bit for bit, not nearly
    EXPECT_EQ(actual.deviceFromImage.b, expected.deviceFromImage.b) << "trial " << trial;
    EXPECT_EQ(actual.cost, expected.cost) << "trial " << trial;
    EXPECT_EQ(actual.sumSquares, expected.sumSquares) << "trial " << trial;
    EXPECT_EQ(actual.residuals, expected.residuals) << "trial " << trial;
    EXPECT_EQ(actual.information, expected.information) << "trial " << trial;
    for (std::size_t i = 0; i < a.size(); ++i)
    {
      EXPECT_EQ(a[i].s, b[i].s) << "trial " << trial << " point " << i;
    }
    stepped += expected.iterations > 0 ? 1 : 0;
  }
  EXPECT_GE(stepped, 18) << "most refinements start and take steps";
}

TEST(DistanceTriangle, FindsTheTrueParameters)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  const double          s[3] = { 40.0, 2.0, 4.5 }; // line z = 40, helices 2 and 3
  const Vector3         x0 = pattern.Curve(0).Position(s[0]), x1 = pattern.Curve(1).Position(s[1]),
                x2 = pattern.Curve(2).Position(s[2]);
  const auto sols = SolveDistanceTriangle(pattern, 0, 1, 2, (x0 - x1).norm(), (x0 - x2).norm(), (x1 - x2).norm());
  bool       found = false;
  for (const auto & t : sols)
  {
    found = found || (std::abs(t[0] - s[0]) < 1e-9 && std::abs(t[1] - s[1]) < 1e-9 && std::abs(t[2] - s[2]) < 1e-9);
  }
  EXPECT_TRUE(found) << sols.size() << " solutions, none the true one";
}

// Noise often leaves a triangle of centroids that no three points of the curves fit exactly
// (near an extremum of a distance between two helices): its near miss must still be found.
TEST(DistanceTriangle, FindsNearMissesOfNoisyTriangles)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  const double          sigma = 0.3, nearMiss = 3 * std::sqrt(2.0) * sigma;
  std::mt19937_64       rng(7);
  int                   inexact = 0, recovered = 0;
  for (int trial = 0; trial < 100; ++trial)
  {
    const SlicePose                     pose = RandomFullCut(pattern, rng, 45 * Pi / 180, 0, 75);
    std::vector<std::vector<int>>       truth;
    const std::vector<SliceObservation> slices =
      Observe(pattern, pose.deviceFromImage, { pose.plane }, sigma, rng, 0, 35, 3, &truth);
    const std::vector<ObservedPoint> & p = slices[0].points;
    for (int a = 0; a < 3; ++a)
    {
      const int    b = a + 1, c = a + 2, f[3] = { truth[0][a], truth[0][b], truth[0][c] };
      const double d[3] = { (p[a].position - p[b].position).norm(),
                            (p[a].position - p[c].position).norm(),
                            (p[b].position - p[c].position).norm() };
      if (!SolveDistanceTriangle(pattern, f[0], f[1], f[2], d[0], d[1], d[2]).empty())
      {
        continue;
      }
      ++inexact;
      bool ok = false;
      for (const auto & t : SolveDistanceTriangle(pattern, f[0], f[1], f[2], d[0], d[1], d[2], nearMiss))
      {
        const Vector3 x[3] = { pattern.Curve(f[0]).Position(t[0]),
                               pattern.Curve(f[1]).Position(t[1]),
                               pattern.Curve(f[2]).Position(t[2]) };
        const double  miss = std::max({ std::abs((x[0] - x[1]).norm() - d[0]),
                                        std::abs((x[0] - x[2]).norm() - d[1]),
                                        std::abs((x[1] - x[2]).norm() - d[2]) });
        EXPECT_LE(miss, nearMiss + 1e-9);
        ok = true;
      }
      recovered += ok;
    }
  }
  std::printf("noisy true triangles without an exact solution: %d; near miss found for %d\n", inexact, recovered);
  EXPECT_GE(inexact, 20);
  EXPECT_GE(recovered, 0.8 * inexact); // the rest lie past a fiducial's end, or at a tangency of the sweep
}

TEST(RobustSolver, NoiseFreeSingleSlicesWithoutLabelsOrStart)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::mt19937_64       rng(2026);
  int                   failures = 0;
  const int             trials = 300;
  for (int trial = 0; trial < trials; ++trial)
  {
    const SlicePose                     pose = RandomFullCut(pattern, rng, 45 * Pi / 180, 0, 75);
    std::vector<std::vector<int>>       truth;
    const std::vector<SliceObservation> slices =
      Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.0, rng, 0, 35, 3, &truth);
    const PoseResult r = SolvePose(pattern, slices);
    const auto [e1, e2] = PoseErrors(pose.deviceFromImage, r.deviceFromImage);
    const bool ok = r.status == PoseStatus::Converged && e1 <= 1e-9 && e2 <= 1e-9 && r.slices[0].labels == truth[0];
    if (!ok)
    {
      ++failures;
      ADD_FAILURE() << "trial " << trial << ": " << ToString(r.status) << " " << r.message << " e1 " << e1 << " e2 "
                    << e2;
    }
  }
  EXPECT_EQ(failures, 0);
}


TEST(RobustSolver, SteepSlicesThatCutOnlySomeFiducials)
{
  // Tilts of 45–70°: the slice leaves the frame before it cuts every fiducial; any 4 or more
  // crossings (a helix may be cut twice) must still give the exact pose.
  const FiducialPattern                  pattern = FiducialPattern::Paper();
  std::mt19937_64                        rng(18);
  std::uniform_real_distribution<double> u01(0, 1);
  for (int trial = 0; trial < 60;)
  {
    RigidTransform imageFrame;
    imageFrame.R = testing::RandomRotation(rng);
    const std::array<double, 3> b = testing::Draws<3>(u01, rng);
    imageFrame.b = Vector3(50 * b[0], 50 * b[1], 50 * b[2]);
    const std::array<double, 4> d = testing::Draws<4>(u01, rng); // height, tilt, azimuth, roll
    const SlicePose             pose = testing::MakeSlicePose(
      75 * d[0], (45 + 25 * d[1]) * Pi / 180, 2 * Pi * d[2], 2 * Pi * d[3], Vector2::Zero(), imageFrame);
    const std::vector<Crossing> c = ComputeCrossings(pattern, pose.deviceFromImage, pose.plane);
    bool                        distinct = c.size() >= 4;
    for (std::size_t a = 0; a < c.size(); ++a)
    {
      for (std::size_t b = a + 1; b < c.size(); ++b)
      {
        distinct = distinct && (c[a].imagePoint - c[b].imagePoint).norm() >= pattern.GetTubeDiameter();
      }
    }
    if (!distinct)
    {
      continue;
    }
    ++trial;
    const PoseResult r = SolvePose(pattern, Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.0, rng));
    const auto [e1, e2] = PoseErrors(pose.deviceFromImage, r.deviceFromImage);
    EXPECT_EQ(r.status, PoseStatus::Converged) << "trial " << trial << ": " << r.message;
    EXPECT_LE(e1, 1e-9) << "trial " << trial;
    EXPECT_LE(e2, 1e-9) << "trial " << trial;
  }
}

TEST(RobustSolver, StrayPointsAreRejectedAndTheirSlicesStillSolve)
{
  const FiducialPattern              pattern = FiducialPattern::Paper();
  std::mt19937_64                    rng(7);
  std::uniform_int_distribution<int> strays(1, 3);
  for (int trial = 0; trial < 40; ++trial)
  {
    const SlicePose                     pose = RandomFullCut(pattern, rng, 45 * Pi / 180, 0, 75);
    std::vector<std::vector<int>>       truth;
    const std::vector<SliceObservation> slices =
      Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.0, rng, strays(rng), 35, 3, &truth);
    const PoseResult r = SolvePose(pattern, slices);
    const auto [e1, e2] = PoseErrors(pose.deviceFromImage, r.deviceFromImage);
    EXPECT_EQ(r.status, PoseStatus::Converged) << "trial " << trial << ": " << r.message;
    EXPECT_LE(e1, 1e-9) << "trial " << trial;
    EXPECT_LE(e2, 1e-9) << "trial " << trial;
    EXPECT_EQ(r.slices[0].labels, truth[0]) << "trial " << trial << ": strays must be -1, fiducials labelled";
  }
}

TEST(RobustSolver, MultiSliceSetsWithPartialSlicesAndStrays)
{
  const FiducialPattern              pattern = FiducialPattern::Paper();
  std::mt19937_64                    rng(8);
  std::uniform_int_distribution<int> strays(1, 3);
  int                                partial = 0;
  for (int trial = 0; trial < 8; ++trial)
  {
    const SlicePose               pose = RandomFullCut(pattern, rng, 45 * Pi / 180, 20, 55);
    std::vector<SliceObservation> slices;
    std::vector<std::vector<int>> truth;
    for (const ImagePlane & plane : testing::SliceStack(pose.plane, 12, 7.0))
    {
      slices.push_back(Observe(pattern, pose.deviceFromImage, { plane }, 0.0, rng, strays(rng), 35, 3, &truth)[0]);
    }
    const PoseResult r = SolvePose(pattern, slices);
    const auto [e1, e2] = PoseErrors(pose.deviceFromImage, r.deviceFromImage);
    EXPECT_EQ(r.status, PoseStatus::Converged) << "trial " << trial << ": " << r.message;
    EXPECT_LE(e1, 1e-9) << "trial " << trial;
    EXPECT_LE(e2, 1e-9) << "trial " << trial;
    for (std::size_t k = 0; k < slices.size(); ++k)
    {
      EXPECT_EQ(r.slices[k].labels, truth[k]) << "trial " << trial << " slice " << k;
      const int fiducials =
        static_cast<int>(std::count_if(truth[k].begin(), truth[k].end(), [](int l) { return l >= 0; }));
      partial += fiducials > 0 && fiducials < 5;
      EXPECT_EQ(r.slices[k].used, fiducials > 0) << "trial " << trial << " slice " << k << ": " << r.slices[k].status;
    }
  }
  EXPECT_GT(partial, 0) << "the sets must include slices that cut only some fiducials";
}

TEST(RobustSolver, ASliceThatFitsNothingIsDroppedAndSaysWhy)
{
  const FiducialPattern         pattern = FiducialPattern::Paper();
  std::mt19937_64               rng(9);
  const SlicePose               pose = RandomFullCut(pattern, rng, 30 * Pi / 180, 20, 55);
  std::vector<SliceObservation> slices =
    Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 3, 5.0), 0.0, rng);
  // A slice through the frame whose points are all elsewhere (e.g. another object).
  SliceObservation junk;
  junk.plane = pose.plane;
  for (int p = 0; p < 4; ++p)
  {
    ObservedPoint o;
    o.position = pose.plane.FromPlane(Vector2(150 + 20 * p, -120 + 7 * p * p));
    junk.points.push_back(o);
  }
  slices.push_back(junk);
  const PoseResult r = SolvePose(pattern, slices);
  ASSERT_EQ(r.status, PoseStatus::Converged) << r.message;
  EXPECT_LE(PoseErrors(pose.deviceFromImage, r.deviceFromImage).first, 1e-9);
  EXPECT_FALSE(r.slices[3].used);
  EXPECT_NE(r.slices[3].status.find("dropped"), std::string::npos) << r.slices[3].status;
  EXPECT_EQ(r.slices[3].labels, std::vector<int>(4, -1));
  for (int k = 0; k < 3; ++k)
  {
    EXPECT_TRUE(r.slices[k].used) << r.slices[k].status;
  }
}

// The Z-frame is symmetric under a half turn about its y axis: every data set fits two poses.
TEST(RobustSolver, ZFrameAxialSlicesReportTheSymmetricPoses)
{
  const FiducialPattern pattern = FiducialPattern::ZFrame();
  std::mt19937_64       rng(10);
  const Matrix3         S = Eigen::AngleAxisd(Pi, Vector3::UnitY()).toRotationMatrix();
  for (int trial = 0; trial < 6; ++trial)
  {
    std::uniform_real_distribution<double> u(-1, 1);
    RigidTransform                         imageFrame;
    imageFrame.R = testing::RandomRotation(rng);
    const std::array<double, 3> b = testing::Draws<3>(u, rng);
    imageFrame.b = Vector3(50 * b[0], 50 * b[1], 50 * b[2]);
    const std::array<double, 6> d = testing::Draws<6>(u, rng); // height, tilt, azimuth, roll, offset
    const SlicePose             pose = testing::MakeSlicePose(
      12 * d[0], 0.25 * std::abs(d[1]), Pi * d[2], Pi * d[3], Vector2(5 * d[4], 5 * d[5]), imageFrame);
    const std::vector<ImagePlane> planes =
      trial % 2 ? testing::SliceStack(pose.plane, 5, 6.0) : std::vector<ImagePlane>{ pose.plane };
    const std::vector<SliceObservation> slices = Observe(pattern, pose.deviceFromImage, planes, 0.0, rng);
    ASSERT_EQ(slices[0].points.size(), 7u);
    const PoseResult r = SolvePose(pattern, slices);
    ASSERT_EQ(r.status, PoseStatus::Ambiguous) << "trial " << trial << ": " << r.message;
    ASSERT_EQ(r.alternatives.size(), 1u);
    RigidTransform mirrored;
    mirrored.R = S * pose.deviceFromImage.R;
    mirrored.b = S * pose.deviceFromImage.b;
    const RigidTransform & other = r.alternatives[0];
    const bool             direct =
      PoseErrors(pose.deviceFromImage, r.deviceFromImage).first < 1e-9 && PoseErrors(mirrored, other).first < 1e-9 &&
      PoseErrors(pose.deviceFromImage, r.deviceFromImage).second < 1e-9 && PoseErrors(mirrored, other).second < 1e-9;
    const bool swapped =
      PoseErrors(mirrored, r.deviceFromImage).first < 1e-9 && PoseErrors(pose.deviceFromImage, other).first < 1e-9 &&
      PoseErrors(mirrored, r.deviceFromImage).second < 1e-9 && PoseErrors(pose.deviceFromImage, other).second < 1e-9;
    EXPECT_TRUE(direct || swapped) << "trial " << trial << ": the pose and its mirror must both be reported";
  }
}

TEST(RobustSolver, TooFewPointsAreUnderDetermined)
{
  const FiducialPattern         pattern = FiducialPattern::Paper();
  std::mt19937_64               rng(12);
  const SlicePose               pose = RandomFullCut(pattern, rng, 20 * Pi / 180, 0, 75);
  std::vector<SliceObservation> slices = Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.0, rng);
  slices[0].points.resize(3);
  const PoseResult r = SolvePose(pattern, slices);
  EXPECT_EQ(r.status, PoseStatus::UnderDetermined) << r.message;
  EXPECT_FALSE(r.message.empty());
  EXPECT_FALSE(r.slices[0].used);
}

TEST(RobustSolver, CollinearPointsAreUnderDetermined)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  SliceObservation      slice;
  for (int p = 0; p < 5; ++p)
  {
    ObservedPoint o;
    o.position = Vector3(-20 + 10 * p, 0.5 * (-20 + 10 * p), 0);
    slice.points.push_back(o);
  }
  const PoseResult r = SolvePose(pattern, { slice });
  EXPECT_EQ(r.status, PoseStatus::UnderDetermined) << r.message;
  EXPECT_NE(r.message.find("collinear"), std::string::npos) << r.message;
}

TEST(RobustSolver, SlicesParallelToTheFiducialsAreUnderDetermined)
{
  // Sagittal slices of the Z-frame run parallel to its six side rods: one point each.
  const FiducialPattern pattern = FiducialPattern::ZFrame();
  RigidTransform        deviceFromImage;
  deviceFromImage.b = Vector3(1, 2, 3);
  std::vector<SliceObservation> slices;
  for (double x : { -20.0, -10.0, 0.0, 10.0, 20.0 })
  {
    const ImagePlane plane = ImagePlane::FromNormal(Vector3(x, 0, 0), Vector3::UnitX());
    slices.push_back(testing::SimulateSlice(pattern, deviceFromImage, plane, false));
    EXPECT_LE(slices.back().points.size(), 1u);
  }
  const PoseResult r = SolvePose(pattern, slices);
  EXPECT_EQ(r.status, PoseStatus::UnderDetermined) << r.message;
}

TEST(RobustSolver, StartsThePaperAlgorithmsOnUnlabelledData)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  RigidTransform        truth; // the half turn that algorithm 2 cannot reach from R = I
  truth.R = testing::RotationZ(Pi) * RotationFromVector(Vector3(0.3, -0.2, 0));
  truth.b = Vector3(3, -2, 40);
  const std::vector<SliceObservation> slices{ testing::SimulateSlice(pattern, truth, ImagePlane(), false) };
  ASSERT_EQ(slices[0].points.size(), 5u);
  for (Algorithm algorithm : { Algorithm::PaperDistance, Algorithm::PaperJoint })
  {
    SolverOptions options;
    options.algorithm = algorithm;
    options.start = StartingPoint::Robust;
    const PoseResult r = SolvePose(pattern, slices, options);
    EXPECT_EQ(r.status, PoseStatus::Converged) << ToString(algorithm) << ": " << r.message;
    EXPECT_EQ(r.algorithm, algorithm);
    EXPECT_LT(PoseErrors(truth, r.deviceFromImage).first, 1e-7) << ToString(algorithm);
    EXPECT_LT(PoseErrors(truth, r.deviceFromImage).second, 1e-6) << ToString(algorithm);
  }
}

TEST(RobustSolver, IterationLimitIsNotConverged)
{
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::mt19937_64                     rng(13);
  const SlicePose                     pose = RandomFullCut(pattern, rng, 30 * Pi / 180, 20, 55);
  const std::vector<SliceObservation> slices =
    Observe(pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 10, 3.0), 0.3, rng);
  SolverOptions options;
  options.maxIterations = 1;
  const PoseResult r = SolvePose(pattern, slices, options);
  EXPECT_EQ(r.status, PoseStatus::NotConverged) << r.message;
  options.maxIterations = 100;
  EXPECT_EQ(SolvePose(pattern, slices, options).status, PoseStatus::Converged);
}

TEST(CramerRao, ScalesWithNoiseAndShrinksWithSlices)
{
  const FiducialPattern      pattern = FiducialPattern::Paper();
  std::mt19937_64            rng(14);
  const SlicePose            pose = RandomFullCut(pattern, rng, 30 * Pi / 180, 30, 45);
  const std::vector<Vector3> targets = Targets();
  const CramerRaoResult      one = CramerRaoBound(pattern, { pose.plane }, pose.deviceFromImage, 0.3, targets);
  const CramerRaoResult      two = CramerRaoBound(pattern, { pose.plane }, pose.deviceFromImage, 0.6, targets);
  const CramerRaoResult      many =
    CramerRaoBound(pattern, testing::SliceStack(pose.plane, 30, 2.0), pose.deviceFromImage, 0.3, targets);
  ASSERT_TRUE(one.determined && two.determined && many.determined);
  EXPECT_EQ(one.crossings, 5);
  EXPECT_NEAR(two.rmsTargetError, 2 * one.rmsTargetError, 1e-9 * one.rmsTargetError);
  EXPECT_LT(many.rmsTargetError, 0.5 * one.rmsTargetError);
  EXPECT_GT(many.crossings, 100);
  const CramerRaoResult none =
    CramerRaoBound(pattern,
                   { ImagePlane::FromNormal(pose.plane.origin + 500 * pose.plane.Normal(), pose.plane.Normal()) },
                   pose.deviceFromImage,
                   0.3,
                   targets);
  EXPECT_FALSE(none.determined);
}

// Small-count versions of the Monte Carlo figures: the ML refinement reaches the bound for
// volumes; single slices are nonlinear at these noise levels, so their bound is looser.
void
CheckEfficiency(int slicesPerSet, double sigma, int trials, double maxRatio, double predictionTolerance, unsigned seed)
{
  const FiducialPattern      pattern = FiducialPattern::Paper();
  const std::vector<Vector3> targets = Targets();
  std::mt19937_64            rng(seed);
  double                     observed = 0, bound = 0, predicted = 0;
  int                        ambiguous = 0;
  for (int trial = 0; trial < trials; ++trial)
  {
    const SlicePose pose =
      RandomFullCut(pattern, rng, 45 * Pi / 180, slicesPerSet > 1 ? 30 : 0, slicesPerSet > 1 ? 45 : 75);
    const std::vector<ImagePlane> planes =
      slicesPerSet > 1 ? testing::SliceStack(pose.plane, slicesPerSet, 2.0) : std::vector<ImagePlane>{ pose.plane };
    SolverOptions options;
    options.targets = targets;
    const PoseResult r = SolvePose(pattern, Observe(pattern, pose.deviceFromImage, planes, sigma, rng), options);
    // A single slice near the ambiguity test's threshold may fall either side of it with the
    // compiler's rounding: Ambiguous is honest there, if rare and the true basin (3 CRB) is among its poses.
    if (slicesPerSet == 1 && r.status == PoseStatus::Ambiguous)
    {
      const double crb = CramerRaoBound(pattern, planes, pose.deviceFromImage, sigma, targets).rmsTargetError;
      const auto   nearTruth = [&](const RigidTransform & T) {
        return std::sqrt(TargetErrorSquared(pose.deviceFromImage, T, targets) / targets.size()) <= 3 * crb;
      };
      EXPECT_TRUE(nearTruth(r.deviceFromImage) || std::any_of(r.alternatives.begin(), r.alternatives.end(), nearTruth))
        << "trial " << trial;
      ASSERT_LE(++ambiguous, trials / 20) << "trial " << trial << ": " << r.message;
      continue;
    }
    ASSERT_EQ(r.status, PoseStatus::Converged) << "trial " << trial << ": " << r.message;
    ASSERT_TRUE(r.hasCovariance);
    ASSERT_EQ(r.predictedTRE.size(), targets.size());
    const CramerRaoResult crb = CramerRaoBound(pattern, planes, pose.deviceFromImage, sigma, targets);
    ASSERT_TRUE(crb.determined);
    observed += TargetErrorSquared(pose.deviceFromImage, r.deviceFromImage, targets);
    bound += crb.rmsTargetError * crb.rmsTargetError * targets.size();
    for (double p : r.predictedTRE)
    {
      predicted += p * p;
    }
  }
  const double ratio = std::sqrt(observed / bound), prediction = std::sqrt(predicted / observed);
  std::printf("%d slice(s), sigma %.1f, %d trials: RMS TRE / CRB = %.3f, predicted / observed = %.3f\n",
              slicesPerSet,
              sigma,
              trials,
              ratio,
              prediction);
  EXPECT_LE(ratio, maxRatio);
  EXPECT_GE(ratio, 0.6) << "an estimator cannot beat the bound by this much: the bound or the errors are wrong";
  EXPECT_LE(prediction, 1.0 + predictionTolerance);
  EXPECT_GE(prediction, 1.0 / (1.0 + predictionTolerance));
}

TEST(RobustSolver, VolumesReachTheCramerRaoBound)
{
  CheckEfficiency(30, 0.3, 30, 1.3, 0.35, 15);
}

TEST(RobustSolver, SingleSlicesStayNearTheCramerRaoBound)
{
  CheckEfficiency(1, 0.1, 60, 2.0, 1.5, 16);
}

// At σ = 0.5 mm a different pose can fit four of a single slice's five points almost exactly
// while the true fit of all five is loose: the ranking must still prefer the five, whether σ
// is given (likelihood-ratio cap) or estimated (F-test promotion). The seed and sequence are
// the Monte Carlo program's, whose trials 3, 88 and 138 are such cases.
TEST(RobustSolver, NoisySingleSlicesKeepEveryCrossing)
{
  const FiducialPattern      pattern = FiducialPattern::Paper();
  const std::vector<Vector3> targets = Targets();
  for (const bool given : { false, true })
  {
    std::mt19937_64 rng(108);
    double          observed = 0, bound = 0;
    int             converged = 0;
    for (int trial = 0; trial < 140; ++trial)
    {
      const SlicePose                     pose = RandomFullCut(pattern, rng, 45 * Pi / 180, 0, 75);
      const std::vector<SliceObservation> slices = Observe(pattern, pose.deviceFromImage, { pose.plane }, 0.5, rng);
      SolverOptions                       options;
      options.noiseSigma = given ? 0.5 : 0.0;
      const PoseResult r = SolvePose(pattern, slices, options);
      if (r.status != PoseStatus::Converged)
      {
        continue; // Ambiguous: listed, not chosen
      }
      ++converged;
      EXPECT_EQ(r.slices[0].pointsUsed, static_cast<int>(slices[0].points.size()))
        << "trial " << trial << (given ? ", σ given" : ", σ estimated");
      observed += TargetErrorSquared(pose.deviceFromImage, r.deviceFromImage, targets);
      const CramerRaoResult crb = CramerRaoBound(pattern, { pose.plane }, pose.deviceFromImage, 0.5, targets);
      bound += crb.rmsTargetError * crb.rmsTargetError * targets.size();
    }
    EXPECT_GE(converged, 130);
    EXPECT_LE(std::sqrt(observed / bound), 1.3) << (given ? "σ given" : "σ estimated");
  }
}

// The Monte Carlo program's hardest single slices (σ estimated), replayed from its seeds:
// without near misses and with hypotheses judged by their own covariance, each would end far
// from the truth (TRE 17–97 mm). Each must land in the true minimum's basin
// (TRE within 3 × the CRB) — or say Ambiguous and list the true basin among the poses of
// nearly equal fit (σ = 0.1, trial 806: its global fit is another minimum, at the threshold).
struct HardSlice
{
  double sigma;
  int    trial;
};

TEST(RobustSolver, HardNoisySingleSlicesReachTheTrueBasin)
{
  const FiducialPattern      pattern = FiducialPattern::Paper();
  const std::vector<Vector3> targets = Targets();
  for (const HardSlice hard : { HardSlice{ 0.1, 806 },
                                HardSlice{ 0.3, 1855 },
                                HardSlice{ 0.5, 622 },
                                HardSlice{ 0.5, 818 },
                                HardSlice{ 0.5, 1016 },
                                HardSlice{ 0.5, 1654 },
                                HardSlice{ 0.5, 1738 } })
  {
    std::mt19937_64 rng(3 + static_cast<int>(10 * hard.sigma) + 100); // CurveFiducialMonteCarlo's seed
    for (int trial = 0;; ++trial)
    {
      const SlicePose                     pose = RandomFullCut(pattern, rng, 45 * Pi / 180, 0, 75);
      const std::vector<SliceObservation> slices =
        Observe(pattern, pose.deviceFromImage, { pose.plane }, hard.sigma, rng, 0, 35, 3);
      if (trial < hard.trial)
      {
        continue;
      }
      const double crb =
        CramerRaoBound(pattern, { pose.plane }, pose.deviceFromImage, hard.sigma, targets).rmsTargetError;
      const auto inBasin = [&](const RigidTransform & T) {
        return std::sqrt(TargetErrorSquared(pose.deviceFromImage, T, targets) / targets.size()) <= 3 * crb;
      };
      SolverOptions options;
      options.targets = targets;
      const PoseResult  r = SolvePose(pattern, slices, options);
      const std::string which =
        "sigma " + std::to_string(hard.sigma) + ", trial " + std::to_string(hard.trial) + ": " + r.message;
      // Trial 806 sits at the ambiguity test's threshold: Ambiguous with the truth among its
      // poses, or (with another compiler's rounding) Converged in the true basin.
      if (r.status == PoseStatus::Ambiguous)
      {
        EXPECT_TRUE(inBasin(r.deviceFromImage) || std::any_of(r.alternatives.begin(), r.alternatives.end(), inBasin))
          << which;
      }
      else
      {
        ASSERT_EQ(r.status, PoseStatus::Converged) << which;
        EXPECT_EQ(r.slices[0].pointsUsed, 5) << which;
        EXPECT_TRUE(inBasin(r.deviceFromImage))
          << which << "; TRE "
          << std::sqrt(TargetErrorSquared(pose.deviceFromImage, r.deviceFromImage, targets) / targets.size())
          << " mm, CRB " << crb << " mm";
      }
      break;
    }
  }
}

// One noisy single slice (σ = 0.5, σ estimated) whose true correspondence has two minima: the
// true one (rms 0.78 mm) and one 86 mm off at the targets (rms 0.88 mm). Its search ranked the
// worse minimum's triangle first among those explaining all 5 points, and only that one was
// refined: Converged 86 mm off. It was trial 109 of NoisySingleSlicesKeepEveryCrossing as clang
// drew it (before testing::Draws fixed the order of the draws), kept here to the last bit. Now
// both minima are refined: the true one is the pose, and the other, nearly as good to 5 points,
// makes it Ambiguous — never Converged away from the truth.
TEST(RobustSolver, ACorrespondenceWithTwoMinimaIsNeverConvergedInTheWorse)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  RigidTransform        truth;
  truth.R << -0.39395457552097546, 0.84910617691966184, -0.35187851986582497, 0.66056547509082797, 0.52776054471055411,
    0.53396822055703619, 0.63910331367011119, -0.02207957797818827, -0.7688039065276584;
  truth.b = Vector3(39.481508144348041, 22.422966546126631, -0.6492498107832585);
  SliceObservation slice;
  slice.plane.origin = Vector3(12.523828535981437, -40.562571728649786, -8.676930216867575);
  slice.plane.u = Vector3(0.26953350805354259, -0.95355727928852108, -0.13446264593642487);
  slice.plane.v = Vector3(-0.92599777639378222, -0.21831091260725843, -0.30800724593807316);
  for (const Vector3 & y : { Vector3(-7.0278175268566336, -23.312135301387737, -10.363476467700966),
                             Vector3(29.487998842345171, -30.866930143021939, -1.7791301310372765),
                             Vector3(19.835683874269741, -21.896945153737828, -2.5117694564419479),
                             Vector3(-5.2461558700524513, -62.845843622673833, -18.574548674371997),
                             Vector3(3.9038349767859137, -69.46600645277266, -17.465121968373076) })
  {
    ObservedPoint p;
    p.position = y;
    slice.points.push_back(p);
  }
  const std::vector<Vector3> targets = Targets();
  const double               crb = CramerRaoBound(pattern, { slice.plane }, truth, 0.5, targets).rmsTargetError;
  const auto                 tre = [&](const RigidTransform & T) {
    return std::sqrt(TargetErrorSquared(truth, T, targets) / targets.size());
  };
  const PoseResult r = SolvePose(pattern, { slice });
  ASSERT_TRUE(r.status == PoseStatus::Converged || r.status == PoseStatus::Ambiguous) << r.message;
  EXPECT_LE(tre(r.deviceFromImage), 3 * crb) << r.message << ": the better minimum is the pose (CRB " << crb << " mm)";
  EXPECT_EQ(r.slices[0].pointsUsed, 5);
  if (r.status == PoseStatus::Ambiguous)
  {
    ASSERT_EQ(r.alternatives.size(), 1u);
    EXPECT_GT(tre(r.alternatives[0]), 10 * crb) << "the other minimum, listed";
  }
}

TEST(RobustSolver, GivenLabelsAreHonoured)
{
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::mt19937_64                     rng(17);
  const SlicePose                     pose = RandomFullCut(pattern, rng, 40 * Pi / 180, 0, 75);
  const std::vector<SliceObservation> slices{ testing::SimulateSlice(pattern, pose.deviceFromImage, pose.plane, true) };
  const PoseResult                    r = SolvePose(pattern, slices);
  ASSERT_EQ(r.status, PoseStatus::Converged) << r.message;
  EXPECT_LE(PoseErrors(pose.deviceFromImage, r.deviceFromImage).first, 1e-9);
  for (std::size_t p = 0; p < slices[0].points.size(); ++p)
  {
    EXPECT_EQ(r.slices[0].labels[p], slices[0].points[p].label);
  }
}

} // namespace
} // namespace cfr

namespace cfr
{
namespace
{
// A line frame of another kind (three N-localizers): every axial-ish slice is solved exactly,
// or reported Ambiguous with the true pose among the candidates (slices that cut few rods).
TEST(RobustSolver, NLocalizerSlicesAreSolvedOrHonestlyAmbiguous)
{
  const FiducialPattern                  pattern = FiducialPattern::NLocalizer();
  std::mt19937_64                        rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int                                    exact = 0;
  for (int trial = 0; trial < 50; ++trial)
  {
    RigidTransform              truth;
    const std::array<double, 3> angles = testing::Draws<3>(u, rng), shift = testing::Draws<3>(u, rng);
    truth.R = RotationFromVector(Vector3(0.3 * angles[0], 0.3 * angles[1], 3.14 * angles[2]));
    truth.b = Vector3(5 * shift[0], 5 * shift[1], 60 + 30 * shift[2]);
    const PoseResult r = SolvePose(pattern, { SimulateSlice(pattern, truth, ImagePlane(), false) });
    const auto       near = [&](const RigidTransform & t) {
      return (t.R - truth.R).norm() < 1e-9 && (t.b - truth.b).norm() < 1e-9;
    };
    if (r.status == PoseStatus::Converged)
    {
      EXPECT_TRUE(near(r.deviceFromImage)) << "trial " << trial;
      ++exact;
    }
    else
    {
      ASSERT_EQ(r.status, PoseStatus::Ambiguous) << "trial " << trial << ": " << r.message;
      bool found = near(r.deviceFromImage);
      for (const RigidTransform & a : r.alternatives)
      {
        found = found || near(a);
      }
      EXPECT_TRUE(found) << "trial " << trial << ": the truth is not among the ambiguous poses";
    }
  }
  EXPECT_GE(exact, 45);
}
} // namespace
} // namespace cfr
