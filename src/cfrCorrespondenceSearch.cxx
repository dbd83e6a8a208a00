/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrCorrespondenceSearch.h"

#include "cfrAbsoluteOrientation.h"
#include "cfrCramerRao.h"
#include "cfrDistanceTriangle.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <optional>
#include <set>
#include <tuple>

namespace cfr
{
namespace
{
constexpr int       FirstRound = 12;     // triangles among the first 12 points, then 24, 48, …
constexpr long long CheapTriangle = 512; // triples a triangle may be tried against before cost orders it

// One-to-one nearest matching of points to predictions within per-prediction gates.
struct Match
{
  int    point;
  int    prediction;
  double distance;
};

std::vector<Match>
MatchPoints(const SliceObservation & slice, const std::vector<Crossing> & predicted, const std::vector<double> & gates)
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
  std::sort(
    candidates.begin(), candidates.end(), [](const Match & a, const Match & b) { return a.distance < b.distance; });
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

// Per predicted crossing, `gate` widened to 3 standard deviations of the crossing's distance
// to its point (the pose `covariance` and the point's noise σ), at most `widest`.
std::vector<double>
WidenedGates(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const ImagePlane & plane,
             const std::vector<Crossing> & predicted, const Matrix6 * covariance, double sigma, double gate,
             double widest)
{
  std::vector<double> gates(predicted.size(), gate);
  for (std::size_t c = 0; covariance && c < predicted.size(); ++c)
  {
    const CrossingFit f = EvaluateCrossing(
      pattern.Curve(predicted[c].fiducial), deviceFromImage, plane, predicted[c].imagePoint, predicted[c].parameter);
    if (f.valid)
    {
      const double var = (f.jacobian * *covariance * f.jacobian.transpose()).trace() + 2 * sigma * sigma;
      gates[c] = std::max(gate, std::min(3 * std::sqrt(var), widest));
    }
  }
  return gates;
}

// A pose verified on the slices: their points matched one to one to the predicted crossings
// within `g`, the ends continued by the pose's `covariance` and `sigma` (EndMargin) — for a bare
// triangle's pose (neither known) by half a tube: noise can move a fitted plane past an end.
// MSAC cost with the cap (gate / 2)².
// `only` (may be null) restricts the verification to those slices.
PoseHypothesis
VerifyOnSlices(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
               const RigidTransform & deviceFromImage, double g, double gate, const Matrix6 * covariance, double sigma,
               const std::vector<int> * only = nullptr)
{
  const double margin =
    covariance || sigma > 0 ? EndMargin(pattern, covariance, sigma) : 0.5 * pattern.GetTubeDiameter();
  const double   cap = 0.25 * gate * gate;
  PoseHypothesis h;
  h.deviceFromImage = deviceFromImage;
  for (std::size_t i = 0; i < (only ? only->size() : slices.size()); ++i)
  {
    const std::size_t        k = only ? static_cast<std::size_t>((*only)[i]) : i;
    const SliceObservation & slice = slices[k];
    std::vector<Crossing>    predicted = PredictCrossings(pattern, deviceFromImage, slice.plane, margin);
    // Crossings outside the imaged field cannot show: they neither count nor match.
    predicted.erase(
      std::remove_if(predicted.begin(),
                     predicted.end(),
                     [&](const Crossing & c) { return !slice.InField(slice.plane.ToPlane(c.imagePoint)); }),
      predicted.end());
    h.predicted += static_cast<int>(predicted.size());
    h.cost += cap * static_cast<double>(slice.points.size());
    std::vector<Match> matches = MatchPoints(slice, predicted, std::vector<double>(predicted.size(), g));
    std::sort(matches.begin(), matches.end(), [](const Match & a, const Match & b) { return a.point < b.point; });
    for (const Match & m : matches)
    {
      ++h.inliers;
      h.sumSquares += m.distance * m.distance;
      h.cost += std::min(m.distance * m.distance, cap) - cap;
      LabelledPoint lp;
      lp.slice = static_cast<int>(k);
      lp.point = m.point;
      lp.fiducial = predicted[m.prediction].fiducial;
      lp.s = predicted[m.prediction].parameter;
      h.labels.push_back(lp);
    }
  }
  return h;
}

// The hypothesis of a triangle's exact fit: verified within `passGate`; if it matches ≥ 4
// points, refined on them (the exact fit carries the noise of three points to the others) and
// verified again within `gate`, its ends continued as the explanation's will be, by its own
// covariance — so that hypotheses compete at their best.
// With `local` (may be null), a first look on those slices only, within `gate`: a pose that
// matches fewer than 4 points there, or fewer than half the crossings it predicts there, goes no
// further (most do not, and a volume has hundreds of slices), nor one that then finds fewer than
// half its crossings in all slices — unless it matches every point (`localPoints` there,
// `points` in all): a frame half outside an unbounded field predicts crossings nobody imaged,
// and when its true pose was cut here a wrong one that left a third of the points out was all
// that remained (converged 116 mm off).
PoseHypothesis
HypothesisFromTriangle(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                       const RigidTransform & triangleFit, double passGate, double gate, double sigma,
                       const std::vector<int> * local, int localPoints, int points)
{
  if (local)
  {
    const PoseHypothesis first = VerifyOnSlices(pattern, slices, triangleFit, gate, gate, nullptr, sigma, local);
    if (first.inliers < 4 || (2 * first.inliers < first.predicted && first.inliers < localPoints))
    {
      return PoseHypothesis();
    }
  }
  PoseHypothesis h = VerifyOnSlices(pattern, slices, triangleFit, passGate, gate, nullptr, sigma);
  if (h.inliers < 4 || (local && 2 * h.inliers < h.predicted && h.inliers < points))
  {
    return h;
  }
  RefinementOptions          ro;
  std::vector<LabelledPoint> labels = h.labels;
  ro.maxIterations = 30;
  const RefinementResult r = RefinePose(pattern, slices, triangleFit, labels, ro);
  if (!r.valid)
  {
    return h;
  }
  const int    dof = 2 * static_cast<int>(labels.size()) - 6;
  const double sigmaFit = sigma > 0 ? sigma : dof > 0 ? std::sqrt(r.sumSquares / dof) : 0.0;
  Matrix6      covariance;
  const bool   known = sigmaFit > 0 && CovarianceFromInformation(r.information, sigmaFit, covariance);
  return VerifyOnSlices(pattern, slices, r.deviceFromImage, gate, gate, known ? &covariance : nullptr, sigmaFit);
}

// The corners a triangle search may use: points of the slices, likeliest first.
struct Corners
{
  std::vector<PointRef> refs;
  std::vector<Vector3>  y;
  std::vector<int>      track; // -1: none
  std::vector<int>      label; // a given label, or -1
};

struct Triangle
{
  double area;
  int    a, b, c; // indices into the corners
};

// The triangles that the corners [begin, end) bring in among the corners [0, end), largest
// first: the best conditioned, and with stray points inside a frame the outermost points are
// the likeliest fiducials.
std::vector<Triangle>
TriangleRound(const Corners & corners, int begin, int end)
{
  std::vector<Triangle> triangles;
  for (int c = begin; c < end; ++c)
  {
    for (int a = 0; a < c; ++a)
    {
      for (int b = a + 1; b < c; ++b)
      {
        const double area = 0.5 * (corners.y[b] - corners.y[a]).cross(corners.y[c] - corners.y[a]).norm();
        if (area > 1e-6)
        {
          triangles.push_back({ area, a, b, c });
        }
      }
    }
  }
  std::stable_sort(
    triangles.begin(), triangles.end(), [](const Triangle & x, const Triangle & z) { return x.area > z.area; });
  return triangles;
}

// How two corners' fiducials relate: one track, one fiducial; two tracks, or one slice, two
// fiducials; otherwise either.
enum class Pairing
{
  Same,
  Distinct,
  Any
};

Pairing
PairingOf(const Corners & corners, int p, int q)
{
  if (corners.track[p] >= 0 && corners.track[p] == corners.track[q])
  {
    return Pairing::Same;
  }
  if (corners.refs[p].slice == corners.refs[q].slice || (corners.track[p] >= 0 && corners.track[q] >= 0))
  {
    return Pairing::Distinct;
  }
  return Pairing::Any;
}

bool
Allowed(Pairing pairing, int f, int g)
{
  return pairing == Pairing::Any || (pairing == Pairing::Same) == (f == g);
}

// The complete hypotheses found so far (every crossing they predict explained, and as many
// points as they can), by their labels, with the triangles that produced them.
class CompleteHypotheses
{
public:
  void
  Record(const PoseHypothesis & h, int triangle)
  {
    std::vector<std::tuple<int, int, int>> signature;
    for (const LabelledPoint & lp : h.labels)
    {
      signature.emplace_back(lp.slice, lp.point, lp.fiducial);
    }
    auto found =
      std::find_if(m_Found.begin(), m_Found.end(), [&](const Entry & x) { return x.signature == signature; });
    if (found == m_Found.end())
    {
      m_Found.push_back({ std::move(signature), std::set<int>{ triangle }, h.sumSquares });
    }
    else
    {
      found->triangles.insert(triangle);
      found->sumSquares = std::min(found->sumSquares, h.sumSquares);
    }
  }

