/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPoseRefinement.h"

#include <cmath>
#include <limits>
#include <utility>

namespace cfr
{
namespace
{
using Vector6 = Eigen::Matrix<double, 6, 1>;

// One evaluation of the model at a pose: residuals, the robust cost, and what the Jacobians
// need (computed only for an evaluation that is kept: a rejected step needs none).
struct Evaluation
{
  bool                     valid = true;
  std::vector<CrossingFit> fits;
  std::vector<Vector3>     x, h;   ///< per point: the crossing and the tangent there (device frame)
  std::vector<PlaneAtPose> planes; ///< the planes at the pose, one per run of points on a slice
  std::vector<int>         plane;  ///< per point: its entry in `planes`
  double                   cost = 0.0;
  double                   sumSquares = 0.0;
};

double
Weight(const std::vector<SliceObservation> & slices, const LabelledPoint & p)
{
  const double w = slices[p.slice].points[p.point].weight;
  return w > 0 ? w : 1.0;
}

// Huber: ρ(r) = ½ r² for r ≤ k, k r − ½ k² beyond; IRLS weight ψ(r)/r.
double
Loss(double r, double k)
{
  return (k <= 0 || r <= k) ? 0.5 * r * r : k * r - 0.5 * k * k;
}
double
IrlsWeight(double r, double k)
{
  return (k <= 0 || r <= k) ? 1.0 : k / r;
}

// The points' crossings at `pose`, each continued from its parameter in `from` (the last
// evaluation, whose point and tangent there serve Newton's first step) or, without one, from
// the point's own s. Given a cost to beat, it stops once the
// cost reaches it (the sum of non-negative terms, rounded, can only grow): that step is rejected.
void
Evaluate(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const RigidTransform & pose,
         const std::vector<LabelledPoint> & points, const Evaluation * from, double k, double costToBeat,
         Evaluation & e)
{
  e.valid = true;
  e.cost = 0.0;
  e.sumSquares = 0.0;
  e.fits.resize(points.size());
  e.x.resize(points.size());
  e.h.resize(points.size());
  e.plane.resize(points.size());
  e.planes.clear();
  int lastSlice = -1;
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const LabelledPoint &    p = points[i];
    const SliceObservation & slice = slices[p.slice];
    if (p.slice != lastSlice)
    {
      e.planes.push_back(PlaneInDevice(pose, slice.plane));
      lastSlice = p.slice;
    }
    e.plane[i] = static_cast<int>(e.planes.size()) - 1;
    CrossingFit & fit = e.fits[i];
    if (from)
    {
      e.x[i] = from->x[i];
      e.h[i] = from->h[i];
    }
    if (!PredictCrossing(pattern.Curve(p.fiducial),
                         pose,
                         slice.plane,
                         e.planes.back(),
                         slice.points[p.point].position,
                         from ? from->fits[i].s : p.s,
                         fit,
                         e.x[i],
                         e.h[i],
                         from != nullptr))
    {
      e.valid = false;
      return;
    }
    const double w = Weight(slices, p), r = fit.residual.norm();
    e.cost += w * Loss(r, k);
    e.sumSquares += w * r * r;
    if (e.cost >= costToBeat)
    {
      return;
    }
  }
}

// The Jacobians of a kept evaluation.
void
AddJacobians(Evaluation & e)
{
  for (std::size_t i = 0; i < e.fits.size(); ++i)
  {
    e.fits[i].jacobian = CrossingJacobian(e.planes[e.plane[i]], e.x[i], e.h[i]);
  }
}

// The spread of the points about their centre (at least 1 mm): it turns rotation steps into
// millimetres.
double
PointSpread(const std::vector<CrossingFit> & fits)
{
  Vector3 centre = Vector3::Zero();
  for (const CrossingFit & f : fits)
  {
    centre += f.imagePoint / static_cast<double>(fits.size());
  }
  double spread = 1.0;
  for (const CrossingFit & f : fits)
  {
    spread = std::max(spread, (f.imagePoint - centre).norm());
  }
  return spread;
}

// The Gauss–Newton normal equations H = Σ w JᵀJ, g = Σ w Jᵀr at an evaluation, w the point's
// weight times its IRLS weight.
void
NormalEquations(const Evaluation & e, const std::vector<SliceObservation> & slices,
                const std::vector<LabelledPoint> & points, double k, Matrix6 & H, Vector6 & g)
{
  H = Matrix6::Zero();
  g = Vector6::Zero();
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const CrossingFit & f = e.fits[i];
    const double        w = Weight(slices, points[i]) * IrlsWeight(f.residual.norm(), k);
    H += w * f.jacobian.transpose() * f.jacobian;
    g += w * f.jacobian.transpose() * f.residual;
  }
}

