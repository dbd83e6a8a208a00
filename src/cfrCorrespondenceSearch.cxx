/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrCorrespondenceSearch.h"

#include "cfrAbsoluteOrientation.h"
#include "cfrCramerRao.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <tuple>

namespace cfr
{
namespace
{
constexpr int    SamplesPerCurve = 128; // ~0.6 mm apart on the paper's fiducials
constexpr int    SweepStride = 2;       // the sweep uses every other sample
constexpr double FoldGate = 5.0;        // mm: Newton starts near a tangency of the sweep

constexpr int    BlockSegments = 16;    // the root scan skips blocks of segments by their bounding spheres

// Each fiducial sampled densely once: the root scans run on these, block by block.
struct CurveSamples
{
  std::vector<double>  s;
  std::vector<Vector3> x;
  std::vector<Vector3> blockCentre; // per block of BlockSegments segments
  std::vector<double>  blockRadius; // covers its samples and the arcs between them
};

std::vector<CurveSamples>
SampleCurves(const FiducialPattern & pattern)
{
  std::vector<CurveSamples> out(pattern.size());
  for (std::size_t i = 0; i < pattern.size(); ++i)
  {
    // 2% beyond each end, so that crossings at the very ends are bracketed too.
    const FiducialCurve & c = pattern.Curve(i);
    const double          margin = 0.02 * (c.GetS1() - c.GetS0());
    const double          s0 = c.GetS0() - margin, s1 = c.GetS1() + margin;
    for (int m = 0; m < SamplesPerCurve; ++m)
    {
      const double s = s0 + (s1 - s0) * m / (SamplesPerCurve - 1);
      out[i].s.push_back(s);
      out[i].x.push_back(c.Position(s));
    }
    for (int first = 0; first + 1 < SamplesPerCurve; first += BlockSegments)
    {
      const int last = std::min(first + BlockSegments, SamplesPerCurve - 1);
      Vector3   centre = Vector3::Zero();
      for (int m = first; m <= last; ++m)
      {
        centre += out[i].x[m] / (last - first + 1);
      }
      double radius = 0.0, chord = 0.0;
      for (int m = first; m <= last; ++m)
      {
        radius = std::max(radius, (out[i].x[m] - centre).norm());
        chord = m > first ? std::max(chord, (out[i].x[m] - out[i].x[m - 1]).norm()) : chord;
      }
      out[i].blockCentre.push_back(centre);
      out[i].blockRadius.push_back(radius + chord); // an arc strays less than a chord from its ends
    }
  }
  return out;
}

// The parameters t where |x(t) − p| = d: sign changes on the samples, then one safeguarded
// Newton step from the linear interpolation (the sweep needs them only to start the 3 × 3
// polish of PolishTriangle, which settles them exactly). With `grazes`, also the samples where
// |x(t) − p| − d has a local minimum of magnitude ≤ nearMiss without changing sign: a sphere
// that (nearly) grazes the curve, where noise often removes the two roots. They are kept apart
// from the roots, whose order the sweep follows as branches.
std::vector<double>
DistanceRoots(const FiducialCurve & curve, const CurveSamples & samples, const Vector3 & p, double d, double nearMiss,
              std::vector<double> * grazes)
{
  std::vector<double> roots;
  const double        d2 = d * d;
  // |x − p| within nearMiss of d, in squares (no square root per sample).
  const double inner = std::max(0.0, d - nearMiss), near0 = inner * inner - d2, near1 = (d + nearMiss) * (d + nearMiss) - d2;
  const auto   f = [&](int m) { return (samples.x[m] - p).squaredNorm() - d2; };
  for (std::size_t block = 0; block < samples.blockCentre.size(); ++block)
  {
    // Every point of the block is within its radius of its centre: skip it if none can be d from p.
    if (std::abs((samples.blockCentre[block] - p).norm() - d) > samples.blockRadius[block] + nearMiss)
    {
      continue;
    }
    const int first = static_cast<int>(block) * BlockSegments;
    const int last = std::min(first + BlockSegments, SamplesPerCurve - 1);
    double    fPrev = f(first);
    for (int m = first + 1; m <= last; ++m)
    {
      const double fm = f(m);
      if ((fm < 0) != (fPrev < 0))
      {
        const double lo = samples.s[m - 1], hi = samples.s[m];
        double       t = lo + (hi - lo) * fPrev / (fPrev - fm);
        const Vector3 e = curve.Position(t) - p;
        const double  fp = 2 * e.dot(curve.Tangent(t));
        const double  next = fp != 0 ? t - (e.squaredNorm() - d2) / fp : t;
        roots.push_back(next > lo && next < hi ? next : t);
      }
      else if (grazes && m < last && fm >= near0 && fm <= near1 && std::abs(fm) <= std::abs(fPrev))
      {
        const double fNext = f(m + 1);
        if ((fNext < 0) == (fm < 0) && std::abs(fm) < std::abs(fNext))
        {
          grazes->push_back(samples.s[m]); // a local minimum of the miss, no root on either side
        }
      }
      fPrev = fm;
    }
  }
  return roots;
}

// Least squares on the three distance equations (Levenberg–Marquardt: at a near miss there is
// no exact solution and the Jacobian folds); true if it settles near the ranges with every
// distance within `tolerance` (mm; exact solutions to 1e-9 when 0).
bool
PolishTriangle(const FiducialPattern & pattern, const int (&fid)[3], const double (&d)[3], double tolerance, double (&s)[3])
{
  const FiducialCurve * c[3] = { &pattern.Curve(fid[0]), &pattern.Curve(fid[1]), &pattern.Curve(fid[2]) };
  // Equations (0,1), (0,2), (1,2).
  static const int pairs[3][2] = { { 0, 1 }, { 0, 2 }, { 1, 2 } };
  const auto       evaluate = [&](const double (&t)[3], Vector3 & g, Matrix3 * J) {
    Vector3 x[3];
    for (int a = 0; a < 3; ++a)
    {
      x[a] = c[a]->Position(t[a]);
    }
    for (int e = 0; e < 3; ++e)
    {
      const int     a = pairs[e][0], b = pairs[e][1];
      const Vector3 diff = x[a] - x[b];
      const double  n = diff.norm();
      if (!(n > 0))
      {
        return false;
      }
      g(e) = n - d[e];
      if (J)
      {
        J->row(e).setZero();
        (*J)(e, a) = diff.dot(c[a]->Tangent(t[a])) / n;
        (*J)(e, b) = -diff.dot(c[b]->Tangent(t[b])) / n;
      }
    }
    return true;
  };
  Vector3 g;
  Matrix3 J;
  if (!evaluate(s, g, &J))
  {
    return false;
  }
  // The damping starts negligible, so that exact solutions converge as fast as by Newton;
  // on slices nearly perpendicular to parallel fiducials (a line frame's rods) J is nearly
  // singular, yet the solution exists and the slice's other points settle what it leaves loose.
  double lambda = 1e-12;
  for (int it = 0; it < 60; ++it)
  {
    const Matrix3 JtJ = J.transpose() * J;
    const double  scale = std::max(JtJ.trace(), 1e-300);
    Vector3       step = (JtJ + lambda * scale * Matrix3::Identity()).ldlt().solve(-J.transpose() * g);
    if (!step.allFinite())
    {
      return false;
    }
    double trial[3], biggest = 0.0;
    for (int a = 0; a < 3; ++a)
    {
      const double range = c[a]->GetS1() - c[a]->GetS0();
      trial[a] = s[a] + std::clamp(step(a), -0.1 * range, 0.1 * range);
      biggest = std::max(biggest, std::abs(trial[a] - s[a]) / range);
    }
    Vector3 gTrial;
    Matrix3 JTrial;
    if (evaluate(trial, gTrial, &JTrial) && gTrial.squaredNorm() <= g.squaredNorm())
    {
      std::copy(std::begin(trial), std::end(trial), std::begin(s));
      g = gTrial;
      J = JTrial;
      lambda = std::max(lambda / 10, 1e-12);
    }
    else
    {
      lambda *= 10;
    }
    if (biggest <= 1e-15 || lambda > 1e8)
    {
      break;
    }
  }
  for (int a = 0; a < 3; ++a)
  {
    if (!std::isfinite(s[a]) || !c[a]->Contains(s[a], 0.02))
    {
      return false;
    }
  }
  for (int e = 0; e < 3; ++e)
  {
    if (!(std::abs(g(e)) <= std::max(tolerance, 1e-9 * std::max(1.0, d[e]))))
    {
      return false;
    }
  }
  return true;
}

// The roots (and grazes) on fiducial j of the spheres of radius d about fiducial i's sweep
// samples: computed once per triangle side and pair, shared by every third fiducial.
struct SphereRoots
{
  std::vector<std::vector<double>> roots, grazes; // per sweep sample
};

SphereRoots
SweepSpheres(const FiducialPattern & pattern, const std::vector<CurveSamples> & samples, int i, int j, double d, double nearMiss)
{
  SphereRoots out;
  for (int m = 0; m < SamplesPerCurve; m += SweepStride)
  {
    std::vector<double> grazes;
    out.roots.push_back(DistanceRoots(pattern.Curve(j), samples[j], samples[i].x[m], d, nearMiss, nearMiss > 0 ? &grazes : nullptr));
    out.grazes.push_back(std::move(grazes));
  }
  return out;
}

// One step of the sweep: the roots on fiducials j and k and the third distance's errors.
struct SweepPoint
{
  double               s = 0.0;
  std::vector<double>  t, u;
  std::vector<double>  error; // |T| × |U|, row-major
};

std::vector<std::array<double, 3>>
SolveTriangleWithSamples(const FiducialPattern &           pattern,
                         const std::vector<CurveSamples> & samples,
                         int                               i,
                         int                               j,
                         int                               k,
                         double                            dij,
                         double                            dik,
                         double                            djk,
                         double                            nearMiss,
                         const SphereRoots &               onJ,
                         const SphereRoots &               onK)
{
  std::vector<std::array<double, 3>> solutions;
  const int                          fid[3] = { i, j, k };
  const double                       d[3] = { dij, dik, djk };
  const auto                         polish = [&](double s0, double t0, double u0) {
    double s[3] = { s0, t0, u0 };
    if (!PolishTriangle(pattern, fid, d, nearMiss, s))
    {
      return;
    }
    for (const auto & o : solutions)
    {
      if (std::abs(o[0] - s[0]) < 1e-7 && std::abs(o[1] - s[1]) < 1e-7 && std::abs(o[2] - s[2]) < 1e-7)
      {
        return;
      }
    }
    solutions.push_back({ s[0], s[1], s[2] });
  };
  const FiducialCurve &   cj = pattern.Curve(j);
  const FiducialCurve &   ck = pattern.Curve(k);
  std::vector<SweepPoint> sweep;
  for (int m = 0, n = 0; m < SamplesPerCurve; m += SweepStride, ++n)
  {
    SweepPoint cur;
    cur.s = samples[i].s[m];
    cur.t = onJ.roots[n];
    cur.u = onK.roots[n];
    const std::vector<double> & tGrazes = onJ.grazes[n];
    const std::vector<double> & uGrazes = onK.grazes[n];
    // A sphere about x_i(s) that grazes fiducial j or k: polish from it where the third
    // distance is (nearly) right too.
    for (const double t : tGrazes)
    {
      for (const double u : cur.u)
      {
        if (std::abs((cj.Position(t) - ck.Position(u)).norm() - djk) <= nearMiss)
        {
          polish(cur.s, t, u);
        }
      }
    }
    for (const double u : uGrazes)
    {
      for (const double t : cur.t)
      {
        if (std::abs((cj.Position(t) - ck.Position(u)).norm() - djk) <= nearMiss)
        {
          polish(cur.s, t, u);
        }
      }
    }
    std::vector<Vector3> xu;
    for (double u : cur.u)
    {
      xu.push_back(ck.Position(u));
    }
    for (double t : cur.t)
    {
      const Vector3 xt = cj.Position(t);
      for (const Vector3 & x : xu)
      {
        cur.error.push_back((xt - x).norm() - djk);
      }
    }
    sweep.push_back(std::move(cur));
  }
  const auto sameBranches = [&](std::size_t m, std::size_t n) {
    return sweep[m].t.size() == sweep[n].t.size() && sweep[m].u.size() == sweep[n].u.size();
  };
  for (std::size_t m = 1; m < sweep.size(); ++m)
  {
    const SweepPoint & prev = sweep[m - 1];
    const SweepPoint & cur = sweep[m];
    const std::size_t  nu = cur.u.size();
    if (sameBranches(m - 1, m))
    {
      // The same branches on both sides: a sign change brackets a solution; with noisy
      // distances a solution may not exist, and a small local minimum of the error is a near miss.
      for (std::size_t a = 0; a < cur.t.size(); ++a)
      {
        for (std::size_t b = 0; b < nu; ++b)
        {
          const double e0 = prev.error[a * nu + b], e1 = cur.error[a * nu + b];
          if ((e0 < 0) != (e1 < 0))
          {
            const double w = e0 / (e0 - e1);
            polish(prev.s + w * (cur.s - prev.s), prev.t[a] + w * (cur.t[a] - prev.t[a]), prev.u[b] + w * (cur.u[b] - prev.u[b]));
          }
          else if (nearMiss > 0 && m + 1 < sweep.size() && sameBranches(m, m + 1) && std::abs(e1) <= nearMiss)
          {
            const double e2 = sweep[m + 1].error[a * nu + b];
            if ((e1 < 0) == (e2 < 0) && std::abs(e1) <= std::abs(e0) && std::abs(e1) <= std::abs(e2))
            {
              polish(cur.s, cur.t[a], cur.u[b]);
            }
          }
        }
      }
    }
    else
    {
      // A branch appears or vanishes (a tangency): try every near miss on both sides.
      for (const SweepPoint * sp : { &prev, &cur })
      {
        for (std::size_t a = 0; a < sp->t.size(); ++a)
        {
          for (std::size_t b = 0; b < sp->u.size(); ++b)
          {
            if (std::abs(sp->error[a * sp->u.size() + b]) < FoldGate)
            {
              polish(sp->s, sp->t[a], sp->u[b]);
            }
          }
        }
      }
    }
  }
  return solutions;
}

// One-to-one nearest matching of points to predictions within per-prediction gates.
struct Match
{
  int    point;
  int    prediction;
  double distance;
};

std::vector<Match>
MatchPoints(const SliceObservation &      slice,
            const std::vector<Crossing> & predicted,
            const std::vector<double> &   gates)
{
  std::vector<Match> candidates;
  for (std::size_t p = 0; p < slice.points.size(); ++p)
  {
    const Vector2 y = slice.plane.ToPlane(slice.points[p].position);
    const int     label = slice.points[p].label;
    for (std::size_t c = 0; c < predicted.size(); ++c)
    {
      if (label >= 0 && label != predicted[c].fiducial)
      {
        continue;
      }
      const double dist = (slice.plane.ToPlane(predicted[c].imagePoint) - y).norm();
      if (dist <= gates[c])
      {
        candidates.push_back({ static_cast<int>(p), static_cast<int>(c), dist });
      }
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Match & a, const Match & b) { return a.distance < b.distance; });
  std::vector<bool>  pointTaken(slice.points.size(), false), predictionTaken(predicted.size(), false);
  std::vector<Match> out;
  for (const Match & m : candidates)
  {
    if (!pointTaken[m.point] && !predictionTaken[m.prediction])
    {
      pointTaken[m.point] = predictionTaken[m.prediction] = true;
      out.push_back(m);
    }
  }
  return out;
}

// How far crossings continue past the fiducials' ends: as far as the pose's uncertainty can
// move an end (3 standard deviations under `covariance`) and the noise a point (6σ), at most
// two tube diameters (the ML pose of a noisy single slice can put a crossing 3.4 mm past an
// end of a 3 mm tube); not at all when neither is known, lest a stray point near an end be
// taken for a crossing and then inflate the σ that admits it.
double
EndMargin(const FiducialPattern & pattern, const Matrix6 * covariance, double sigma)
{
  double margin = 6 * sigma;
  for (std::size_t i = 0; covariance && i < pattern.size(); ++i)
  {
    const FiducialCurve & c = pattern.Curve(i);
    for (double end : { c.GetS0(), c.GetS1() })
    {
      margin = std::max(margin, 3 * TargetErrorRMS(*covariance, c.Position(end)));
    }
  }
  return std::min(margin, 2 * pattern.GetTubeDiameter());
}

// Per predicted crossing, `gate` widened to 3 standard deviations of the crossing's distance
// to its point (the pose `covariance` and the point's noise σ), at most `widest`.
std::vector<double>
WidenedGates(const FiducialPattern &       pattern,
             const RigidTransform &        deviceFromImage,
             const ImagePlane &            plane,
             const std::vector<Crossing> & predicted,
             const Matrix6 *               covariance,
             double                        sigma,
             double                        gate,
             double                        widest)
{
  std::vector<double> gates(predicted.size(), gate);
  for (std::size_t c = 0; covariance && c < predicted.size(); ++c)
  {
    const CrossingFit f =
      EvaluateCrossing(pattern.Curve(predicted[c].fiducial), deviceFromImage, plane, predicted[c].imagePoint, predicted[c].parameter);
    if (f.valid)
    {
      const double var = (f.jacobian * *covariance * f.jacobian.transpose()).trace() + 2 * sigma * sigma;
      gates[c] = std::max(gate, std::min(3 * std::sqrt(var), widest));
    }
  }
  return gates;
}

// Triangles of the slice's points, largest first: the best conditioned, and with stray
// points inside a frame the outermost points are the likeliest fiducials.
std::vector<std::tuple<double, int, int, int>>
TrianglesLargestFirst(const std::vector<Vector3> & y)
{
  std::vector<std::tuple<double, int, int, int>> triangles;
  const int                                      n = static_cast<int>(y.size());
  for (int a = 0; a < n; ++a)
  {
    for (int b = a + 1; b < n; ++b)
    {
      for (int c = b + 1; c < n; ++c)
      {
        const double area = 0.5 * (y[b] - y[a]).cross(y[c] - y[a]).norm();
        if (area > 1e-6)
        {
          triangles.emplace_back(area, a, b, c);
        }
      }
    }
  }
  std::sort(triangles.begin(), triangles.end(), [](const auto & x, const auto & z) { return std::get<0>(x) > std::get<0>(z); });
  return triangles;
}

// A pose verified on one slice: its points matched one to one to its predicted crossings
// within `g`, the ends continued by the pose's `covariance` and `sigma` (EndMargin) — for a
// bare triangle's pose (neither known) by half a tube: noise can move a fitted plane past an
// end. MSAC cost with the cap (gate / 2)².
PoseHypothesis
VerifyOnSlice(const FiducialPattern &  pattern,
              const SliceObservation & slice,
              const RigidTransform &   deviceFromImage,
              double                   g,
              double                   gate,
              const Matrix6 *          covariance,
              double                   sigma)
{
  const double margin = covariance || sigma > 0 ? EndMargin(pattern, covariance, sigma) : 0.5 * pattern.GetTubeDiameter();
  const std::vector<Crossing> predicted = PredictCrossings(pattern, deviceFromImage, slice.plane, margin);
  PoseHypothesis              h;
  h.deviceFromImage = deviceFromImage;
  h.predicted = static_cast<int>(predicted.size());
  const double cap = 0.25 * gate * gate;
  h.cost = cap * static_cast<double>(slice.points.size());
  for (const Match & m : MatchPoints(slice, predicted, std::vector<double>(predicted.size(), g)))
  {
    ++h.inliers;
    h.sumSquares += m.distance * m.distance;
    h.cost += std::min(m.distance * m.distance, cap) - cap;
    LabelledPoint lp;
    lp.point = m.point;
    lp.fiducial = predicted[m.prediction].fiducial;
    lp.s = predicted[m.prediction].parameter;
    h.labels.push_back(lp);
  }
  std::sort(h.labels.begin(), h.labels.end(), [](const LabelledPoint & p, const LabelledPoint & q) { return p.point < q.point; });
  return h;
}

// The hypothesis of a triangle's exact fit: verified within `passGate`; if it matches ≥ 4
// points, refined on the slice (the exact fit carries the noise of three points to the
// others) and verified again within `gate`, its ends continued as the explanation's will be,
// by its own covariance — so that hypotheses compete at their best.
PoseHypothesis
HypothesisFromTriangle(const FiducialPattern &  pattern,
                       const SliceObservation & slice,
                       const RigidTransform &   triangleFit,
                       double                   passGate,
                       double                   gate,
                       double                   sigma)
{
  PoseHypothesis h = VerifyOnSlice(pattern, slice, triangleFit, passGate, gate, nullptr, sigma);
  if (h.inliers < 4)
  {
    return h;
  }
  RefinementOptions          ro;
  std::vector<LabelledPoint> labels = h.labels;
  ro.maxIterations = 30;
  const RefinementResult r = RefinePose(pattern, { slice }, triangleFit, labels, ro);
  if (!r.valid)
  {
    return h;
  }
  const int    dof = 2 * static_cast<int>(labels.size()) - 6;
  const double sigmaFit = sigma > 0 ? sigma : dof > 0 ? std::sqrt(r.sumSquares / dof) : 0.0;
  Matrix6      covariance;
  const bool   known = sigmaFit > 0 && CovarianceFromInformation(r.information, sigmaFit, covariance);
  return VerifyOnSlice(pattern, slice, r.deviceFromImage, gate, gate, known ? &covariance : nullptr, sigmaFit);
}
} // namespace

std::vector<std::array<double, 3>>
SolveDistanceTriangle(const FiducialPattern & pattern, int i, int j, int k, double dij, double dik, double djk, double nearMiss)
{
  const std::vector<CurveSamples> samples = SampleCurves(pattern);
  return SolveTriangleWithSamples(pattern, samples, i, j, k, dij, dik, djk, nearMiss, SweepSpheres(pattern, samples, i, j, dij, nearMiss),
                                  SweepSpheres(pattern, samples, i, k, dik, nearMiss));
}

bool
PointsCollinear(const SliceObservation & slice)
{
  const std::size_t n = slice.points.size();
  if (n < 3)
  {
    return true;
  }
  Vector2 mean = Vector2::Zero();
  for (const ObservedPoint & p : slice.points)
  {
    mean += slice.plane.ToPlane(p.position) / static_cast<double>(n);
  }
  Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
  for (const ObservedPoint & p : slice.points)
  {
    const Vector2 d = slice.plane.ToPlane(p.position) - mean;
    scatter += d * d.transpose();
  }
  const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(scatter).eigenvalues();
  return !(ev(0) > 1e-12 * ev(1));
}

std::vector<PoseHypothesis>
SearchSlice(const FiducialPattern & pattern, const SliceObservation & slice, double searchGate, double gate, const SearchStop & stop)
{
  std::vector<PoseHypothesis> hypotheses;
  const int                   n = static_cast<int>(slice.points.size());
  const int                   nf = static_cast<int>(pattern.size());
  if (n < 3)
  {
    return hypotheses;
  }
  const std::vector<CurveSamples> samples = SampleCurves(pattern);
  std::vector<Vector3>            y(n);
  for (int p = 0; p < n; ++p)
  {
    y[p] = slice.points[p].position;
  }
  const auto triangles = TrianglesLargestFirst(y);

  // Noise moves each side of a triangle by ~√2σ, enough that no points of the curves are
  // exactly that far apart: accept triangles the curves miss by 3 such deviations (half a
  // tube when σ is unknown).
  const double nearMiss = stop.sigma > 0 ? 3 * std::sqrt(2.0) * stop.sigma : 0.5 * pattern.GetTubeDiameter();
  const auto allowed = [&](int point, int fiducial) {
    return slice.points[point].label < 0 || slice.points[point].label == fiducial;
  };
  // Complete explanations by their labels, with the triangles that produced them.
  struct Complete
  {
    std::vector<std::pair<int, int>> signature;
    std::set<int>                    triangles;
    double                           sumSquares;
  };
  std::vector<Complete> complete;
  // A triangle's exact fit carries the noise of three points to the others, a lot in a single
  // slice: if no hypothesis explains the slice within the search gate, or only loosely (rms
  // over a quarter of the gate: stray points or a wrong pose filling in), search again wider.
  const auto fitsWell = [&](const Complete & x) {
    const double rms2 = x.sumSquares / std::max<std::size_t>(1, x.signature.size());
    return rms2 <= std::max(std::pow(0.25 * gate, 2), 4 * stop.sigma * stop.sigma);
  };
  for (const double passGate : { searchGate, 2 * searchGate })
  {
    if (std::any_of(complete.begin(), complete.end(), fitsWell))
    {
      break;
    }
    for (int triangle = 0; triangle < static_cast<int>(triangles.size()); ++triangle)
    {
      const auto [area, a, b, c] = triangles[triangle];
      const double dab = (y[a] - y[b]).norm(), dac = (y[a] - y[c]).norm(), dbc = (y[b] - y[c]).norm();
      // The spheres of radius dab and dac about each fiducial's samples, met on each other one.
      std::vector<std::optional<SphereRoots>> spheres(2 * nf * nf);
      const auto sphere = [&](int side, int from, int to) -> const SphereRoots & {
        std::optional<SphereRoots> & x = spheres[(side * nf + from) * nf + to];
        if (!x)
        {
          x = SweepSpheres(pattern, samples, from, to, side == 0 ? dab : dac, nearMiss);
        }
        return *x;
      };
      for (int i = 0; i < nf; ++i)
      {
        for (int j = 0; j < nf; ++j)
        {
          for (int k = 0; k < nf; ++k)
          {
            if (i == j || i == k || j == k || !allowed(a, i) || !allowed(b, j) || !allowed(c, k))
            {
              continue;
            }
            for (const auto & s : SolveTriangleWithSamples(pattern, samples, i, j, k, dab, dac, dbc, nearMiss, sphere(0, i, j), sphere(1, i, k)))
            {
              const std::vector<Vector3> x{ pattern.Curve(i).Position(s[0]), pattern.Curve(j).Position(s[1]),
                                            pattern.Curve(k).Position(s[2]) };
              const std::optional<RigidTransform> T = AbsoluteOrientation({ y[a], y[b], y[c] }, x);
              if (!T)
              {
                continue;
              }
              const PoseHypothesis h = HypothesisFromTriangle(pattern, slice, *T, passGate, gate, stop.sigma);
              // Complete: a pose that explains all it predicts, and as many points as it can.
              if (h.inliers >= 4 && h.inliers == h.predicted && h.inliers >= std::min(n, nf))
              {
                std::vector<std::pair<int, int>> signature;
                for (const LabelledPoint & lp : h.labels)
                {
                  signature.emplace_back(lp.point, lp.fiducial);
                }
                std::sort(signature.begin(), signature.end());
                auto found = std::find_if(complete.begin(), complete.end(), [&](const auto & x) { return x.signature == signature; });
                if (found == complete.end())
                {
                  complete.push_back({ signature, std::set<int>{ triangle }, h.sumSquares });
                }
                else
                {
                  found->triangles.insert(triangle);
                  found->sumSquares = std::min(found->sumSquares, h.sumSquares);
                }
              }
              hypotheses.push_back(h);
            }
          }
        }
      }
      const auto best = std::min_element(complete.begin(), complete.end(),
                                         [](const Complete & x, const Complete & z) { return x.sumSquares < z.sumSquares; });
      if (best == complete.end())
      {
        continue;
      }
      // A complete fit within the noise (σ given: a generous χ² bound; unknown: 5% of a tube
      // diameter per point) cannot be bettered. Stray points can fit a wrong pose to within the
      // gate, so short of that the search goes on — unless told to be quick, when two
      // triangles producing the same best explanation are enough (the caller checks it on the
      // other slices).
      const int    m = 2 * static_cast<int>(best->signature.size());
      const double chi2 = stop.sigma > 0 ? stop.sigma * stop.sigma * (m - 6 + 6 * std::sqrt(2.0 * std::max(1, m - 6)))
                                         : std::pow(0.05 * pattern.GetTubeDiameter(), 2) * m / 2;
      if (best->triangles.size() >= 2 && (best->sumSquares <= chi2 || stop.quick))
      {
        break;
      }
    }
  }
  std::stable_sort(hypotheses.begin(), hypotheses.end(), [](const PoseHypothesis & p, const PoseHypothesis & q) {
    return p.cost < q.cost;
  });
  std::vector<PoseHypothesis> unique;
  for (const PoseHypothesis & h : hypotheses)
  {
    const bool seen = std::any_of(unique.begin(), unique.end(), [&](const PoseHypothesis & u) {
      return (u.deviceFromImage.R - h.deviceFromImage.R).norm() < 1e-6 && (u.deviceFromImage.b - h.deviceFromImage.b).norm() < 1e-4;
    });
    if (!seen)
    {
      unique.push_back(h);
    }
  }
  return unique;
}

std::vector<LabelledPoint>
AssignLabels(const FiducialPattern &              pattern,
             const std::vector<SliceObservation> & slices,
             const RigidTransform &               deviceFromImage,
             double                               gate,
             const Matrix6 *                      covariance,
             double                               sigma)
{
  const double               margin = EndMargin(pattern, covariance, sigma);
  std::vector<LabelledPoint> out;
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    const SliceObservation & slice = slices[k];
    if (slice.points.empty())
    {
      continue;
    }
    const std::vector<Crossing> predicted = PredictCrossings(pattern, deviceFromImage, slice.plane, margin);
    const std::vector<double>   gates = WidenedGates(pattern, deviceFromImage, slice.plane, predicted, covariance, sigma, gate, 4 * gate);
    std::vector<Match> matches = MatchPoints(slice, predicted, gates);
    std::sort(matches.begin(), matches.end(), [](const Match & a, const Match & b) { return a.point < b.point; });
    for (const Match & m : matches)
    {
      LabelledPoint lp;
      lp.slice = static_cast<int>(k);
      lp.point = m.point;
      lp.fiducial = predicted[m.prediction].fiducial;
      lp.s = predicted[m.prediction].parameter;
      out.push_back(lp);
    }
  }
  return out;
}

} // namespace cfr