  // The fiducials that the complete hypotheses found so far give three points (slice, point),
  // where one gives all three, each triple once.
  std::vector<std::array<int, 3>>
  Labels(const std::array<PointRef, 3> & points) const
  {
    std::vector<std::array<int, 3>> out;
    for (const Entry & x : m_Found)
    {
      std::array<int, 3> f{ -1, -1, -1 };
      for (const auto & [slice, point, fiducial] : x.signature)
      {
        for (int n = 0; n < 3; ++n)
        {
          if (points[n].slice == slice && points[n].point == point)
          {
            f[n] = fiducial;
          }
        }
      }
      if (f[0] >= 0 && f[1] >= 0 && f[2] >= 0 && std::find(out.begin(), out.end(), f) == out.end())
      {
        out.push_back(f);
      }
    }
    return out;
  }

  // One explains the points within a quarter of the gate rms (or 2σ): no wider second pass needed.
  bool
  AnyFitsWell(double gate, double sigma) const
  {
    return std::any_of(m_Found.begin(), m_Found.end(), [&](const Entry & x) {
      const double rms2 = x.sumSquares / std::max<std::size_t>(1, x.signature.size());
      return rms2 <= std::max(std::pow(0.25 * gate, 2), 4 * sigma * sigma);
    });
  }

