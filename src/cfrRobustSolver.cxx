/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobustSolver.h"

#include "cfrAbsoluteOrientation.h"
#include "cfrCorrespondenceSearch.h"
#include "cfrCramerRao.h"
#include "cfrPoseRefinement.h"
#include "cfrScaleCheck.h"
#include "cfrSearchBudget.h"
#include "cfrTracks.h"
#include "cfrVerdict.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <cstdint>
#include <cstring>
#include <unordered_map>
#include <numeric>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

namespace cfr
{
namespace
{
// A pose with its correspondence, refined over every slice.
struct Explanation
{
  RigidTransform             deviceFromImage;
  std::vector<LabelledPoint> points;
  RefinementResult           refinement;
  double                     sigma = 0.0;  // the σ of its gates and covariance (given or estimated)
  int                        sigmaDof = 0; // the degrees of freedom σ was estimated with (0: given)
  bool                       hasCovariance = false;
  Matrix6                    covariance = Matrix6::Zero();
  double                     cost = 0.0; // MSAC, see Better
  std::set<int>              sources;    // the seeds whose hypotheses led to it (-1: triangles across slices)
  // Judge's answer, a function of the pose, points and residuals above (fixed once explained)
  // and of the search: kept, so each Rank and Covers judges a new explanation only.
  mutable Verdict verdict;
  mutable bool    judged = false;
};

// σ² from the residuals with 2N − 6 degrees of freedom; 0 when there are none.
double
EstimateSigma(const RefinementResult & r)
{
  const int dof = 2 * static_cast<int>(r.residuals.size()) - 6;
  return dof > 0 ? std::sqrt(r.sumSquares / dof) : 0.0;
}

bool
SameLabels(const std::vector<LabelledPoint> & a, const std::vector<LabelledPoint> & b)
{
  if (a.size() != b.size())
  {
    return false;
  }
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    if (a[i].slice != b[i].slice || a[i].point != b[i].point || a[i].fiducial != b[i].fiducial)
    {
      return false;
    }
  }
  return true;
}

// The MSAC cap T² (the squared residual at which a point is as likely a stray as a crossing):
// (gate/2)²; with a known σ at least the likelihood-ratio value 2σ² ln(A / 2πσ²), A the area
// over which a stray may fall (the disc spanned by the slices' points), so that at high noise
// a genuine crossing is not dropped for a tighter fit of fewer points.
double
OutlierPenalty(const std::vector<SliceObservation> & slices, double gate, double sigma)
{
  const double floor = 0.25 * gate * gate;
  if (!(sigma > 0))
  {
    return floor;
  }
  double radius2 = 0.0;
  for (const SliceObservation & s : slices)
  {
    Vector3 centre = Vector3::Zero();
    for (const ObservedPoint & p : s.points)
    {
      centre += p.position / static_cast<double>(s.points.size());
    }
    for (const ObservedPoint & p : s.points)
    {
      radius2 = std::max(radius2, (p.position - centre).squaredNorm());
    }
  }
  const double ratio = radius2 / (2 * sigma * sigma); // A / 2πσ² with A = π r²
  return ratio > 1 ? std::max(floor, 2 * sigma * sigma * std::log(ratio)) : floor;
}

// With σ unknown, is `more` (a superset count of points) a plausible explanation next to
// `fewer`? Its extra sum of squares per extra coordinate against the noise `fewer` shows:
// F = (ΔSS / 2Δn) / (SS_fewer / dof_fewer) within the 99.9% quantile of F(2, dof_fewer)
// (closed form for 2 numerator degrees of freedom). Noise-free strays never pass (SS → 0).
bool
PlausiblyMore(const Explanation & more, const Explanation & fewer)
{
  const int extra = static_cast<int>(more.points.size()) - static_cast<int>(fewer.points.size());
  const int dof = 2 * static_cast<int>(fewer.points.size()) - 6;
  if (extra <= 0 || dof <= 0 || !more.refinement.converged)
  {
    return false;
  }
  const double quantile = 0.5 * dof * (std::pow(0.001, -2.0 / dof) - 1);
  const double F =
    (more.refinement.sumSquares - fewer.refinement.sumSquares) / (2.0 * extra) / (fewer.refinement.sumSquares / dof);
  return F <= quantile;
}

// With σ unknown, is `more` (more points, a different pose or strays taken in) implausibly loose
// next to `fewer`? Its residual variance against the one `fewer` shows, beyond the 99.9% quantile
// of F(dof_more, dof_fewer); `fewer` needs 5 points (4 degrees of freedom). Variances are floored
// at (1e-4 tube)², below which noise-free fits differ only by rounding.
bool
ImplausiblyLoose(const Explanation & more, const Explanation & fewer, double tube)
{
  const int dofMore = 2 * static_cast<int>(more.points.size()) - 6,
            dofFewer = 2 * static_cast<int>(fewer.points.size()) - 6;
  if (more.points.size() <= fewer.points.size() || dofFewer < 4 || !fewer.refinement.converged)
  {
    return false;
  }
  const double floor = std::pow(1e-4 * tube, 2);
  const double ratio =
    std::max(more.refinement.sumSquares / dofMore, floor) / std::max(fewer.refinement.sumSquares / dofFewer, floor);
  return ratio > FQuantile(dofMore, dofFewer, 1e-3);
}

// From a hypothesis to a refined explanation of all slices: assign the points to the predicted
// crossings (gates widened by the pose's uncertainty), refine, repeat until the labels settle.
// The slices the hypothesis was verified on start from its own labels, which its search judged
// by the hypothesis' covariance (a fresh assignment knows none yet and could drop a crossing
// past an end).
Explanation
Explain(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
        const PoseHypothesis & hypothesis, const SolverOptions & options, double gate)
{
  std::set<int> verified;
  for (const LabelledPoint & p : hypothesis.labels)
  {
    verified.insert(p.slice);
  }
  Explanation e;
  e.deviceFromImage = hypothesis.deviceFromImage;
  const Matrix6 * covariance = nullptr;
  double          sigma = options.noiseSigma;
  for (int round = 0; round < 12; ++round)
  {
    std::vector<LabelledPoint> points = AssignLabels(pattern, slices, e.deviceFromImage, gate, covariance, sigma);
    if (round == 0 && !hypothesis.labels.empty())
    {
      points.erase(std::remove_if(points.begin(),
                                  points.end(),
                                  [&](const LabelledPoint & p) { return verified.count(p.slice) > 0; }),
                   points.end());
      points.insert(points.end(), hypothesis.labels.begin(), hypothesis.labels.end());
      std::sort(points.begin(), points.end(), [](const LabelledPoint & p, const LabelledPoint & q) {
        return std::tie(p.slice, p.point) < std::tie(q.slice, q.point);
      });
    }
    if (round > 0 && SameLabels(points, e.points))
    {
      break;
    }
    RefinementOptions ro;
    ro.maxIterations = options.maxIterations;
    ro.stepTolerance = options.stepTolerance;
    RefinementResult r = RefinePose(pattern, slices, e.deviceFromImage, points, ro);
    if (!r.valid)
    {
      break;
    }
    const double estimated = EstimateSigma(r);
    if (options.robustLoss && estimated > 0)
    {
      // Huber at 3σ: no loss of efficiency for Gaussian noise, bounded pull for outliers.
      ro.huberThreshold = 3 * (options.noiseSigma > 0 ? options.noiseSigma : estimated);
      r = RefinePose(pattern, slices, r.deviceFromImage, points, ro);
    }
    e.deviceFromImage = r.deviceFromImage;
    e.points = std::move(points);
    e.refinement = std::move(r);
    e.sigma = options.noiseSigma > 0 ? options.noiseSigma : EstimateSigma(e.refinement);
    e.sigmaDof = options.noiseSigma > 0 ? 0 : std::max(0, 2 * static_cast<int>(e.points.size()) - 6);
    e.hasCovariance = e.sigma > 0 && CovarianceFromInformation(e.refinement.information, e.sigma, e.covariance);
    covariance = e.hasCovariance ? &e.covariance : nullptr;
    sigma = e.sigma;
  }
  const double cap = OutlierPenalty(slices, gate, options.noiseSigma);
  e.cost = cap * CountPoints(slices);
  for (const Vector2 & r : e.refinement.residuals)
  {
    e.cost += std::min(r.squaredNorm(), cap) - cap;
  }
  return e;
}

// Better: the lower MSAC cost over all points (each min(r², T²), T² for each point left out,
// T = gate / 2): more points explained wins unless their fit is loose.
bool
Better(const Explanation & a, const Explanation & b)
{
  return a.cost < b.cost;
}

// True if `pose` lies within 3σ of the explanation's pose (Mahalanobis, its information).
bool
WithinUncertainty(const Explanation & e, const RigidTransform & pose)
{
  Eigen::Matrix<double, 6, 1> delta;
  const Matrix3               Q = pose.R * e.deviceFromImage.R.transpose();
  delta.head<3>() = VectorFromRotation(Q);
  delta.tail<3>() = pose.b - Q * e.deviceFromImage.b;
  return e.sigma > 0 && delta.dot(e.refinement.information * delta) / (e.sigma * e.sigma) < 9.0;
}

// Two explanations with the same number of points whose likelihoods differ by less than a
// 3σ step are, to the data, equally good: Δχ² ≤ 9 with σ known; with σ estimated from ν
// degrees of freedom (a single slice has 4) the same tail probability under F(2, ν),
// ΔSS / σ̂² ≤ ν (e^(9/ν) − 1) (→ 9 as ν grows) — an estimated σ is often much too small.
bool
EquallyGood(const Explanation & best, const Explanation & other)
{
  if (other.points.size() != best.points.size())
  {
    return false;
  }
  if (WithinUncertainty(best, other.deviceFromImage))
  {
    return false; // the same pose to within its uncertainty is no alternative
  }
  const double sigma = std::max(best.sigma, 1e-6);
  const double bound = best.sigmaDof > 0 ? best.sigmaDof * std::expm1(9.0 / best.sigmaDof) : 9.0;
  return (other.refinement.sumSquares - best.refinement.sumSquares) / (sigma * sigma) <= bound;
}

// An explanation ranked behind `best` only because it predicts crossings where the slices show
// nothing (Rank), though it fits the points better (lower MSAC cost), within the expected noise
// and beyond chance: it may be the frame, partly outside an unbounded field, and `best` a wrong
// pose that leaves true points out — neither can be trusted alone.
bool
DemotedButBetter(const Explanation & best, const Explanation & other)
{
  return best.verdict.explainsFrame && !other.verdict.explainsFrame && other.cost < best.cost &&
         other.verdict.residualConsistent && other.verdict.significant &&
         !WithinUncertainty(best, other.deviceFromImage);
}

bool
SamePose(const RigidTransform & a, const RigidTransform & b)
{
  return (a.R - b.R).norm() < 1e-6 && (a.b - b.b).norm() < 1e-4;
}

void
FillSlices(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const Explanation & e,
           double gate, PoseResult & result)
{
  result.slices.assign(slices.size(), SliceResult());
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    result.slices[k].labels.assign(slices[k].points.size(), -1);
  }
  for (const LabelledPoint & p : e.points)
  {
    result.slices[p.slice].labels[p.point] = p.fiducial;
    result.slices[p.slice].used = true;
  }
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    SliceResult & sr = result.slices[k];
    if (sr.used)
    {
      sr.status = "used";
      continue;
    }
    std::ostringstream why;
    if (slices[k].points.empty())
    {
      why << "dropped: the slice has no points";
    }
    else if (ComputeCrossings(pattern, e.deviceFromImage, slices[k].plane).empty())
    {
      why << "dropped: at the pose found no fiducial crosses this slice, yet it has " << slices[k].points.size()
          << " point(s)";
    }
    else
    {
      why << "dropped: none of its " << slices[k].points.size() << " point(s) lies within " << gate
          << " mm of a predicted crossing (the slice fits no pose hypothesis)";
    }
    sr.status = why.str();
  }
  // The residuals of the model that was fitted (a crossing continued past a fiducial's end
  // included), in the meaning of ComputeResiduals: in-plane distance to the crossing.
  double total = 0.0;
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    SliceResult & sr = result.slices[k];
    sr.index = static_cast<int>(k);
    sr.pointsFound = static_cast<int>(slices[k].points.size());
    sr.residuals.assign(slices[k].points.size(), std::numeric_limits<double>::quiet_NaN());
  }
  std::vector<double> sliceTotal(slices.size(), 0.0);
  for (std::size_t i = 0; i < e.points.size(); ++i)
  {
    const LabelledPoint & p = e.points[i];
    const double          r = e.refinement.residuals[i].norm();
    result.slices[p.slice].residuals[p.point] = r;
    ++result.slices[p.slice].pointsUsed;
    sliceTotal[p.slice] += r * r;
    total += r * r;
  }
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    SliceResult & sr = result.slices[k];
    sr.rmsResidual = sr.pointsUsed ? std::sqrt(sliceTotal[k] / sr.pointsUsed) : 0.0;
  }
  result.rmsResidual = e.points.empty() ? 0.0 : std::sqrt(total / e.points.size());
}

