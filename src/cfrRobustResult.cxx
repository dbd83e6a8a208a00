/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobustResult.h"

#include "cfrRobustTwins.h"

#include "cfrCramerRao.h"
#include "cfrScaleCheck.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace cfr
{
namespace robust
{
namespace
{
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

// Why a slice none of whose points the pose explains was dropped.
std::string
DroppedBecause(const FiducialPattern & pattern, const SliceObservation & slice, const RigidTransform & pose,
               double gate)
{
  std::ostringstream why;
  if (slice.points.empty())
  {
    why << "dropped: the slice has no points";
  }
  else if (ComputeCrossings(pattern, pose, slice.plane).empty())
  {
    why << "dropped: at the pose found no fiducial crosses this slice, yet it has " << slice.points.size()
        << " point(s)";
  }
  else
  {
    why << "dropped: none of its " << slice.points.size() << " point(s) lies within " << gate
        << " mm of a predicted crossing (the slice fits no pose hypothesis)";
  }
  return why.str();
}

// The residuals of the model that was fitted (a crossing continued past a fiducial's end
// included), in the meaning of ComputeResiduals: in-plane distance to the crossing; per slice
// and over all points used.
void
FillResiduals(const std::vector<SliceObservation> & slices, const Explanation & e, PoseResult & result)
{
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

// The result's slices: each point's label and residual, each slice's use or why it was dropped.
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
    sr.status = sr.used ? std::string("used") : DroppedBecause(pattern, slices[k], e.deviceFromImage, gate);
  }
  FillResiduals(slices, e, result);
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
PredictTRE(const SearchData & s, const Explanation & e, Matrix6 & covariance, std::vector<double> & tre)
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

// Another explanation as an alternative of the result: its pose, fit, predicted TRE and verdict.
AlternativePose
Alternative(const SearchData & s, const Explanation & other)
{
  AlternativePose a;
  a.deviceFromImage = other.deviceFromImage;
  a.pointsUsed = static_cast<int>(other.points.size());
  a.sumSquares = other.refinement.sumSquares;
  a.rmsResidual = other.points.empty() ? 0.0 : std::sqrt(other.refinement.sumSquares / other.points.size());
  a.hasCovariance = PredictTRE(s, other, a.covariance, a.predictedTRE);
  a.verdict = other.verdict;
  return a;
}

std::string
Millimetres(double x)
{
  std::ostringstream out; // to the micrometre: a residual of 1e-13 mm (3 points fit exactly) reads 0
  out << std::setprecision(x < 0.1 ? 2 : 3) << (std::abs(x) < 5e-4 ? 0.0 : x) << " mm";
  return out.str();
}
} // namespace

// Step 3: the best explanation as a result: its pose, slices, covariance and predicted TRE, and
// the other explanations with as many points that fit it about as well, or that fit the points
// better but were ranked behind it (DemotedButBetter): the alternatives.
PoseResult
Report(const SearchData & s, const std::vector<Explanation> & explanations)
{
  const Explanation & best = explanations.front();
  PoseResult          result;
  result.algorithm = Algorithm::Robust;
  result.deviceFromImage = best.deviceFromImage;
  result.iterations = best.refinement.iterations;
  result.noiseSigma = best.sigma;
  FillSlices(s.pattern, s.slices, best, s.gate, result);
  for (std::size_t i = 1; i < explanations.size(); ++i)
  {
    const Explanation & other = explanations[i];
    const bool          listed =
      std::any_of(result.alternativeFits.begin(), result.alternativeFits.end(), [&](const AlternativePose & a) {
        const auto x = std::find_if(explanations.begin(), explanations.end(), [&](const Explanation & y) {
          return SamePose(y.deviceFromImage, a.deviceFromImage);
        });
        return WithinUncertainty(*x, other.deviceFromImage);
      });
    if (!listed && ((EquallyGood(best, other) && (other.verdict.explainsFrame || !best.verdict.explainsFrame)) ||
                    DemotedButBetter(best, other)))
    {
      result.alternatives.push_back(other.deviceFromImage);
      result.alternativeFits.push_back(Alternative(s, other));
    }
  }
  for (const Explanation & twin : SymmetryTwins(s, explanations))
  {
    if (std::none_of(result.alternatives.begin(), result.alternatives.end(), [&](const RigidTransform & a) {
          return PlaceFiducialsAlike(s.pattern, a, twin.deviceFromImage, s.pattern.GetTubeDiameter());
        }))
    {
      result.alternatives.push_back(twin.deviceFromImage);
      result.alternativeFits.push_back(Alternative(s, twin));
    }
  }
  result.hasCovariance = PredictTRE(s, best, result.covariance, result.predictedTRE);
  return result;
}


namespace
{
// No frame: nothing beyond chance, or a pose that finds under a quarter of the crossings it
// predicts (blobs of one object in neighbouring slices are not independent points, so a few
// chance tracks can look significant); and no frame-like tracks left over.
bool
NoFrame(const Verdict & v)
{
  return (!v.significant || v.crossingsFound < 0.25 * v.crossingsPredicted) && v.tracksUnexplained < 3;
}

// How much of the slices the pose explains, for the messages.
std::string
FitSummary(const SearchData & s, const Explanation & best, const PoseResult & result)
{
  const int slicesUsed = static_cast<int>(
    std::count_if(result.slices.begin(), result.slices.end(), [](const SliceResult & r) { return r.used; }));
  std::ostringstream fit;
  fit << best.points.size() << " of " << CountPoints(s.slices) << " points matched in " << slicesUsed << " of "
      << s.slices.size() << " slices; rms residual " << result.rmsResidual << " mm";
  return fit.str();
}

// BudgetSpent: the search did not run to its end, so no pose is trusted.
std::string
BudgetSpentMessage(const SearchBudget & budget, const Verdict & v, const std::string & fit)
{
  std::ostringstream msg;
  msg << "the search stopped on " << budget.Why() << " before it could end (" << budget.Used()
      << " hypotheses tried); ";
  if (v.Passed())
  {
    msg << "the best pose so far (" << fit << ") is not trusted: other poses were not all tried";
  }
  else
  {
    msg << "nothing found so far explains the points as the frame would (best: " << fit
        << "): the slices may not hold the frame, or hold too many other blobs";
  }
  return msg.str();
}

// NoFrame: what the best placement explains, and that it is no more than chance.
std::string
NoFrameMessage(const Verdict & v, int used, int total, double rmsResidual)
{
  std::ostringstream msg;
  msg << "no frame found: the best placement of the pattern explains " << used << " of " << total << " points (rms "
      << Millimetres(rmsResidual) << "), ";
  if (v.significant)
  {
    msg << v.crossingsFound << " of the " << v.crossingsPredicted << " crossings it predicts";
  }
  else
  {
    msg << "no more than chance would (number of false alarms 10^" << std::setprecision(3) << v.log10FalseAlarms << ")";
  }
  return msg.str();
}

// PatternMismatch: which of the verdict's tests the pose failed.
std::string
MismatchMessage(const Verdict & v, int used, int total, double rmsResidual)
{
  std::ostringstream msg;
  msg << "the pattern does not fit: rms residual " << Millimetres(rmsResidual) << " where "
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
  return msg.str();
}

// A pose that passed the verdict: NotConverged at the iteration limit, Ambiguous with
// alternatives, else Converged; the message says which.
std::string
DecidePassed(const SearchData & s, const Explanation & best, const std::string & fit, PoseResult & result)
{
  std::ostringstream msg;
  msg << fit;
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
  return msg.str();
}
} // namespace

void
Decide(const SearchData & s, const SearchBudget & budget, const Explanation & best, PoseResult & result)
{
  const int  used = static_cast<int>(best.points.size());
  const int  total = CountPoints(s.slices);
  const bool noFrame = NoFrame(best.verdict);
  Matrix6    unit;
  if (used >= 4 && !noFrame && !CovarianceFromInformation(best.refinement.information, 1.0, unit))
  {
    result.status = PoseStatus::UnderDetermined;
    result.message =
      "the points do not fix all six pose parameters (collinear points, or slices parallel to the fiducials)";
    return;
  }
  const Verdict &   v = result.verdict = best.verdict;
  const std::string fit = FitSummary(s, best, result);
  if (budget.Spent())
  {
    result.status = PoseStatus::BudgetSpent;
    result.message = BudgetSpentMessage(budget, v, fit);
  }
  else if (noFrame)
  {
    result.status = PoseStatus::NoFrame;
    result.message = NoFrameMessage(v, used, total, result.rmsResidual);
  }
  else if (!v.Passed())
  {
    result.status = PoseStatus::PatternMismatch;
    result.message = MismatchMessage(v, used, total, result.rmsResidual);
  }
  else
  {
    result.message = DecidePassed(s, best, fit, result);
  }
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

} // namespace robust
} // namespace cfr