  // The best, if two triangles produced it and it fits within the noise (σ given, or the σ the
  // image allows: a generous χ² bound; unknown: 6% of a tube per point, so 0.1 mm noise on a 3 mm
  // tube, 4.7% rms, ends it, and a noise-free slice's stray taken in, 7–10%, does not) — or, when quick, at any fit:
  // stray points can fit a wrong pose to within the gate, so only the caller's other slices may judge that.
  bool
  EndsSearch(const FiducialPattern & pattern, const SearchStop & stop) const
  {
    const auto best = std::min_element(
      m_Found.begin(), m_Found.end(), [](const Entry & x, const Entry & z) { return x.sumSquares < z.sumSquares; });
    if (best == m_Found.end() || best->triangles.size() < 2)
    {
      return false;
    }
    const int    m = 2 * static_cast<int>(best->signature.size());
    const double sigma = stop.sigma > 0 ? stop.sigma : stop.expected;
    const double chi2 = sigma > 0 ? sigma * sigma * (m - 6 + 6 * std::sqrt(2.0 * std::max(1, m - 6)))
                                  : std::pow(0.06 * pattern.GetTubeDiameter(), 2) * m / 2;
    return best->sumSquares <= chi2 || stop.quick;
  }

private:
  struct Entry
  {
    std::vector<std::tuple<int, int, int>> signature;
    std::set<int>                          triangles;
    double                                 sumSquares;
  };
  std::vector<Entry> m_Found;
};

// Sorted best first by MSAC cost, duplicate poses removed.
std::vector<PoseHypothesis>
UniqueBestFirst(std::vector<PoseHypothesis> hypotheses)
{
  std::stable_sort(hypotheses.begin(), hypotheses.end(), [](const PoseHypothesis & p, const PoseHypothesis & q) {
    return p.cost < q.cost;
  });
  std::vector<PoseHypothesis> unique;
  for (PoseHypothesis & h : hypotheses)
  {
    const bool seen = std::any_of(unique.begin(), unique.end(), [&](const PoseHypothesis & u) {
      return (u.deviceFromImage.R - h.deviceFromImage.R).norm() < 1e-6 &&
             (u.deviceFromImage.b - h.deviceFromImage.b).norm() < 1e-4;
    });
    if (!seen)
    {
      unique.push_back(std::move(h));
    }
  }
  return unique;
}

// Everything a triangle search needs while it runs.
struct TriangleSearch
{
  const FiducialPattern &               pattern;
  const std::vector<SliceObservation> & slices;
  const Corners &                       corners;
  double                                gate;
  SearchStop                            stop;
  SearchBudget &                        budget;
  DistanceTriangleSolver                solver;
  int                                   points = 0;            // in all slices
  bool                                  staged = false;        // verify on the slices of the corners first
  bool                                  pairsOfTracks = false; // two corners on one track, one on another
  std::vector<int>                      local;                 // those slices, for the current round
  int                                   localPoints = 0;       // the points in them
  std::vector<PoseHypothesis>           hypotheses;
  CompleteHypotheses                    complete;