PoseResult
Refuse(PoseStatus status, const std::string & message, const std::vector<SliceObservation> & slices)
{
  PoseResult r;
  r.status = status;
  r.message = message;
  r.slices.assign(slices.size(), SliceResult());
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    r.slices[k].index = static_cast<int>(k);
    r.slices[k].pointsFound = static_cast<int>(slices[k].points.size());
    r.slices[k].labels.assign(slices[k].points.size(), -1);
    r.slices[k].status = "dropped: " + message;
  }
  return r;
}


// True if every point of every slice lies on one line (to 1e-6 of their spread).
bool
OnOneLine(const std::vector<SliceObservation> & slices)
{
  std::vector<Vector3> y;
  for (const SliceObservation & s : slices)
  {
    for (const ObservedPoint & p : s.points)
    {
      y.push_back(p.position);
    }
  }
  Vector3 mean = Vector3::Zero();
  for (const Vector3 & p : y)
  {
    mean += p / static_cast<double>(y.size());
  }
  Matrix3 scatter = Matrix3::Zero();
  for (const Vector3 & p : y)
  {
    scatter += (p - mean) * (p - mean).transpose();
  }
  const Vector3 ev = Eigen::SelfAdjointEigenSolver<Matrix3>(scatter).eigenvalues();
  return !(ev(1) > 1e-12 * ev(2));
}

