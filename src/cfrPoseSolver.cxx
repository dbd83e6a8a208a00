/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPoseSolver.h"

#include "cfrCrossingModel.h"
#include "cfrEnumNames.h"
#include "cfrPaperAlgorithms.h"
#include "cfrRobustSolver.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace cfr
{
namespace
{
constexpr EnumNames<PoseStatus, 8> PoseStatusNames{ { { PoseStatus::Converged, "converged" },
                                                      { PoseStatus::NotConverged, "not-converged" },
                                                      { PoseStatus::Ambiguous, "ambiguous" },
                                                      { PoseStatus::UnderDetermined, "under-determined" },
                                                      { PoseStatus::NoFrame, "no-frame" },
                                                      { PoseStatus::PatternMismatch, "does-not-fit" },
                                                      { PoseStatus::BudgetSpent, "budget-spent" },
                                                      { PoseStatus::Failed, "failed" } } };
// "distance" and "joint": the paper's own names, accepted as aliases.
constexpr EnumNames<Algorithm, 5> AlgorithmNames{ { { Algorithm::Robust, "robust" },
                                                    { Algorithm::PaperDistance, "paper1" },
                                                    { Algorithm::PaperJoint, "paper2" },
                                                    { Algorithm::PaperDistance, "distance" },
                                                    { Algorithm::PaperJoint, "joint" } } };
} // namespace

const char *
ToString(PoseStatus status)
{
  return NameOf(PoseStatusNames, status, "failed");
}

const char *
ToString(Algorithm algorithm)
{
  return NameOf(AlgorithmNames, algorithm, "robust");
}

Algorithm
AlgorithmFromString(const std::string & name)
{
  if (const auto algorithm = ValueOf(AlgorithmNames, name))
  {
    return *algorithm;
  }
  throw std::invalid_argument("unknown algorithm \"" + name + "\"; choose " + NamesOf(AlgorithmNames));
}

PoseResult
SolvePose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const SolverOptions & options)
{
  for (const SliceObservation & slice : slices)
  {
    const ImagePlane & p = slice.plane;
    if (std::abs(p.u.norm() - 1) > 1e-6 || std::abs(p.v.norm() - 1) > 1e-6 || std::abs(p.u.dot(p.v)) > 1e-6)
    {
      throw std::invalid_argument("SolvePose: a slice's plane axes u, v must be orthonormal");
    }
  }
  if (options.algorithm == Algorithm::Robust)
  {
    return SolveRobust(pattern, slices, options);
  }
  const auto paper = [&](const std::vector<SliceObservation> & s, const SolverOptions & o) {
    return options.algorithm == Algorithm::PaperDistance ? SolvePaperDistance(pattern, s, o)
                                                         : SolvePaperJoint(pattern, s, o);
  };
  if (options.start != StartingPoint::Robust)
  {
    return paper(slices, options);
  }
  // The robust solver's labels and pose become the paper iteration's known correspondence and start.
  PoseResult start = SolveRobust(pattern, slices, options);
  if (start.status != PoseStatus::Converged)
  {
    start.algorithm = options.algorithm;
    start.message = "the robust start failed: " + start.message;
    return start;
  }
  std::vector<SliceObservation> labelled = slices;
  for (std::size_t k = 0; k < labelled.size() && k < start.slices.size(); ++k)
  {
    for (std::size_t p = 0; p < labelled[k].points.size() && p < start.slices[k].labels.size(); ++p)
    {
      labelled[k].points[p].label = start.slices[k].labels[p];
    }
  }
  SolverOptions o = options;
  o.start = StartingPoint::Given;
  o.initialDeviceFromImage = start.deviceFromImage;
  return paper(labelled, o);
}

void
ComputeResiduals(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, PoseResult & result)
{
  const RigidTransform & T = result.deviceFromImage;
  double                 total = 0.0;
  int                    count = 0;
  result.slices.resize(slices.size());
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    SliceResult &            sr = result.slices[k];
    const SliceObservation & obs = slices[k];
    sr.index = static_cast<int>(k);
    sr.pointsFound = static_cast<int>(obs.points.size());
    sr.labels.resize(obs.points.size(), -1);
    sr.residuals.assign(obs.points.size(), std::numeric_limits<double>::quiet_NaN());
    // The robust solver fits crossings continued past a fiducial's end (at most two tube
    // diameters): the residuals count them as it does.
    const std::vector<Crossing> crossings = PredictCrossings(pattern, T, obs.plane, 2 * pattern.GetTubeDiameter());
    double                      sliceTotal = 0.0;
    int                         sliceCount = 0;
    for (std::size_t p = 0; p < obs.points.size(); ++p)
    {
      const int label = sr.labels[p];
      if (label < 0 || !sr.used)
      {
        continue;
      }
      double best = std::numeric_limits<double>::infinity();
      for (const Crossing & c : crossings)
      {
        best = c.fiducial == label ? std::min(best, (c.imagePoint - obs.points[p].position).norm()) : best;
      }
      if (std::isfinite(best))
      {
        sr.residuals[p] = best;
        sliceTotal += best * best;
        ++sliceCount;
      }
    }
    sr.pointsUsed = sliceCount;
    sr.rmsResidual = sliceCount ? std::sqrt(sliceTotal / sliceCount) : 0.0;
    total += sliceTotal;
    count += sliceCount;
  }
  result.rmsResidual = count ? std::sqrt(total / count) : 0.0;
}

} // namespace cfr