  // Keep a hypothesis; past 1024 only the best 256 by cost and the 64 with the most inliers
  // stay (the caller explains a few of the best, and the best with more points).
  void
  Keep(PoseHypothesis h)
  {
    hypotheses.push_back(std::move(h));
    if (hypotheses.size() < 1024)
    {
      return;
    }
    std::stable_sort(hypotheses.begin(), hypotheses.end(), [](const PoseHypothesis & p, const PoseHypothesis & q) {
      return p.inliers > q.inliers;
    });
    std::vector<PoseHypothesis> kept(std::make_move_iterator(hypotheses.begin()),
                                     std::make_move_iterator(hypotheses.begin() + 64));
    hypotheses.erase(hypotheses.begin(), hypotheses.begin() + 64);
    std::stable_sort(hypotheses.begin(), hypotheses.end(), [](const PoseHypothesis & p, const PoseHypothesis & q) {
      return p.cost < q.cost;
    });
    std::move(hypotheses.begin(), hypotheses.begin() + 256, std::back_inserter(kept));
    hypotheses = std::move(kept);
  }

  // Set the solver to the triangle's sides.
  void
  SetTriangle(const Triangle & t)
  {
    // Noise moves each side of a triangle by ~√2σ, enough that no points of the curves are
    // exactly that far apart: accept triangles the curves miss by 3 such deviations (half a
    // tube when σ is unknown).
    const double    nearMiss = stop.sigma > 0 ? 3 * std::sqrt(2.0) * stop.sigma : 0.5 * pattern.GetTubeDiameter();
    const Vector3 & ya = corners.y[t.a];
    const Vector3 & yb = corners.y[t.b];
    const Vector3 & yc = corners.y[t.c];
    solver.SetTriangle((ya - yb).norm(), (ya - yc).norm(), (yb - yc).norm(), nearMiss);
  }

  // Call `visit(i, j, k)` for every ordered triple of fiducials that the corners allow and that
  // can hold the solver's triangle (i ascending, then j, then k), until it returns false; each
  // pair or triple rejected calls `rejected()`, which may stop it too (false). A pair that cannot
  // hold its side is rejected before its third fiducials are tried: a large pattern's triangle
  // has millions of triples, few of which hold it.
  template <typename Visit, typename Reject>
  bool
  ForEachTriple(const Triangle & t, Visit && visit, Reject && rejected)
  {
    const Corners &  C = corners;
    const int        nf = static_cast<int>(pattern.size());
    const Pairing    ab = PairingOf(C, t.a, t.b), ac = PairingOf(C, t.a, t.c), bc = PairingOf(C, t.b, t.c);
    const auto       labelled = [&](int corner, int f) { return C.label[corner] < 0 || C.label[corner] == f; };
    std::vector<int> third;
    for (int i = 0; i < nf; ++i)
    {
      if (!labelled(t.a, i))
      {
        continue;
      }
      third.clear();
      for (int k = 0; k < nf; ++k)
      {
        if (Allowed(ac, i, k) && labelled(t.c, k))
        {
          if (solver.CanHoldSide(1, i, k))
          {
            third.push_back(k);
          }
          else if (!rejected())
          {
            return false;
          }
        }
      }
      for (int j = 0; j < nf; ++j)
      {
        if (!Allowed(ab, i, j) || !labelled(t.b, j))
        {
          continue;
        }
        if (third.empty() || !solver.CanHoldSide(0, i, j))
        {
          if (!rejected())
          {
            return false;
          }
          continue;
        }
        for (const int k : third)
        {
          if (!Allowed(bc, j, k))
          {
            continue;
          }
          if (!solver.CanHoldSide(2, j, k))
          {
            if (!rejected())
            {
              return false;
            }
            continue;
          }
          if (!visit(i, j, k))
          {
            return false;
          }
        }
      }
    }
    return true;
  }