// Everything the steps of a solve share.
struct Search
{
  const FiducialPattern &               pattern;
  const std::vector<SliceObservation> & slices;
  const SolverOptions &                 options;
  double                                gate = 0.0;
  SearchBudget                          budget;
  std::vector<Track>                    tracks;
  std::vector<std::vector<int>>         member; // per slice and point: its track, or -1
  int                                   seeds = 0;
  int                                   cleanSeeds = 0; // seeds whose every point joins a track
  bool                                  across = false;
  std::vector<Explanation>              explanations;
  // The last lean explanation of Rank and its hypothesis: Explain depends on nothing else, and a
  // winner that stays the winner is judged by the same lean explanation in each Rank.
  std::optional<std::pair<PoseHypothesis, Explanation>> lean;
};

// Whether two hypotheses are the same bits as far as Explain reads them (pose and labels).
bool
SameHypothesis(const PoseHypothesis & a, const PoseHypothesis & b)
{
  const auto sameBits = [](const double * x, const double * y, std::size_t n) {
    return std::memcmp(x, y, n * sizeof(double)) == 0;
  };
  if (!sameBits(a.deviceFromImage.R.data(), b.deviceFromImage.R.data(), 9) ||
      !sameBits(a.deviceFromImage.b.data(), b.deviceFromImage.b.data(), 3) || a.labels.size() != b.labels.size())
  {
    return false;
  }
  for (std::size_t i = 0; i < a.labels.size(); ++i)
  {
    const LabelledPoint & p = a.labels[i];
    const LabelledPoint & q = b.labels[i];
    if (p.slice != q.slice || p.point != q.point || p.fiducial != q.fiducial || !sameBits(&p.s, &q.s, 1))
    {
      return false;
    }
  }
  return true;
}

Search
Prepare(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const SolverOptions & options)
{
  Search s{ pattern, slices, options, 0.0, SearchBudget(options.limits.maxHypotheses, options.limits.timeLimit) };
  s.gate =
    options.outlierDistance > 0 ? options.outlierDistance : std::max(pattern.GetTubeDiameter(), 6 * options.noiseSigma);
  // A track may bend by half a tube between three slices (a helix seen through widely spaced
  // slices), plus what the noise moves three centroids.
  const double sigma = options.noiseSigma > 0           ? options.noiseSigma
                       : options.expectedNoiseSigma > 0 ? options.expectedNoiseSigma
                                                        : 0.05 * pattern.GetTubeDiameter();
  TrackOptions to;
  to.tolerance = 0.5 * pattern.GetTubeDiameter() + 3 * std::sqrt(6.0) * sigma;
  s.tracks = LinkTracks(slices, to);
  s.member = TrackMembership(slices, s.tracks);
  return s;
}

int
TrackedPoints(const Search & s, int k)
{
  return static_cast<int>(std::count_if(s.member[k].begin(), s.member[k].end(), [](int t) { return t >= 0; }));
}

// Seeds by fit, not by blob count: slices whose points join tracks, as many as the pattern has
// fiducials, on the longest tracks, with the fewest blobs that join none (a slice full of streaks
// is the worst seed; with dozens of strays per slice, chance tracks join many of them);
// then nearest the middle of the tracked slices (their hypotheses reach all slices best).
// Without tracks, slices with as many points as the pattern has fiducials, the cleanest first.
// A slice needs 4 points (3 fix a pose, one verifies it) and 3 off one line.
std::vector<int>
SeedOrder(const Search & s)
{
  const int        m = static_cast<int>(s.pattern.size());
  const bool       tracked = !s.tracks.empty();
  std::vector<int> order;
  int              low = static_cast<int>(s.slices.size()), high = -1;
  for (int k = 0; k < static_cast<int>(s.slices.size()); ++k)
  {
    if (s.slices[k].points.size() >= 4 && !PointsCollinear(s.slices[k]))
    {
      order.push_back(k);
    }
    if (!tracked || TrackedPoints(s, k) > 0)
    {
      low = std::min(low, k);
      high = std::max(high, k);
    }
  }
  const double middle = 0.5 * (low + high);
  // How long the slice's m longest tracks are: a fiducial's track runs through every slice
  // that cuts it, a chance track of strays through a few.
  const auto strength = [&](int k) {
    std::vector<int> lengths;
    for (const int t : s.member[k])
    {
      lengths.push_back(t >= 0 ? static_cast<int>(s.tracks[t].points.size()) : 0);
    }
    std::sort(lengths.rbegin(), lengths.rend());
    return std::accumulate(lengths.begin(), lengths.begin() + std::min<std::size_t>(m, lengths.size()), 0);
  };
  const auto key = [&](int k) {
    const int n = static_cast<int>(s.slices[k].points.size()), t = tracked ? TrackedPoints(s, k) : n;
    return std::make_tuple(-std::min(t, m), -strength(k), n - t, tracked ? 0 : n, std::abs(k - middle));
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) < key(b); });
  return order;
}

