/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrDistanceTriangle.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace cfr
{
namespace
{
constexpr int    SamplesPerCurve = 128; // ~0.6 mm apart on the paper's fiducials
constexpr int    SweepStride = 2;       // the sweep uses every other sample
constexpr double FoldGate = 5.0;        // mm: Newton starts near a tangency of the sweep

constexpr int BlockSegments = 16; // the root scan skips blocks of segments by their bounding spheres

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
  const double inner = std::max(0.0, d - nearMiss), near0 = inner * inner - d2,
               near1 = (d + nearMiss) * (d + nearMiss) - d2;
  const auto f = [&](int m) { return (samples.x[m] - p).squaredNorm() - d2; };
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
        Vector3      xt, tangent;
        curve.PositionAndTangent(t, xt, tangent); // one sine and cosine for both
        const Vector3 e = xt - p;
        const double  fp = 2 * e.dot(tangent);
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

// The three distance equations ‖x_a − x_b‖ − d_e = 0 of a triangle, e = (0,1), (0,2), (1,2).
struct TriangleEquations
{
  const FiducialCurve * c[3];
  const double (&d)[3];

  // g and, given J, its Jacobian at t; false where two points coincide (no direction).
  bool
  Evaluate(const double (&t)[3], Vector3 & g, Matrix3 * J) const
  {
    static const int pairs[3][2] = { { 0, 1 }, { 0, 2 }, { 1, 2 } };
    // Each curve's point and tangent from one sine and cosine (the values of Position and Tangent).
    Vector3 x[3], tangent[3];
    for (int a = 0; a < 3; ++a)
    {
      if (J)
      {
        c[a]->PositionAndTangent(t[a], x[a], tangent[a]);
      }
      else
      {
        x[a] = c[a]->Position(t[a]);
      }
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
        (*J)(e, a) = diff.dot(tangent[a]) / n;
        (*J)(e, b) = -diff.dot(tangent[b]) / n;
      }
    }
    return true;
  }
};

// Levenberg–Marquardt from s (with g and J there), each step clamped to a tenth of the ranges;
// false if a step is not finite.
bool
DampedLeastSquares(const TriangleEquations & equations, double (&s)[3], Vector3 & g, Matrix3 & J)
{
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
      const double range = equations.c[a]->GetS1() - equations.c[a]->GetS0();
      trial[a] = s[a] + std::clamp(step(a), -0.1 * range, 0.1 * range);
      biggest = std::max(biggest, std::abs(trial[a] - s[a]) / range);
    }
    Vector3 gTrial;
    Matrix3 JTrial;
    if (equations.Evaluate(trial, gTrial, &JTrial) && gTrial.squaredNorm() <= g.squaredNorm())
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
  return true;
}

// The polished triangle is kept if it lies on the fiducials (2% slack at the ends) and meets
// every distance within `tolerance` (mm; exact solutions to 1e-9 when 0).
bool
SettledOnTheFiducials(const TriangleEquations & equations, const double (&s)[3], const Vector3 & g, double tolerance)
{
  for (int a = 0; a < 3; ++a)
  {
    if (!std::isfinite(s[a]) || !equations.c[a]->Contains(s[a], 0.02))
    {
      return false;
    }
  }
  for (int e = 0; e < 3; ++e)
  {
    if (!(std::abs(g(e)) <= std::max(tolerance, 1e-9 * std::max(1.0, equations.d[e]))))
    {
      return false;
    }
  }
  return true;
}

// Least squares on the three distance equations (Levenberg–Marquardt: at a near miss there is
// no exact solution and the Jacobian folds); true if it settles near the ranges with every
// distance within `tolerance` (mm; exact solutions to 1e-9 when 0).
bool
PolishTriangle(const FiducialPattern & pattern, const int (&fid)[3], const double (&d)[3], double tolerance,
               double (&s)[3])
{
  const TriangleEquations equations{ { &pattern.Curve(fid[0]), &pattern.Curve(fid[1]), &pattern.Curve(fid[2]) }, d };
  Vector3                 g;
  Matrix3                 J;
  if (!equations.Evaluate(s, g, &J) || !DampedLeastSquares(equations, s, g, J))
  {
    return false;
  }
  return SettledOnTheFiducials(equations, s, g, tolerance);
}

// The roots (and grazes) on fiducial j of the spheres of radius d about fiducial i's sweep
// samples: computed once per triangle side and pair, shared by every third fiducial.
struct SphereRoots
{
  std::vector<std::vector<double>> roots, grazes; // per sweep sample
};

SphereRoots
SweepSpheres(const FiducialPattern & pattern, const std::vector<CurveSamples> & samples, int i, int j, double d,
             double nearMiss)
{
  SphereRoots out;
  for (int m = 0; m < SamplesPerCurve; m += SweepStride)
  {
    std::vector<double> grazes;
    out.roots.push_back(
      DistanceRoots(pattern.Curve(j), samples[j], samples[i].x[m], d, nearMiss, nearMiss > 0 ? &grazes : nullptr));
    out.grazes.push_back(std::move(grazes));
  }
  return out;
}