  // How many triples can hold a triangle: the work it costs.
  long long
  Candidates(const Triangle & t)
  {
    SetTriangle(t);
    long long n = 0, rejected = 0;
    // Weighing the pairs of a pattern of hundreds of fiducials takes seconds: under the time limit.
    ForEachTriple(
      t, [&](int, int, int) { return ++n, true; }, [&] { return ++rejected % 1024 != 0 || !budget.Exhausted(); });
    return n;
  }

  // Solve one triangle against every triple of fiducials its corners allow, verify each pose.
  // A dear triangle (more than CheapTriangle triples) tries first the triples that the complete
  // hypotheses found so far give its corners, and ends at its first complete hypothesis: once a
  // triangle explains every point, a second that finds the same is all the stopping rule asks,
  // and another pose that explains them all is another triangle's to find (a 100-fiducial slice
  // went on through 7,000 triples per triangle, 20,000 largest first).
  void
  Try(const Triangle & t, int index, double passGate)
  {
    const Vector3 & ya = corners.y[t.a];
    const Vector3 & yb = corners.y[t.b];
    const Vector3 & yc = corners.y[t.c];
    const bool      dear = Candidates(t) > CheapTriangle; // and sets the solver to the triangle
    const int       nf = static_cast<int>(pattern.size());
    long long       rejected = 0;
    const auto      solve = [&](int i, int j, int k) {
      if (!budget.Spend())
      {
        return false;
      }
      for (const auto & s : solver.Solve(i, j, k))
      {
        const std::vector<Vector3>          x{ pattern.Curve(i).Position(s[0]),
                                      pattern.Curve(j).Position(s[1]),
                                      pattern.Curve(k).Position(s[2]) };
        const std::optional<RigidTransform> T = AbsoluteOrientation({ ya, yb, yc }, x);
        if (!T)
        {
          continue;
        }
        PoseHypothesis h = HypothesisFromTriangle(
          pattern, slices, *T, passGate, gate, stop.sigma, staged ? &local : nullptr, localPoints, points);
        const bool whole =
          h.inliers >= 4 && (h.inliers == h.predicted || h.inliers == points) && h.inliers >= std::min(points, nf);
        if (whole)
        {
          complete.Record(h, index);
        }
        if (h.inliers >= 3)
        {
          Keep(std::move(h));
        }
        if (whole && dear)
        {
          return false;
        }
      }
      return true;
    };
    std::vector<std::array<int, 3>> first;
    if (dear)
    {
      for (const std::array<int, 3> & f : complete.Labels({ corners.refs[t.a], corners.refs[t.b], corners.refs[t.c] }))
      {
        // Only a triple the full loop would try: the corners' pairings and labels allow it, it can hold the triangle.
        bool tried = false;
        ForEachTriple(
          t,
          [&](int i, int j, int k) {
            return !(tried = std::array<int, 3>{ i, j, k } == f);
          },
          [] { return true; });
        if (tried)
        {
          first.push_back(f);
          if (!solve(f[0], f[1], f[2]))
          {
            return;
          }
        }
      }
    }
    ForEachTriple(
      t,
      [&](int i, int j, int k) {
        return std::find(first.begin(), first.end(), std::array<int, 3>{ i, j, k }) != first.end() || solve(i, j, k);
      },
      // Cheap, yet a pattern of hundreds of fiducials has millions of pairs: charge them too.
      [&] { return ++rejected % 1024 != 0 || budget.Spend(); });
  }

  // The corner of a triangle off the track that holds its other two, if its corners lie on
  // exactly two tracks that way; else -1.
  int
  PairOfTracks(const Triangle & t) const
  {
    const int a = corners.track[t.a], b = corners.track[t.b], c = corners.track[t.c];
    if (a < 0 || b < 0 || c < 0)
    {
      return -1;
    }
    return a == b && c != a ? t.c : a == c && b != a ? t.b : b == c && a != b ? t.a : -1;
  }

  // The triangles in the order given (largest first), those that more than CheapTriangle triples
  // can hold put after, fewest first: the triples a triangle is solved against are its cost (in a
  // 100-fiducial slice the largest of the first round holds 20,000, the cheapest 7,000). No
  // triangle of a slice of up to 9 fiducials (8 across slices) has more: their order is the area's.
  std::vector<Triangle>
  Cheapest(std::vector<Triangle> triangles)
  {
    std::vector<std::pair<long long, Triangle>> costed;
    for (const Triangle & t : triangles)
    {
      if (budget.Exhausted())
      {
        return triangles; // the search ends at its first triangle
      }
      costed.emplace_back(std::max(Candidates(t), CheapTriangle), t);
    }
    std::stable_sort(costed.begin(), costed.end(), [](const auto & x, const auto & z) { return x.first < z.first; });
    for (std::size_t n = 0; n < costed.size(); ++n)
    {
      triangles[n] = costed[n].second;
    }
    return triangles;
  }