// The slice a seed is searched in: its tracked points alone when at least 4 of its points join
// tracks and some do not (blobs that join no track are unlikely fiducials), else all of it; the
// points on the longest tracks first (the triangle search takes its first rounds among the first
// points: a fiducial's track runs through many slices, a stray's chance track through few, so
// with dozens of blobs per slice the frame's triangles come first); `map` takes its points back
// to the slice's.
SliceObservation
SeedSlice(const Search & s, int k, bool tracksOnly, std::vector<int> & map)
{
  SliceObservation seed = s.slices[k];
  map.clear();
  seed.points.clear();
  const auto length = [&](int p) {
    return s.member[k][p] >= 0 ? static_cast<int>(s.tracks[s.member[k][p]].points.size()) : 0;
  };
  for (int p = 0; p < static_cast<int>(s.slices[k].points.size()); ++p)
  {
    if (!tracksOnly || s.member[k][p] >= 0)
    {
      map.push_back(p);
    }
  }
  std::stable_sort(map.begin(), map.end(), [&](int a, int b) { return length(a) > length(b); });
  for (const int p : map)
  {
    seed.points.push_back(s.slices[k].points[p]);
  }
  return seed;
}

// The strongest few hypotheses compete over all slices: those that fit their slices about as
// well as the best (cost within 25 × the best's own noise estimate, floored at 1% of a tube; or
// within one point's cap, so that a hypothesis missing a point still runs), and the best 4 that
// explain more points than the best — one correspondence of a noisy single slice can have two
// minima, and the worse one's triangle may rank first (a set where only the first was explained
// converged 86 mm from the truth while the true minimum fitted better).
void
ExplainStrongest(Search & s, const std::vector<PoseHypothesis> & found, int source)
{
  const double gate = s.gate, sigma = s.options.noiseSigma;
  const int    dof = std::max(1, 2 * found.front().inliers - 6);
  const double variance = std::max(found.front().sumSquares / dof, std::pow(0.01 * s.pattern.GetTubeDiameter(), 2));
  const double slack = std::max(25 * std::max(variance, sigma * sigma), 0.25 * gate * gate);
  int          richer = 0; // hypotheses with more inliers than the best that have run
  for (std::size_t h = 0; h < found.size(); ++h)
  {
    const bool strong = h < 4 && found[h].cost <= found.front().cost + slack;
    const bool more = richer < 4 && found[h].inliers > found.front().inliers;
    if (!strong && !more)
    {
      continue;
    }
    richer += more;
    Explanation e = Explain(s.pattern, s.slices, found[h], s.options, gate);
    if (!e.refinement.valid)
    {
      continue;
    }
    // Seeds that lead to one pose (to within its uncertainty) confirm each other.
    e.sources.insert(source);
    bool duplicate = false;
    for (Explanation & x : s.explanations)
    {
      if (SamePose(x.deviceFromImage, e.deviceFromImage) || WithinUncertainty(x, e.deviceFromImage))
      {
        x.sources.insert(source);
        e.sources.insert(x.sources.begin(), x.sources.end());
        duplicate = duplicate || SamePose(x.deviceFromImage, e.deviceFromImage);
      }
    }
    if (!duplicate)
    {
      s.explanations.push_back(std::move(e));
    }
  }
}

const Verdict &
Judge(const Search & s, const Explanation & e);

// True if the explanation finds (nearly) every crossing it predicts where a blob must show.
bool
Covers(const Search & s, const Explanation & e)
{
  const Verdict & v = Judge(s, e);
  return v.crossingsFound >= 0.95 * v.crossingsPredicted;
}

// Confirmed: two seeds led to the same pose, and it covers every slice. Short of that, another
// slice or a sparse set's points across slices may tell a better story.
bool
Confirmed(const Search & s, const Explanation & e)
{
  return e.sources.size() >= 2 && Covers(s, e);
}

// Step 1a: up to three seed slices, each searched on its own (SearchSlice), their strongest
// hypotheses explained over all slices. With several slices a seed's search may be quick, the
// other slices judge its hypotheses; once two seeds have run, an explanation that covers every
// slice ends the search.
void
ExplainFromSlices(Search & s)
{
  SearchStop stop;
  stop.sigma = s.options.noiseSigma;
  stop.expected = s.options.expectedNoiseSigma;
  stop.quick = s.slices.size() > 1;
  for (const int k : SeedOrder(s))
  {
    if (s.seeds >= 3 || s.budget.Spent())
    {
      break;
    }
    const int tracked = TrackedPoints(s, k);
    // The points on tracks lead (SeedSlice): the first triangles among them alone, lest a chance
    // fit of strays end the seed's search first (32 strays per slice did so in every seed).
    stop.firstRound = tracked >= 4 ? std::min({ tracked, static_cast<int>(s.pattern.size()), 12 }) : 0;
    std::vector<int>            map;
    std::vector<PoseHypothesis> found;
    for (const bool tracksOnly : { true, false })
    {
      if (tracksOnly && !(tracked >= 4 && tracked < static_cast<int>(s.slices[k].points.size())))
      {
        continue;
      }
      found = SearchSlice(s.pattern, SeedSlice(s, k, tracksOnly, map), 2 * s.gate, s.gate, stop, s.budget);
      if (!found.empty() && found.front().inliers >= 4)
      {
        break;
      }
    }
    if (found.empty() || found.front().inliers < 3)
    {
      continue;
    }
    for (PoseHypothesis & h : found)
    {
      for (LabelledPoint & p : h.labels)
      {
        p.slice = k;
        p.point = map[p.point];
      }
    }
    ++s.seeds;
    s.cleanSeeds += tracked == static_cast<int>(s.slices[k].points.size());
    ExplainStrongest(s, found, k);
    if (s.slices.size() > 1 && Confirmed(s, *std::min_element(s.explanations.begin(), s.explanations.end(), Better)))
    {
      break;
    }
  }
}

