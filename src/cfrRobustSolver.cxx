/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobustSolver.h"

#include "cfrAbsoluteOrientation.h"
#include "cfrCorrespondenceSearch.h"
#include "cfrCramerRao.h"
#include "cfrPoseRefinement.h"

#include <algorithm>
#include <cmath>
#include <limits>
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
  double                     sigma = 0.0; // the σ of its gates and covariance (given or estimated)
  int                        sigmaDof = 0; // the degrees of freedom σ was estimated with (0: given)
  bool                       hasCovariance = false;
  Matrix6                    covariance = Matrix6::Zero();
  double                     cost = 0.0; // MSAC, see Better
};

int
CountPoints(const std::vector<SliceObservation> & slices)
{
  int n = 0;
  for (const SliceObservation & s : slices)
  {
    n += static_cast<int>(s.points.size());
  }
  return n;
}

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
  const double F = (more.refinement.sumSquares - fewer.refinement.sumSquares) / (2.0 * extra) / (fewer.refinement.sumSquares / dof);
  return F <= quantile;
}

// From a hypothesis of slice `seed` to a refined explanation of all slices: assign the points
// to the predicted crossings (gates widened by the pose's uncertainty), refine, repeat until
// the labels settle. The seed slice starts from the hypothesis' own labels, which its search
// judged by the hypothesis' covariance (a fresh assignment knows none yet and could drop a
// crossing past an end).
Explanation
Explain(const FiducialPattern &              pattern,
        const std::vector<SliceObservation> & slices,
        const PoseHypothesis &               hypothesis,
        int                                  seed,
        const SolverOptions &                options,
        double                               gate)
{
  Explanation e;
  e.deviceFromImage = hypothesis.deviceFromImage;
  const Matrix6 * covariance = nullptr;
  double          sigma = options.noiseSigma;
  for (int round = 0; round < 12; ++round)
  {
    std::vector<LabelledPoint> points = AssignLabels(pattern, slices, e.deviceFromImage, gate, covariance, sigma);
    if (round == 0 && !hypothesis.labels.empty())
    {
      points.erase(std::remove_if(points.begin(), points.end(), [&](const LabelledPoint & p) { return p.slice == seed; }), points.end());
      for (LabelledPoint p : hypothesis.labels)
      {
        p.slice = seed;
        points.push_back(p);
      }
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

bool
SamePose(const RigidTransform & a, const RigidTransform & b)
{
  return (a.R - b.R).norm() < 1e-6 && (a.b - b.b).norm() < 1e-4;
}

void
FillSlices(const FiducialPattern &              pattern,
           const std::vector<SliceObservation> & slices,
           const Explanation &                  e,
           double                               gate,
           PoseResult &                         result)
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
} // namespace

PoseResult
SolveRobust(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const SolverOptions & options)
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
  const double gate = options.outlierDistance > 0 ? options.outlierDistance
                                                  : std::max(pattern.GetTubeDiameter(), 6 * options.noiseSigma);

  std::vector<int> order(slices.size());
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    order[k] = static_cast<int>(k);
  }
  // Richest first, then nearest the middle of the set (its hypotheses reach all slices best).
  const double middle = 0.5 * (static_cast<double>(slices.size()) - 1);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    if (slices[a].points.size() != slices[b].points.size())
    {
      return slices[a].points.size() > slices[b].points.size();
    }
    return std::abs(a - middle) < std::abs(b - middle);
  });
  // Seeds: up to three of the richest slices, nearest the middle first (one may fit nothing,
  // or its quick search may miss the pose among stray points; the others then find it).
  // With several slices a seed's hypotheses are checked on the others, so its search may be
  // quick; once two seeds have run, an explanation matching (nearly) every crossing it
  // predicts in every slice ends the search.
  std::vector<Explanation> explanations;
  bool                     anyNonCollinear = false;
  std::vector<int>         seeded;
  SearchStop               stop;
  stop.sigma = options.noiseSigma;
  stop.quick = slices.size() > 1;
  for (int o : order)
  {
    const SliceObservation & seed = slices[o];
    if (seeded.size() >= 3 || seed.points.size() < 3)
    {
      break;
    }
    if (PointsCollinear(seed))
    {
      continue;
    }
    anyNonCollinear = true;
    const std::vector<PoseHypothesis> found = SearchSlice(pattern, seed, 2 * gate, gate, stop);
    if (found.empty() || found.front().inliers < 3)
    {
      continue;
    }
    seeded.push_back(o);
    // The strongest few of each seed compete over all slices: those that fit the seed about
    // as well as its best (cost within 25 × the seed's own noise estimate, floored at 1% of
    // a tube; or within one point's cap, so that a hypothesis missing a point still runs),
    // and any that explains more of the seed's points than the best (see PlausiblyMore).
    const int    dof = std::max(1, 2 * found.front().inliers - 6);
    const double seedVariance = std::max(found.front().sumSquares / dof, std::pow(0.01 * pattern.GetTubeDiameter(), 2));
    const double slack = std::max(25 * std::max(seedVariance, options.noiseSigma * options.noiseSigma), 0.25 * gate * gate);
    bool richer = false; // the best hypothesis with more inliers than the best has run
    for (std::size_t h = 0; h < found.size(); ++h)
    {
      const bool strong = h < 4 && found[h].cost <= found.front().cost + slack;
      const bool more = !richer && found[h].inliers > found.front().inliers;
      if (!strong && !more)
      {
        continue;
      }
      richer = richer || more;
      Explanation e = Explain(pattern, slices, found[h], o, options, gate);
      const bool  duplicate = std::any_of(explanations.begin(), explanations.end(),
                                          [&](const Explanation & x) { return SamePose(x.deviceFromImage, e.deviceFromImage); });
      if (e.refinement.valid && !duplicate)
      {
        explanations.push_back(std::move(e));
      }
    }
    if (slices.size() == 1 || explanations.empty())
    {
      continue;
    }
    const Explanation & best = *std::min_element(explanations.begin(), explanations.end(), Better);
    std::size_t         predicted = 0;
    for (const SliceObservation & slice : slices)
    {
      predicted += PredictCrossings(pattern, best.deviceFromImage, slice.plane, std::min(pattern.GetTubeDiameter(), 6 * best.sigma)).size();
    }
    if (best.points.size() >= 0.95 * predicted && seeded.size() >= 2)
    {
      break;
    }
  }
  if (explanations.empty())
  {
    if (!anyNonCollinear)
    {
      return Refuse(PoseStatus::UnderDetermined,
                    "no slice has 3 points off one line (all points collinear in their slices, or fewer than 3 per slice)",
                    slices);
    }
    return Refuse(PoseStatus::Failed, "no placement of the pattern explains the points of any slice", slices);
  }
  std::stable_sort(explanations.begin(), explanations.end(), Better);
  if (!(options.noiseSigma > 0))
  {
    // σ unknown: the MSAC cap (half a tube) may drop a genuine crossing for a tighter fit of
    // fewer points at high noise; promote the best-ranked explanation of more points that the
    // leaner one's own noise makes plausible.
    for (std::size_t i = 1; i < explanations.size(); ++i)
    {
      if (PlausiblyMore(explanations[i], explanations.front()))
      {
        std::rotate(explanations.begin(), explanations.begin() + i, explanations.begin() + i + 1);
      }
    }
  }
  const Explanation & best = explanations.front();

  PoseResult result;
  result.algorithm = Algorithm::Robust;
  result.deviceFromImage = best.deviceFromImage;
  result.iterations = best.refinement.iterations;
  FillSlices(pattern, slices, best, gate, result);
  std::vector<const Explanation *> alternatives;
  for (std::size_t i = 1; i < explanations.size(); ++i)
  {
    const bool listed = std::any_of(alternatives.begin(), alternatives.end(), [&](const Explanation * a) {
      return WithinUncertainty(*a, explanations[i].deviceFromImage);
    });
    if (EquallyGood(best, explanations[i]) && !listed)
    {
      alternatives.push_back(&explanations[i]);
      result.alternatives.push_back(explanations[i].deviceFromImage);
    }
  }

  const int used = static_cast<int>(best.points.size());
  result.noiseSigma = best.sigma;
  Matrix6 unit;
  if (used < 4)
  {
    result.status = PoseStatus::UnderDetermined;
    result.message = "only " + std::to_string(used) + " point(s) match the pattern: at least 4 are needed";
    return result;
  }
  if (!CovarianceFromInformation(best.refinement.information, 1.0, unit))
  {
    result.status = PoseStatus::UnderDetermined;
    result.message = "the points do not fix all six pose parameters (collinear points, or slices parallel to the fiducials)";
    return result;
  }
  result.hasCovariance = best.hasCovariance;
  result.covariance = best.covariance;
  if (best.hasCovariance)
  {
    for (const Vector3 & x : options.targets)
    {
      result.predictedTRE.push_back(TargetErrorRMS(best.covariance, x));
    }
  }
  std::ostringstream msg;
  msg << used << " of " << total << " points matched in " << std::count_if(result.slices.begin(), result.slices.end(), [](const SliceResult & s) { return s.used; })
      << " of " << slices.size() << " slices; rms residual " << result.rmsResidual << " mm";
  if (!best.hasCovariance)
  {
    msg << "; no covariance (no redundancy to estimate the noise: give SolverOptions::noiseSigma)";
  }
  if (!best.refinement.converged)
  {
    result.status = PoseStatus::NotConverged;
    msg << "; the refinement stopped at the iteration limit (" << options.maxIterations << ")";
  }
  else if (!result.alternatives.empty())
  {
    result.status = PoseStatus::Ambiguous;
    msg << "; " << result.alternatives.size() << " other pose(s) explain the data about equally well (see alternatives)";
  }
  else
  {
    result.status = PoseStatus::Converged;
  }
  result.message = msg.str();
  return result;
}

} // namespace cfr
