/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrOrientationChoice.h"

#include "cfrCramerRao.h"
#include "cfrPoseAssessment.h"
#include "cfrPoseRefinement.h"
#include "cfrScaleCheck.h"
#include "cfrVerdict.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace cfr
{
Vector3
AnatomicalDirection(const std::string & name)
{
  if (name == "left")
    return Vector3::UnitX();
  if (name == "right")
    return -Vector3::UnitX();
  if (name == "posterior")
    return Vector3::UnitY();
  if (name == "anterior")
    return -Vector3::UnitY();
  if (name == "superior")
    return Vector3::UnitZ();
  if (name == "inferior")
    return -Vector3::UnitZ();
  throw std::invalid_argument("unknown direction \"" + name +
                              "\"; choose left, right, anterior, posterior, superior or inferior");
}

OrientationHint
FacingHint(const FiducialPattern & pattern, const std::string & text)
{
  const std::size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0)
  {
    throw std::invalid_argument("\"" + text + "\" is not <fiducial>=<direction> (e.g. " +
                                (pattern.size() ? pattern.GetFiducials()[0].name : std::string("x")) + "=anterior)");
  }
  const std::string name = text.substr(0, equals);
  OrientationHint   hint;
  hint.imageDirection = AnatomicalDirection(text.substr(equals + 1));
  const bool        negative = name[0] == '-';
  const std::string axis = negative || name[0] == '+' ? name.substr(1) : name;
  const int         f = pattern.IndexOf(name);
  if (f < 0 && (axis == "x" || axis == "y" || axis == "z"))
  {
    hint.deviceAxis = Vector3::Unit(axis[0] - 'x') * (negative ? -1.0 : 1.0);
    return hint;
  }
  if (f < 0)
  {
    std::string names;
    for (const Fiducial & x : pattern.GetFiducials())
    {
      names += (names.empty() ? "" : ", ") + x.name;
    }
    throw std::invalid_argument("\"" + name + "\" is no fiducial of pattern \"" + pattern.GetName() +
                                "\" nor a device axis (x, y, z, -x, ...); its fiducials are " + names);
  }
  Vector3 centre = Vector3::Zero();
  for (std::size_t i = 0; i < pattern.size(); ++i)
  {
    centre += pattern.Curve(i).Position(pattern.Curve(i).MidParameter()) / static_cast<double>(pattern.size());
  }
  hint.deviceAxis = pattern.Curve(f).Position(pattern.Curve(f).MidParameter()) - centre;
  if (!(hint.deviceAxis.norm() > 1e-6))
  {
    throw std::invalid_argument("fiducial \"" + name + "\" lies at the pattern's centre: it faces no way");
  }
  return hint;
}

namespace
{
// The poses that meet every hint: each device axis within 60° of its image direction.
std::vector<std::size_t>
FacingPoses(const std::vector<RigidTransform> & poses, const std::vector<OrientationHint> & hints)
{
  std::vector<std::size_t> facing;
  for (std::size_t i = 0; i < poses.size(); ++i)
  {
    // The device axis in the image: image_from_device's rotation is deviceFromImage.R transposed.
    if (std::all_of(hints.begin(), hints.end(), [&](const OrientationHint & h) {
          return (poses[i].R.transpose() * h.deviceAxis).normalized().dot(h.imageDirection.normalized()) > 0.5;
        }))
    {
      facing.push_back(i);
    }
  }
  return facing;
}

// The points the solver used, relabelled by their nearest crossings at `pose` (one to one per
// slice, within `gate`).
std::vector<LabelledPoint>
RelabelAtPose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const PoseResult & result,
              const RigidTransform & pose, double gate)
{
  std::vector<LabelledPoint> points;
  for (std::size_t k = 0; k < slices.size() && k < result.slices.size(); ++k)
  {
    if (!result.slices[k].used)
    {
      continue;
    }
    const std::vector<Crossing> crossings = ComputeCrossings(pattern, pose, slices[k].plane);
    std::vector<char>           taken(crossings.size(), 0);
    for (std::size_t p = 0; p < slices[k].points.size(); ++p)
    {
      if (p >= result.slices[k].labels.size() || result.slices[k].labels[p] < 0)
      {
        continue;
      }
      double      best = gate;
      std::size_t bestCrossing = crossings.size();
      for (std::size_t c = 0; c < crossings.size(); ++c)
      {
        const double d = (crossings[c].imagePoint - slices[k].points[p].position).norm();
        if (!taken[c] && d < best)
        {
          best = d;
          bestCrossing = c;
        }
      }
      if (bestCrossing < crossings.size())
      {
        taken[bestCrossing] = 1;
        LabelledPoint lp;
        lp.slice = static_cast<int>(k);
        lp.point = static_cast<int>(p);
        lp.fiducial = crossings[bestCrossing].fiducial;
        lp.s = crossings[bestCrossing].parameter;
        points.push_back(lp);
      }
    }
  }
  return points;
}