// Slices with points: from this many on, a frame in the slices shows as tracks.
constexpr int MinStackForTracks = 8;

int
StackedSlices(const std::vector<SliceObservation> & slices)
{
  return static_cast<int>(
    std::count_if(slices.begin(), slices.end(), [](const SliceObservation & x) { return !x.points.empty(); }));
}

// Step 1b, for sparse data (no seed slice, or none explained the set): triangles whose corners
// lie in different slices, taken first from the ends and then the middles of the longest
// tracks (a track is one fiducial's path: its two ends fix that fiducial's direction), then the
// points that join no track.
void
ExplainAcrossSlices(Search & s)
{
  std::vector<int> order(s.tracks.size());
  for (std::size_t t = 0; t < order.size(); ++t)
  {
    order[t] = static_cast<int>(t);
  }
  std::stable_sort(
    order.begin(), order.end(), [&](int a, int b) { return s.tracks[a].points.size() > s.tracks[b].points.size(); });
  std::vector<PointRef> pool;
  std::vector<int>      poolTrack;
  // Through a stack of many slices a frame shows as tracks: pairs of them (two ends of one, an
  // end of another) fix every hypothesis worth trying; triangles of three tracks or of blobs
  // that join none (cubic in them) are left out. Frameless volumes of 15–40 blobs spent the
  // whole budget on those.
  const bool stack = !s.tracks.empty() && StackedSlices(s.slices) >= MinStackForTracks;
  for (const bool ends : { true, false })
  {
    for (int t : order)
    {
      if (stack && !ends)
      {
        break;
      }
      const std::vector<PointRef> & p = s.tracks[t].points;
      for (std::size_t i = 0; i < p.size(); ++i)
      {
        if ((i == 0 || i + 1 == p.size()) == ends)
        {
          pool.push_back(p[i]);
          poolTrack.push_back(t);
        }
      }
    }
  }
  for (int k = 0; k < static_cast<int>(s.slices.size()) && !stack; ++k)
  {
    for (int p = 0; p < static_cast<int>(s.slices[k].points.size()); ++p)
    {
      if (s.member[k][p] < 0)
      {
        pool.push_back({ k, p });
        poolTrack.push_back(-1);
      }
    }
  }
  SearchStop stop;
  stop.sigma = s.options.noiseSigma;
  stop.expected = s.options.expectedNoiseSigma;
  s.across = true;
  const std::vector<PoseHypothesis> found =
    SearchAcrossSlices(s.pattern, s.slices, pool, poolTrack, 2 * s.gate, s.gate, stop, s.budget, stack);
  if (!found.empty() && found.front().inliers >= 4)
  {
    ExplainStrongest(s, found, -1);
  }
}

// The motion (device frame) that best carries fiducial i onto fiducial j of the same kind,
// sampled at equal fractions of their parameter ranges, either way along; where the samples lie
// on a line, the pattern's centre kept in place fixes the turn about it. The paper frame's
// half-turn about its axis so carries helix 2 onto 4 and 3 onto 5 (their pitches differ by 5%).
std::optional<RigidTransform>
FiducialMotion(const FiducialPattern & pattern, std::size_t i, std::size_t j, bool reversed, const Vector3 & centre)
{
  constexpr int samples = 32;
  const auto    sample = [&](std::size_t f, bool back) {
    const FiducialCurve & c = pattern.Curve(f);
    std::vector<Vector3>  x;
    for (int n = 0; n < samples; ++n)
    {
      const double t = (back ? samples - 1 - n : n) / double(samples - 1);
      x.push_back(c.Position(c.GetS0() + t * (c.GetS1() - c.GetS0())));
    }
    return x;
  };
  std::vector<Vector3>          from = sample(i, false), to = sample(j, reversed);
  std::optional<RigidTransform> m = AbsoluteOrientation(from, to);
  if (!m)
  {
    from.push_back(centre);
    to.push_back(centre);
    m = AbsoluteOrientation(from, to);
  }
  return m;
}

// The pattern's fiducials as points a quarter of a gate apart, each filed in every cell (a
// gate wide) within a gate of it: whether a device point lies within a gate of some fiducial
// takes one lookup of its own cell.
class PatternProximity
{
public:
  PatternProximity(const FiducialPattern & pattern, double gate)
    : m_Cell(gate)
  {
    for (std::size_t i = 0; i < pattern.size(); ++i)
    {
      const FiducialCurve & c = pattern.Curve(i);
      const auto            at = [&](double t) { return c.Position(c.GetS0() + t * (c.GetS1() - c.GetS0())); };
      double                length = 0.0;
      for (int n = 1; n <= 64; ++n)
      {
        length += (at(n / 64.0) - at((n - 1) / 64.0)).norm();
      }
      const int steps = std::max(1, static_cast<int>(std::ceil(4 * length / gate)));
      for (int n = 0; n <= steps; ++n)
      {
        const Vector3 x = at(n / double(steps));
        for (int a = -1; a <= 1; ++a)
          for (int b = -1; b <= 1; ++b)
            for (int d = -1; d <= 1; ++d)
            {
              m_Cells[Key(x, a, b, d)].push_back(x);
            }
      }
    }
  }