// One step of the sweep: the roots on fiducials j and k and the third distance's errors.
struct SweepPoint
{
  double              s = 0.0;
  std::vector<double> t, u;
  std::vector<double> error; // |T| × |U|, row-major
};

// The triangle's solutions: each polished from a start of the sweep and kept once.
struct TrianglePolisher
{
  const FiducialPattern &            pattern;
  int                                fid[3];
  double                             d[3];
  double                             nearMiss;
  std::vector<std::array<double, 3>> solutions;

  void
  Polish(double s0, double t0, double u0)
  {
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
  }
};

// A sphere about x_i(s) that grazes fiducial j or k: polish from it where the third distance is
// (nearly) right too.
void
PolishGrazes(const FiducialCurve & cj, const FiducialCurve & ck, const SweepPoint & cur,
             const std::vector<double> & tGrazes, const std::vector<double> & uGrazes, TrianglePolisher & polisher)
{
  const double djk = polisher.d[2], nearMiss = polisher.nearMiss;
  for (const double t : tGrazes)
  {
    for (const double u : cur.u)
    {
      if (std::abs((cj.Position(t) - ck.Position(u)).norm() - djk) <= nearMiss)
      {
        polisher.Polish(cur.s, t, u);
      }
    }
  }
  for (const double u : uGrazes)
  {
    for (const double t : cur.t)
    {
      if (std::abs((cj.Position(t) - ck.Position(u)).norm() - djk) <= nearMiss)
      {
        polisher.Polish(cur.s, t, u);
      }
    }
  }
}

// The third distance's error ‖x_j(t) − x_k(u)‖ − d_jk for every pair of roots (t, u).
void
ThirdDistanceErrors(const FiducialCurve & cj, const FiducialCurve & ck, double djk, SweepPoint & cur)
{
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
}

// The sweep along fiducial i's samples: the spheres' roots on j and k at each, and the third
// distance's errors between them (polishing from grazes on the way).
std::vector<SweepPoint>
SweepTriangle(const std::vector<CurveSamples> & samples, const SphereRoots & onJ, const SphereRoots & onK,
              TrianglePolisher & polisher)
{
  const FiducialCurve &   cj = polisher.pattern.Curve(polisher.fid[1]);
  const FiducialCurve &   ck = polisher.pattern.Curve(polisher.fid[2]);
  std::vector<SweepPoint> sweep;
  for (int m = 0, n = 0; m < SamplesPerCurve; m += SweepStride, ++n)
  {
    SweepPoint cur;
    cur.s = samples[polisher.fid[0]].s[m];
    cur.t = onJ.roots[n];
    cur.u = onK.roots[n];
    PolishGrazes(cj, ck, cur, onJ.grazes[n], onK.grazes[n], polisher);
    ThirdDistanceErrors(cj, ck, polisher.d[2], cur);
    sweep.push_back(std::move(cur));
  }
  return sweep;
}

bool
SameBranches(const SweepPoint & a, const SweepPoint & b)
{
  return a.t.size() == b.t.size() && a.u.size() == b.u.size();
}

// The same branches on both sides of sweep step m: a sign change brackets a solution; with noisy
// distances a solution may not exist, and a small local minimum of the error is a near miss.
void
PolishAlongBranches(const std::vector<SweepPoint> & sweep, std::size_t m, TrianglePolisher & polisher)
{
  const SweepPoint & prev = sweep[m - 1];
  const SweepPoint & cur = sweep[m];
  const std::size_t  nu = cur.u.size();
  for (std::size_t a = 0; a < cur.t.size(); ++a)
  {
    for (std::size_t b = 0; b < nu; ++b)
    {
      const double e0 = prev.error[a * nu + b], e1 = cur.error[a * nu + b];
      if ((e0 < 0) != (e1 < 0))
      {
        const double w = e0 / (e0 - e1);
        polisher.Polish(prev.s + w * (cur.s - prev.s),
                        prev.t[a] + w * (cur.t[a] - prev.t[a]),
                        prev.u[b] + w * (cur.u[b] - prev.u[b]));
      }
      else if (polisher.nearMiss > 0 && m + 1 < sweep.size() && SameBranches(cur, sweep[m + 1]) &&
               std::abs(e1) <= polisher.nearMiss)
      {
        const double e2 = sweep[m + 1].error[a * nu + b];
        if ((e1 < 0) == (e2 < 0) && std::abs(e1) <= std::abs(e0) && std::abs(e1) <= std::abs(e2))
        {
          polisher.Polish(cur.s, cur.t[a], cur.u[b]);
        }
      }
    }
  }
}

// A branch appears or vanishes between two sweep steps (a tangency): try every near miss on
// both sides.
void
PolishAtFold(const SweepPoint & prev, const SweepPoint & cur, TrianglePolisher & polisher)
{
  for (const SweepPoint * sp : { &prev, &cur })
  {
    for (std::size_t a = 0; a < sp->t.size(); ++a)
    {
      for (std::size_t b = 0; b < sp->u.size(); ++b)
      {
        if (std::abs(sp->error[a * sp->u.size() + b]) < FoldGate)
        {
          polisher.Polish(sp->s, sp->t[a], sp->u[b]);
        }
      }
    }
  }
}