  // Every triangle, largest first, in rounds of corners, until the stopping rule or the budget.
  std::vector<PoseHypothesis>
  Run(double searchGate)
  {
    const int n = static_cast<int>(corners.y.size());
    for (const double passGate : { searchGate, 2 * searchGate })
    {
      if (complete.AnyFitsWell(gate, stop.sigma))
      {
        break;
      }
      int  index = 0;
      bool ended = false;
      for (int begin = 0, end = std::min(n, stop.firstRound >= 3 ? stop.firstRound : FirstRound); begin < end && !ended;
           begin = end, end = std::min(n, 2 * end))
      {
        std::set<int> round;
        for (int c = 0; c < end; ++c)
        {
          round.insert(corners.refs[c].slice);
        }
        local.assign(round.begin(), round.end());
        localPoints = 0;
        for (const int k : local)
        {
          localPoints += static_cast<int>(slices[k].points.size());
        }
        for (const Triangle & t : Cheapest(TriangleRound(corners, begin, end)))
        {
          if (pairsOfTracks && PairOfTracks(t) < 0)
          {
            continue;
          }
          Try(t, index++, passGate);
          if (budget.Spent())
          {
            return UniqueBestFirst(std::move(hypotheses));
          }
          if (complete.EndsSearch(pattern, stop))
          {
            ended = true;
            break;
          }
        }
      }
    }
    return UniqueBestFirst(std::move(hypotheses));
  }
};
} // namespace

double
EndMargin(const FiducialPattern & pattern, const Matrix6 * covariance, double sigma)
{
  // As far as the pose's uncertainty can move an end (3 standard deviations) and the noise a
  // point (6σ), at most two tube diameters (the ML pose of a noisy single slice can put a
  // crossing 3.4 mm past an end of a 3 mm tube); not at all when neither is known, lest a stray
  // point near an end be taken for a crossing and then inflate the σ that admits it.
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
SearchSlice(const FiducialPattern & pattern, const SliceObservation & slice, double searchGate, double gate,
            const SearchStop & stop, SearchBudget & budget)
{
  if (slice.points.size() < 3)
  {
    return {};
  }
  Corners corners;
  for (int p = 0; p < static_cast<int>(slice.points.size()); ++p)
  {
    corners.refs.push_back({ 0, p });
    corners.y.push_back(slice.points[p].position);
    corners.track.push_back(-1);
    corners.label.push_back(slice.points[p].label);
  }
  const std::vector<SliceObservation> one{ slice };
  TriangleSearch search{ pattern, one, corners, gate, stop, budget, DistanceTriangleSolver(pattern) };
  search.points = static_cast<int>(slice.points.size());
  return search.Run(searchGate);
}

std::vector<PoseHypothesis>
SearchAcrossSlices(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                   const std::vector<PointRef> & pool, const std::vector<int> & poolTrack, double searchGate,
                   double gate, const SearchStop & stop, SearchBudget & budget, bool pairsOfTracks)
{
  Corners corners;
  for (std::size_t q = 0; q < pool.size(); ++q)
  {
    const ObservedPoint & p = slices[pool[q].slice].points[pool[q].point];
    corners.refs.push_back(pool[q]);
    corners.y.push_back(p.position);
    corners.track.push_back(q < poolTrack.size() ? poolTrack[q] : -1);
    corners.label.push_back(p.label);
  }
  if (corners.y.size() < 3)
  {
    return {};
  }
  TriangleSearch search{ pattern, slices, corners, gate, stop, budget, DistanceTriangleSolver(pattern) };
  search.points = CountPoints(slices);
  search.staged = true;
  search.pairsOfTracks = pairsOfTracks;
  return search.Run(searchGate);
}

std::vector<LabelledPoint>
AssignLabels(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
             const RigidTransform & deviceFromImage, double gate, const Matrix6 * covariance, double sigma)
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
    const std::vector<double>   gates =
      WidenedGates(pattern, deviceFromImage, slice.plane, predicted, covariance, sigma, gate, 4 * gate);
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