  bool
  Near(const Vector3 & x) const
  {
    const auto it = m_Cells.find(Key(x, 0, 0, 0));
    return it != m_Cells.end() && std::any_of(it->second.begin(), it->second.end(), [&](const Vector3 & y) {
             return (x - y).squaredNorm() <= m_Cell * m_Cell;
           });
  }

private:
  std::uint64_t
  Key(const Vector3 & x, int a, int b, int c) const
  {
    const auto cell = [&](double v, int o) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / m_Cell)) + o) & 0x1fffff;
    };
    return cell(x.x(), a) << 42 | cell(x.y(), b) << 21 | cell(x.z(), c);
  }

  double                                                  m_Cell;
  std::unordered_map<std::uint64_t, std::vector<Vector3>> m_Cells;
};

// Whether `m` carries at least half of `device` within a gate of the pattern (PatternProximity);
// it stops as soon as the answer is known.
bool
CarriesHalfNear(const PatternProximity & near, const RigidTransform & m, const std::vector<Vector3> & device)
{
  const std::size_t need = (device.size() + 1) / 2;
  std::size_t       hits = 0, misses = 0;
  for (const Vector3 & x : device)
  {
    (near.Near(m(x)) ? hits : misses) += 1;
    if (hits >= need || misses > device.size() - need)
    {
      break;
    }
  }
  return hits >= need;
}

// One twin of the winner `front`, explained from scratch; kept as a rival unless its points do
// not fix the pose, or it explains fewer points than the winner (the twins look for a truth the
// search missed, which explains at least as much; a partial twin's tighter fit would otherwise
// outrank the whole frame, as on a Leksell box), or it is a pose already ranked.
void
ExplainTwin(Search & s, const Explanation & front, const RigidTransform & pose)
{
  PoseHypothesis twin;
  twin.deviceFromImage = pose;
  Explanation e = Explain(s.pattern, s.slices, twin, s.options, s.gate);
  Matrix6     unit;
  if (!e.refinement.valid || e.points.size() < std::max<std::size_t>(4, front.points.size()) ||
      !CovarianceFromInformation(e.refinement.information, 1.0, unit) ||
      std::any_of(s.explanations.begin(), s.explanations.end(), [&](const Explanation & x) {
        return SamePose(x.deviceFromImage, e.deviceFromImage) || WithinUncertainty(x, e.deviceFromImage);
      }))
  {
    return;
  }
  e.sources = front.sources;
  s.explanations.push_back(std::move(e));
}

// Step 2: the winner's twins. A pose carried by one of the pattern's near-symmetries labels the
// same points with swapped fiducials, and its triangles may never be tried (a sparse set through
// the paper frame's end, noise-free, was Converged 120 mm off at rms 0.11 mm: the half-turn of
// the truth, which fits exactly). Each twin is one hypothesis of the budget (a 200-fiducial
// pattern has 80,000); one that leaves more than half of the winner's points farther than two
// gates from every fiducial cannot gain them back in a refinement that starts from the points it
// assigns, and is dropped there. The others are explained from scratch and compete in the
// ranking: the better one wins, equally good ones make the result Ambiguous.
void
ExplainTwins(Search & s)
{
  const Explanation      front = s.explanations.front();
  const PatternProximity near(s.pattern, 2 * s.gate);
  std::vector<Vector3>   device; // the winner's points in the device frame
  for (const LabelledPoint & p : front.points)
  {
    device.push_back(front.deviceFromImage(s.slices[p.slice].points[p.point].position));
  }
  Vector3 centre = Vector3::Zero();
  for (std::size_t i = 0; i < s.pattern.size(); ++i)
  {
    centre += s.pattern.Curve(i).Position(s.pattern.Curve(i).MidParameter()) / static_cast<double>(s.pattern.size());
  }
  std::vector<RigidTransform> tried;
  for (std::size_t i = 0; i < s.pattern.size(); ++i)
  {
    for (std::size_t j = 0; j < s.pattern.size(); ++j)
    {
      for (const bool reversed : { false, true })
      {
        if (i == j || s.pattern.Curve(i).GetKind() != s.pattern.Curve(j).GetKind())
        {
          continue;
        }
        if (!s.budget.Spend())
        {
          return;
        }
        const std::optional<RigidTransform> m = FiducialMotion(s.pattern, i, j, reversed, centre);
        if (!m || !CarriesHalfNear(near, *m, device) ||
            std::any_of(tried.begin(), tried.end(), [&](const RigidTransform & x) { return SamePose(x, *m); }))
        {
          continue;
        }
        tried.push_back(*m);
        ExplainTwin(s, front, *m * front.deviceFromImage);
      }
    }
  }
}

// The noise the verdict expects: given, else what the image allows, else a quarter of a tube.
std::pair<double, std::string>
ExpectedNoise(const FiducialPattern & pattern, const SolverOptions & options)
{
  if (options.noiseSigma > 0)
  {
    return { options.noiseSigma, "given" };
  }
  if (options.expectedNoiseSigma > 0)
  {
    return { options.expectedNoiseSigma, "image" };
  }
  return { 0.25 * pattern.GetTubeDiameter(), "default" };
}

const Verdict &
Judge(const Search & s, const Explanation & e)
{
  if (!e.judged)
  {
    const auto [sigma, source] = ExpectedNoise(s.pattern, s.options);
    e.verdict = JudgePose(s.pattern,
                          s.slices,
                          e.deviceFromImage,
                          e.points,
                          e.refinement.residuals,
                          s.tracks,
                          s.gate,
                          sigma,
                          source,
                          s.options.verdict);
    e.judged = true;
  }
  return e.verdict;
}