// The refined pose over the relabelled points as a result: labels, residuals, noise, covariance
// and predicted TRE (the status and message are the caller's).
PoseResult
ResultAtPose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const PoseResult & result,
             const RigidTransform & start, const std::vector<LabelledPoint> & points, const RefinementResult & refined,
             const SolverOptions & options)
{
  PoseResult chosen;
  chosen.algorithm = result.algorithm;
  chosen.iterations = result.iterations + refined.iterations;
  chosen.deviceFromImage = refined.valid ? refined.deviceFromImage : start;
  chosen.slices.resize(slices.size());
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    chosen.slices[k].labels.assign(slices[k].points.size(), -1);
    chosen.slices[k].status = k < result.slices.size() ? result.slices[k].status : std::string("not used");
  }
  for (const LabelledPoint & p : points)
  {
    chosen.slices[p.slice].labels[p.point] = p.fiducial;
    chosen.slices[p.slice].used = true;
  }
  ComputeResiduals(pattern, slices, chosen);
  const int n = static_cast<int>(points.size());
  chosen.noiseSigma =
    options.noiseSigma > 0 ? options.noiseSigma : (2 * n > 6 ? std::sqrt(refined.sumSquares / (2 * n - 6)) : 0.0);
  chosen.hasCovariance = refined.valid && chosen.noiseSigma > 0 &&
                         CovarianceFromInformation(refined.information, chosen.noiseSigma, chosen.covariance);
  if (chosen.hasCovariance)
  {
    for (const Vector3 & x : options.targets)
    {
      chosen.predictedTRE.push_back(TargetErrorRMS(chosen.covariance, x));
    }
  }
  return chosen;
}

// The pose facing the given way (poses[facing]) judged as the solver's own would be: it must
// pass too, else PatternMismatch; its scale checked. Returns what the message adds.
std::string
JudgeChosen(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const PoseResult & result,
            std::size_t facing, const std::vector<LabelledPoint> & points, const RefinementResult & refined,
            const SolverOptions & options, PoseResult & chosen)
{
  const std::size_t alternative = facing - 1;
  const Verdict &   before =
    alternative < result.alternativeFits.size() && result.alternativeFits[alternative].verdict.judged
        ? result.alternativeFits[alternative].verdict
        : result.verdict;
  const double verdictGate =
    options.outlierDistance > 0 ? options.outlierDistance : std::max(pattern.GetTubeDiameter(), 6 * options.noiseSigma);
  Verdict v = JudgePose(pattern,
                        slices,
                        chosen.deviceFromImage,
                        points,
                        refined.residuals,
                        {},
                        verdictGate,
                        before.expectedSigma,
                        before.expectedSigmaSource,
                        options.verdict);
  v.tracksSplit = before.tracksSplit; // the tracks are the solver's: as it judged them at this pose
  v.tracksUnexplained = before.tracksUnexplained;
  v.explainsFrame = v.explainsFrame && v.tracksSplit == 0;
  chosen.verdict = v;
  AssessPose(pattern, slices, points, refined.residuals, result.errorModel.tracks, chosen.noiseSigma, options, chosen);
  std::ostringstream message;
  if (!v.Passed())
  {
    chosen.status = PoseStatus::PatternMismatch;
    message << "; but that pose does not fit: rms residual " << chosen.rmsResidual << " mm where "
            << v.expectedSigma * std::sqrt(2.0) << " mm is expected, " << v.crossingsFound << " of "
            << v.crossingsPredicted << " predicted crossings found"
            << (v.significant ? "" : ", a match no better than chance")
            << " — is the pattern, or the direction given for the frame, right?";
  }
  return message.str();
}
} // namespace

PoseResult
ChooseOrientation(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                  const PoseResult & result, const Vector3 & deviceAxis, const Vector3 & imageDirection,
                  const SolverOptions & options)
{
  return ChooseOrientation(pattern, slices, result, { OrientationHint{ deviceAxis, imageDirection } }, options);
}

PoseResult
ChooseOrientation(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                  const PoseResult & result, const std::vector<OrientationHint> & hints, const SolverOptions & options)
{
  if (result.status != PoseStatus::Ambiguous || hints.empty())
  {
    return result;
  }
  std::vector<RigidTransform> poses{ result.deviceFromImage };
  poses.insert(poses.end(), result.alternatives.begin(), result.alternatives.end());
  const std::vector<std::size_t> facing = FacingPoses(poses, hints);
  if (facing.size() != 1)
  {
    PoseResult unchanged = result;
    unchanged.message +=
      "; " + std::to_string(facing.size()) + " of the " + std::to_string(poses.size()) +
      " poses face the given direction" + (hints.size() > 1 ? "s" : "") + ", so it does not decide between them" +
      (facing.empty() ? ": is the direction given right?" : ": give one more (which way a named fiducial faces)");
    return unchanged;
  }
  if (facing.front() == 0)
  {
    PoseResult chosen = result;
    chosen.status = PoseStatus::Converged;
    chosen.alternatives.clear();
    chosen.message += "; the other pose(s) face the other way and were set aside";
    return chosen;
  }

  // The alternative: relabel the points the solver used by their nearest crossings there.
  const RigidTransform start = poses[facing.front()];
  const double gate = options.outlierDistance > 0 ? options.outlierDistance : std::max(1.0, pattern.GetTubeDiameter());
  std::vector<LabelledPoint> points = RelabelAtPose(pattern, slices, result, start, gate);
  RefinementOptions          refinementOptions;
  refinementOptions.maxIterations = 100;
  const RefinementResult refined = RefinePose(pattern, slices, start, points, refinementOptions);

  PoseResult         chosen = ResultAtPose(pattern, slices, result, start, points, refined, options);
  const int          n = static_cast<int>(points.size());
  std::ostringstream message;
  message << "the pose facing the given direction (of " << poses.size() << " that fit equally well), " << n
          << " points relabelled and refined; rms residual " << chosen.rmsResidual << " mm";
  chosen.status = refined.valid && refined.converged && n >= 4 ? PoseStatus::Converged : PoseStatus::Failed;
  if (chosen.status != PoseStatus::Converged)
  {
    message << "; the refinement at that pose did not converge";
  }
  chosen.search = result.search;
  if (result.verdict.judged && chosen.status == PoseStatus::Converged)
  {
    message << JudgeChosen(pattern, slices, result, facing.front(), points, refined, options, chosen);
  }
  chosen.message = message.str();
  return chosen;
}

} // namespace cfr
