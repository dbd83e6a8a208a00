/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPoseAssessment.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace cfr
{
namespace
{
std::string
Millimetres(double x)
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << x << " mm";
  return out.str();
}

// The model's error as the pose's: covariance and predicted TRE from noise and model error.
void
FoldModelError(const ModelError & m, const SolverOptions & options, PoseResult & result)
{
  if (m.noiseExplainsResidual || !m.hasCovariance)
  {
    return;
  }
  result.hasCovariance = true;
  result.covariance = m.noiseCovariance + m.modelCovariance;
  result.predictedTRE.clear();
  for (const Vector3 & x : options.targets)
  {
    result.predictedTRE.push_back(TargetErrorRMS(result.covariance, x));
  }
}

// The largest predicted TRE over the frame's box corners and the targets (0 without a covariance).
double
LargestPredictedTRE(const PoseResult & result, const std::vector<Vector3> & where)
{
  double most = 0.0;
  for (const Vector3 & x : where)
  {
    most = result.hasCovariance ? std::max(most, TargetErrorRMS(result.covariance, x)) : 0.0;
  }
  return most;
}

// The verdict's findings beyond its tests, each warning in words.
void
AddWarnings(const PoseResult & result, Verdict & v)
{
  const ModelError & m = result.errorModel;
  v.withinTolerance = !m.estimated || m.withinTolerance;
  v.splitConsistent = !result.split.computed || !result.split.warning;
  if (!v.withinTolerance)
  {
    std::ostringstream out;
    out << std::setprecision(3) << "the residual (rms " << m.residualRms << " mm per axis) exceeds the noise ("
        << m.noiseSigma << " mm, from the " << m.noiseSource << ") and the pattern's tolerance (" << m.toleranceRms
        << " mm): systematic " << m.systematicRms
        << " mm per axis; the frame or the scanner's geometry is not as the pattern says (predicted TRE includes it)";
    v.warnings.push_back(out.str());
  }
  if (!v.splitConsistent)
  {
    v.warnings.push_back(result.split.message);
  }
  if (result.scale.warning)
  {
    v.warnings.push_back(result.scale.message);
  }
}

// A pose refused as not fitting whose residual the fitted scale accounts for: say so.
void
NameTheScale(const PoseResult & result, std::string & message)
{
  const Verdict &    v = result.verdict;
  const ScaleCheck & c = result.scale;
  if (result.status != PoseStatus::PatternMismatch || !c.warning || !v.explainsFrame || !v.significant ||
      v.residualConsistent || !(v.expectedSigma > 0))
  {
    return;
  }
  const double chi = c.fittedRms * c.fittedRms * v.pointsExplained / (v.expectedSigma * v.expectedSigma);
  if (chi > v.residualBound)
  {
    return;
  }
  std::ostringstream out;
  out << "the image's scale does not match the frame: the rigid fit leaves rms " << Millimetres(result.rmsResidual)
      << ", with the scale fitted " << Millimetres(c.fittedRms) << "; " << c.message;
  message = out.str();
}
} // namespace

void
AssessPose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
           const std::vector<LabelledPoint> & points, const std::vector<Vector2> & residuals,
           const NoiseEstimate & noise, double fitSigma, const SolverOptions & options, PoseResult & result)
{
  const RigidTransform & pose = result.deviceFromImage;
  result.scale = CheckScale(pattern, slices, pose, points, options.noiseSigma, options.scaleTolerance);
  result.errorModel = EstimateModelError(
    pattern, slices, pose, points, residuals, noise, fitSigma, options.targets, options.verdict.residualFalseRejection);
  // The scale is held against the fit's own error bar: the model error it causes must not hide it.
  std::vector<Vector3> where = PatternBoxCorners(pattern);
  where.insert(where.end(), options.targets.begin(), options.targets.end());
  if (result.hasCovariance)
  {
    JudgeScaleInMillimetres(result.scale, pattern, slices, pose, points, where, LargestPredictedTRE(result, where));
  }
  FoldModelError(result.errorModel, options, result);
  if (result.errorModel.estimated)
  {
    result.split = RunSplitTest(pattern, slices, pose, points, TermsOf(result.errorModel, pattern, points), fitSigma);
  }
  if (result.verdict.judged)
  {
    AddWarnings(result, result.verdict);
    NameTheScale(result, result.message);
  }
}

} // namespace cfr