// Best first by MSAC cost; with σ unknown the MSAC cap (half a tube) may drop a genuine
// crossing for a tighter fit of fewer points at high noise: promote the best-ranked
// explanation of more points that the leaner one's own noise makes plausible.
void
Rank(Search & s)
{
  std::vector<Explanation> & e = s.explanations;
  std::stable_sort(e.begin(), e.end(), Better);
  if (!(s.options.noiseSigma > 0))
  {
    for (std::size_t i = 1; i < e.size(); ++i)
    {
      if (PlausiblyMore(e[i], e.front()))
      {
        std::rotate(e.begin(), e.begin() + i, e.begin() + i + 1);
      }
    }
    // Conversely, a lean explanation whose tight fit shows the noise to be far below what the
    // winner's extra points need: the winner has taken in strays, or is another pose.
    for (std::size_t i = 1; i < e.size(); ++i)
    {
      if (ImplausiblyLoose(e.front(), e[i], s.pattern.GetTubeDiameter()))
      {
        std::rotate(e.begin(), e.begin() + i, e.begin() + i + 1);
        break;
      }
    }
    // The same test against the winner without its worst point: a stray just past a fiducial's
    // end, taken for its crossing, inflates σ, which widens the end margin that admits it (noise-
    // free sparse sets with strays were Converged 0.7–3.4 mm off so, every true point right).
    if (!e.empty() && e.front().points.size() >= 6)
    {
      const Explanation &          winner = e.front();
      const std::vector<Vector2> & r = winner.refinement.residuals;
      const auto                   worst = std::max_element(
        r.begin(), r.end(), [](const Vector2 & x, const Vector2 & z) { return x.squaredNorm() < z.squaredNorm(); });
      PoseHypothesis lean;
      lean.deviceFromImage = winner.deviceFromImage;
      lean.labels = winner.points;
      lean.labels.erase(lean.labels.begin() + (worst - r.begin()));
      if (!s.lean || !SameHypothesis(s.lean->first, lean))
      {
        s.lean.emplace(lean, Explain(s.pattern, s.slices, lean, s.options, s.gate));
      }
      Explanation x = s.lean->second;
      if (x.refinement.valid && ImplausiblyLoose(winner, x, s.pattern.GetTubeDiameter()))
      {
        x.sources = winner.sources;
        e.insert(e.begin(), std::move(x));
      }
    }
  }
  // A pose that predicts crossings where the slices show nothing explains less than its cost
  // says: those that explain the frame (Verdict (b)) go first.
  for (const Explanation & x : e)
  {
    Judge(s, x);
  }
  std::stable_partition(e.begin(), e.end(), [](const Explanation & x) { return x.verdict.explainsFrame; });
}

// The σ of the reported covariance and predicted TRE: the given one; or the estimate from ν
// degrees of freedom scaled by the Student-t predictive variance ν / (ν − 2) — an estimate from a
// handful of points is often far too small (√2 for a single slice of 5 points; 0 when ν ≤ 2:
// no prediction).
double
PredictiveSigma(const Explanation & e, const SolverOptions & options)
{
  if (options.noiseSigma > 0)
  {
    return options.noiseSigma;
  }
  const double nu = e.sigmaDof;
  return nu > 2 ? e.sigma * std::sqrt(nu / (nu - 2)) : 0.0;
}

// The predicted TRE at the targets of an explanation's pose, calibration uncertainty added.
bool
PredictTRE(const Search & s, const Explanation & e, Matrix6 & covariance, std::vector<double> & tre)
{
  const double sigma = PredictiveSigma(e, s.options);
  if (!(sigma > 0) || !CovarianceFromInformation(e.refinement.information, sigma, covariance))
  {
    return false;
  }
  const CalibrationUncertainty & c = s.options.calibration;
  const std::vector<double>      calibration = CalibrationTargetError(
    s.pattern, s.slices, e.deviceFromImage, e.points, s.options.targets, c.inPlaneScale, c.throughPlaneScale);
  tre.clear();
  for (std::size_t t = 0; t < s.options.targets.size(); ++t)
  {
    tre.push_back(std::hypot(TargetErrorRMS(covariance, s.options.targets[t]), calibration[t]));
  }
  return true;
}

// Step 3: the best explanation as a result: its pose, slices, covariance and predicted TRE, and
// the other explanations with as many points that fit it about as well, or that fit the points
// better but were ranked behind it (DemotedButBetter): the alternatives.
PoseResult
Report(const Search & s)
{
  const Explanation & best = s.explanations.front();
  PoseResult          result;
  result.algorithm = Algorithm::Robust;
  result.deviceFromImage = best.deviceFromImage;
  result.iterations = best.refinement.iterations;
  result.noiseSigma = best.sigma;
  FillSlices(s.pattern, s.slices, best, s.gate, result);
  for (std::size_t i = 1; i < s.explanations.size(); ++i)
  {
    const Explanation & other = s.explanations[i];
    const bool          listed =
      std::any_of(result.alternativeFits.begin(), result.alternativeFits.end(), [&](const AlternativePose & a) {
        const auto x = std::find_if(s.explanations.begin(), s.explanations.end(), [&](const Explanation & y) {
          return SamePose(y.deviceFromImage, a.deviceFromImage);
        });
        return WithinUncertainty(*x, other.deviceFromImage);
      });
    if (!listed && ((EquallyGood(best, other) && (other.verdict.explainsFrame || !best.verdict.explainsFrame)) ||
                    DemotedButBetter(best, other)))
    {
      AlternativePose a;
      a.deviceFromImage = other.deviceFromImage;
      a.pointsUsed = static_cast<int>(other.points.size());
      a.sumSquares = other.refinement.sumSquares;
      a.rmsResidual = other.points.empty() ? 0.0 : std::sqrt(other.refinement.sumSquares / other.points.size());
      a.hasCovariance = PredictTRE(s, other, a.covariance, a.predictedTRE);
      a.verdict = other.verdict;
      result.alternatives.push_back(a.deviceFromImage);
      result.alternativeFits.push_back(std::move(a));
    }
  }
  result.hasCovariance = PredictTRE(s, best, result.covariance, result.predictedTRE);
  return result;
}

std::string
Millimetres(double x)
{
  std::ostringstream out; // to the micrometre: a residual of 1e-13 mm (3 points fit exactly) reads 0
  out << std::setprecision(x < 0.1 ? 2 : 3) << (std::abs(x) < 5e-4 ? 0.0 : x) << " mm";
  return out.str();
}