// MINPACK's gtol: the residual is orthogonal to the columns of J (scaled by their norms).
double
GradientCosine(const Matrix6 & H, const Vector6 & g, double cost)
{
  double cosine = 0.0;
  for (int c = 0; c < 6; ++c)
  {
    if (H(c, c) > 0)
    {
      cosine = std::max(cosine, std::abs(g(c)) / std::sqrt(H(c, c) * std::max(2 * cost, 1e-300)));
    }
  }
  return cosine;
}

enum class StepOutcome
{
  Lowered,           ///< the cost went down: iterate on
  LoweredToRounding, ///< the cost went down at its rounding level: the minimum is reached
  NoLowerStep        ///< no step lowers the cost, or the step is below the step tolerance
};

// The problem RefinePose works on and its Levenberg–Marquardt damping.
struct RefinementProblem
{
  const FiducialPattern &               pattern;
  const std::vector<SliceObservation> & slices;
  std::vector<LabelledPoint> &          points;
  const RefinementOptions &             options;
  double                                spread;
  double                                lambda;
};

// One Levenberg–Marquardt step from `current` at `pose`: the damping raised until a step lowers
// the cost; a step taken moves `pose`, `current` (with its Jacobians) and the points' s.
StepOutcome
DampedStep(RefinementProblem & problem, const Matrix6 & H, const Vector6 & g, RigidTransform & pose,
           Evaluation & current, Evaluation & next)
{
  const RefinementOptions & options = problem.options;
  double &                  lambda = problem.lambda;
  while (lambda < 1e16)
  {
    Matrix6 A = H;
    A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12 * H.diagonal().maxCoeff());
    const Vector6 delta = A.ldlt().solve(-g);
    const double  stepSize = delta.tail<3>().norm() + problem.spread * delta.head<3>().norm();
    if (!delta.allFinite())
    {
      lambda *= 10;
      continue;
    }
    if (stepSize <= options.stepTolerance * problem.spread)
    {
      return StepOutcome::NoLowerStep;
    }
    const RigidTransform trial = PerturbPose(pose, delta);
    Evaluate(
      problem.pattern, problem.slices, trial, problem.points, &current, options.huberThreshold, current.cost, next);
    if (next.valid && next.cost < current.cost)
    {
      // A decrease at the rounding level of the cost: the minimum is reached.
      const bool atRounding = current.cost - next.cost <= 1e-15 * current.cost;
      pose = trial;
      std::swap(current, next);
      AddJacobians(current);
      for (std::size_t i = 0; i < problem.points.size(); ++i)
      {
        problem.points[i].s = current.fits[i].s;
      }
      lambda = std::max(1e-12, lambda / 10);
      return atRounding ? StepOutcome::LoweredToRounding : StepOutcome::Lowered;
    }
    lambda *= 10;
  }
  return StepOutcome::NoLowerStep;
}

// The result at the final evaluation: its cost, residuals and the information Σ w JᵀJ.
void
FillResult(const Evaluation & e, const std::vector<SliceObservation> & slices, std::vector<LabelledPoint> & points,
           RefinementResult & out)
{
  out.cost = e.cost;
  out.sumSquares = e.sumSquares;
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const CrossingFit & f = e.fits[i];
    out.residuals.push_back(f.residual);
    out.information += Weight(slices, points[i]) * f.jacobian.transpose() * f.jacobian;
    points[i].s = f.s;
  }
}
} // namespace

RefinementResult
RefinePose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const RigidTransform & start,
           std::vector<LabelledPoint> & points, const RefinementOptions & options)
{
  RefinementResult out;
  out.deviceFromImage = start;
  const double k = options.huberThreshold;
  Evaluation   current, next;
  Evaluate(pattern, slices, start, points, nullptr, k, std::numeric_limits<double>::infinity(), current);
  if (!current.valid || points.empty())
  {
    return out;
  }
  AddJacobians(current);
  out.valid = true;
  RefinementProblem problem{ pattern, slices, points, options, PointSpread(current.fits), 1e-6 };
  int               it = 0;
  Matrix6           H;
  Vector6           g;
  while (it < options.maxIterations)
  {
    NormalEquations(current, slices, points, k, H, g);
    if (GradientCosine(H, g, current.cost) <= options.gradientTolerance || current.cost == 0.0)
    {
      out.converged = true;
      break;
    }
    const StepOutcome step = DampedStep(problem, H, g, out.deviceFromImage, current, next);
    if (step != StepOutcome::NoLowerStep)
    {
      ++it;
    }
    if (step != StepOutcome::Lowered)
    {
      // No step can lower the cost any more: at the minimum to rounding.
      out.converged = true;
      break;
    }
  }
  out.iterations = it;
  FillResult(current, slices, points, out);
  return out;
}

} // namespace cfr