std::vector<std::array<double, 3>>
SolveTriangleWithSamples(const FiducialPattern & pattern, const std::vector<CurveSamples> & samples, int i, int j,
                         int k, double dij, double dik, double djk, double nearMiss, const SphereRoots & onJ,
                         const SphereRoots & onK)
{
  TrianglePolisher              polisher{ pattern, { i, j, k }, { dij, dik, djk }, nearMiss, {} };
  const std::vector<SweepPoint> sweep = SweepTriangle(samples, onJ, onK, polisher);
  for (std::size_t m = 1; m < sweep.size(); ++m)
  {
    if (SameBranches(sweep[m - 1], sweep[m]))
    {
      PolishAlongBranches(sweep, m, polisher);
    }
    else
    {
      PolishAtFold(sweep[m - 1], sweep[m], polisher);
    }
  }
  return std::move(polisher.solutions);
}
} // namespace

struct DistanceTriangleSolver::Impl
{
  const FiducialPattern &                    pattern;
  std::vector<CurveSamples>                  samples;
  std::vector<double>                        nearest, farthest; // per pair (i, j): bounds of |x_i − x_j|
  double                                     d[3] = { 0, 0, 0 };
  double                                     nearMiss = 0.0;
  std::unordered_map<long long, SphereRoots> spheres; // per (side, from, to), for the current triangle

  const SphereRoots &
  Sphere(int side, int from, int to)
  {
    const int       m = static_cast<int>(pattern.size());
    const long long key = (static_cast<long long>(side) * m + from) * m + to;
    auto            found = spheres.find(key);
    if (found == spheres.end())
    {
      found = spheres.emplace(key, SweepSpheres(pattern, samples, from, to, d[side], nearMiss)).first;
    }
    return found->second;
  }
};

DistanceTriangleSolver::DistanceTriangleSolver(const FiducialPattern & pattern)
  : m_Impl(new Impl{ pattern, SampleCurves(pattern), {}, {} })
{
  // Bounds of the distance between two fiducials from their sample blocks' bounding spheres.
  const std::size_t m = pattern.size();
  m_Impl->nearest.assign(m * m, 0.0);
  m_Impl->farthest.assign(m * m, 0.0);
  for (std::size_t i = 0; i < m; ++i)
  {
    for (std::size_t j = 0; j < m; ++j)
    {
      const CurveSamples & a = m_Impl->samples[i];
      const CurveSamples & b = m_Impl->samples[j];
      double               lo = std::numeric_limits<double>::infinity(), hi = 0.0;
      for (std::size_t p = 0; p < a.blockCentre.size(); ++p)
      {
        for (std::size_t q = 0; q < b.blockCentre.size(); ++q)
        {
          const double c = (a.blockCentre[p] - b.blockCentre[q]).norm(), r = a.blockRadius[p] + b.blockRadius[q];
          lo = std::min(lo, std::max(0.0, c - r));
          hi = std::max(hi, c + r);
        }
      }
      m_Impl->nearest[i * m + j] = i == j ? 0.0 : lo;
      m_Impl->farthest[i * m + j] = hi;
    }
  }
}

DistanceTriangleSolver::~DistanceTriangleSolver() = default;

void
DistanceTriangleSolver::SetTriangle(double dab, double dac, double dbc, double nearMiss)
{
  m_Impl->d[0] = dab;
  m_Impl->d[1] = dac;
  m_Impl->d[2] = dbc;
  m_Impl->nearMiss = nearMiss;
  m_Impl->spheres.clear();
}

bool
DistanceTriangleSolver::CanHoldSide(int side, int f, int g) const
{
  const std::size_t pair = static_cast<std::size_t>(f) * m_Impl->pattern.size() + static_cast<std::size_t>(g);
  const double      d = m_Impl->d[side];
  return d >= m_Impl->nearest[pair] - m_Impl->nearMiss && d <= m_Impl->farthest[pair] + m_Impl->nearMiss;
}

bool
DistanceTriangleSolver::CanHold(int i, int j, int k) const
{
  return CanHoldSide(0, i, j) && CanHoldSide(1, i, k) && CanHoldSide(2, j, k);
}

std::vector<std::array<double, 3>>
DistanceTriangleSolver::Solve(int i, int j, int k)
{
  return SolveTriangleWithSamples(m_Impl->pattern,
                                  m_Impl->samples,
                                  i,
                                  j,
                                  k,
                                  m_Impl->d[0],
                                  m_Impl->d[1],
                                  m_Impl->d[2],
                                  m_Impl->nearMiss,
                                  m_Impl->Sphere(0, i, j),
                                  m_Impl->Sphere(1, i, k));
}

std::vector<std::array<double, 3>>
SolveDistanceTriangle(const FiducialPattern & pattern, int i, int j, int k, double dij, double dik, double djk,
                      double nearMiss)
{
  DistanceTriangleSolver solver(pattern);
  solver.SetTriangle(dij, dik, djk, nearMiss);
  return solver.Solve(i, j, k);
}

} // namespace cfr