// Step 4: the verdict and the status. Converged only for a pose that fits within the expected
// noise, explains the frame and is significant against chance (cfrVerdict.h), found by a search
// that ran to its end.
void
Decide(const Search & s, PoseResult & result)
{
  const Explanation & best = s.explanations.front();
  const int           used = static_cast<int>(best.points.size());
  const int           total = CountPoints(s.slices);
  const int           slicesUsed = static_cast<int>(
    std::count_if(result.slices.begin(), result.slices.end(), [](const SliceResult & r) { return r.used; }));
  Matrix6 unit;
  // No frame: nothing beyond chance, or a pose that finds under a quarter of the crossings it
  // predicts (blobs of one object in neighbouring slices are not independent points, so a few
  // chance tracks can look significant); and no frame-like tracks left over.
  const bool noFrame =
    (!best.verdict.significant || best.verdict.crossingsFound < 0.25 * best.verdict.crossingsPredicted) &&
    best.verdict.tracksUnexplained < 3;
  if (used >= 4 && !noFrame && !CovarianceFromInformation(best.refinement.information, 1.0, unit))
  {
    result.status = PoseStatus::UnderDetermined;
    result.message =
      "the points do not fix all six pose parameters (collinear points, or slices parallel to the fiducials)";
    return;
  }
  const Verdict &    v = result.verdict = best.verdict;
  std::ostringstream fit, msg;
  fit << used << " of " << total << " points matched in " << slicesUsed << " of " << s.slices.size()
      << " slices; rms residual " << result.rmsResidual << " mm";
  if (s.budget.Spent())
  {
    result.status = PoseStatus::BudgetSpent;
    msg << "the search stopped on " << s.budget.Why() << " before it could end (" << s.budget.Used()
        << " hypotheses tried); ";
    if (v.Passed())
    {
      msg << "the best pose so far (" << fit.str() << ") is not trusted: other poses were not all tried";
    }
    else
    {
      msg << "nothing found so far explains the points as the frame would (best: " << fit.str()
          << "): the slices may not hold the frame, or hold too many other blobs";
    }
  }
  else if (noFrame)
  {
    result.status = PoseStatus::NoFrame;
    msg << "no frame found: the best placement of the pattern explains " << used << " of " << total << " points (rms "
        << Millimetres(result.rmsResidual) << "), ";
    if (v.significant)
    {
      msg << v.crossingsFound << " of the " << v.crossingsPredicted << " crossings it predicts";
    }
    else
    {
      msg << "no more than chance would (number of false alarms 10^" << std::setprecision(3) << v.log10FalseAlarms
          << ")";
    }
  }
  else if (!v.Passed())
  {
    result.status = PoseStatus::PatternMismatch;
    msg << "the pattern does not fit: rms residual " << Millimetres(result.rmsResidual) << " where "
        << Millimetres(v.expectedSigma * std::sqrt(2.0)) << " is expected, " << used << " of " << total
        << " blobs explained, " << v.crossingsFound << " of " << v.crossingsPredicted << " predicted crossings found";
    if (v.tracksUnexplained > 0)
    {
      msg << ", " << v.tracksUnexplained << " track(s) of blobs through the slices left unexplained";
    }
    if (v.tracksSplit > 0)
    {
      msg << ", " << v.tracksSplit << " track(s) explained only in part";
    }
    if (!v.significant)
    {
      msg << ", a match no better than chance";
    }
    msg << " — is the pattern right?";
  }
  else
  {
    msg << fit.str();
    if (!result.hasCovariance)
    {
      msg << "; no covariance (too few points to estimate the noise: give SolverOptions::noiseSigma)";
    }
    if (!best.refinement.converged)
    {
      result.status = PoseStatus::NotConverged;
      msg << "; the refinement stopped at the iteration limit (" << s.options.maxIterations << ")";
    }
    else if (!result.alternatives.empty())
    {
      result.status = PoseStatus::Ambiguous;
      msg << "; " << result.alternatives.size()
          << " other pose(s) explain the data about equally well (see alternatives)";
    }
    else
    {
      result.status = PoseStatus::Converged;
    }
  }
  result.message = msg.str();
}
} // namespace

PoseResult
SolveRobust(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
            const SolverOptions & options)
{
  if (pattern.size() < 3)
  {
    return Refuse(PoseStatus::Failed, "the pattern has fewer than 3 fiducials", slices);
  }
  const int total = CountPoints(slices);
  if (total < 4)
  {
    return Refuse(PoseStatus::UnderDetermined,
                  "only " + std::to_string(total) +
                    " point(s) in all slices: at least 4 are needed to fix a pose and verify its correspondence",
                  slices);
  }
  Search s = Prepare(pattern, slices, options);
  ExplainFromSlices(s);
  Rank(s);
  const int withPoints = static_cast<int>(
    std::count_if(slices.begin(), slices.end(), [](const SliceObservation & x) { return !x.points.empty(); }));
  // Triangles across slices when no two seeds agree — unless two seeds were clean (all their
  // blobs on tracks) and still found nothing that agrees: then the pattern is not these tracks'.
  if (withPoints > 1 && !s.budget.Spent() && s.cleanSeeds < 2 &&
      (s.explanations.empty() || !Confirmed(s, s.explanations.front())))
  {
    ExplainAcrossSlices(s);
    Rank(s);
  }
  if (!s.explanations.empty())
  {
    ExplainTwins(s);
    Rank(s);
  }
  PoseResult result;
  if (s.explanations.empty())
  {
    result = s.budget.Spent() ? Refuse(PoseStatus::BudgetSpent,
                                       "the search stopped on " + s.budget.Why() +
                                         " before any placement of the pattern explained the points",
                                       slices)
             : OnOneLine(slices)
               ? Refuse(PoseStatus::UnderDetermined,
                        "all points lie on one line (collinear): no pose can be fixed from them",
                        slices)
               : Refuse(PoseStatus::NoFrame, "no frame found: no placement of the pattern explains the points", slices);
  }
  else
  {
    result = Report(s);
    Decide(s, result);
    const bool posed = result.status != PoseStatus::UnderDetermined && result.status != PoseStatus::NoFrame &&
                       result.status != PoseStatus::BudgetSpent;
    if (posed)
    {
      result.scale = CheckScale(pattern,
                                slices,
                                result.deviceFromImage,
                                s.explanations.front().points,
                                options.noiseSigma,
                                options.scaleTolerance);
    }
  }
  result.search.hypotheses = s.budget.Used();
  result.search.budget = options.limits.maxHypotheses;
  result.search.seconds = s.budget.Seconds();
  result.search.budgetSpent = s.budget.Spent();
  result.search.spent = s.budget.Why();
  result.search.tracks = static_cast<int>(s.tracks.size());
  result.search.seeds = s.seeds;
  result.search.acrossSlices = s.across;
  return result;
}

} // namespace cfr
