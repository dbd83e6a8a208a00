/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobustExplanation.h"

#include "cfrCramerRao.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <tuple>

namespace cfr
{
namespace robust
{
namespace
{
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
} // namespace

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

bool
SamePose(const RigidTransform & a, const RigidTransform & b)
{
  return (a.R - b.R).norm() < 1e-6 && (a.b - b.b).norm() < 1e-4;
}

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

} // namespace robust
} // namespace cfr
