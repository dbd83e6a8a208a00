/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRegistrationReport.h"

#include "cfrFileUtilities.h"

#include "cfrCrossingModel.h"
#include "cfrPointsFile.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace cfr
{
namespace
{
using Json = nlohmann::ordered_json;
constexpr double Pi = 3.14159265358979323846;

Json
MatrixJson(const Matrix4 & m)
{
  Json rows = Json::array();
  for (int r = 0; r < 4; ++r)
  {
    rows.push_back({ m(r, 0), m(r, 1), m(r, 2), m(r, 3) });
  }
  return rows;
}

Json
VectorJson(const Vector3 & v)
{
  return { v.x(), v.y(), v.z() };
}

// JSON has no NaN: a figure that does not exist is null.
Json
NumberOrNull(double v)
{
  return std::isfinite(v) ? Json(v) : Json(nullptr);
}

std::string
FiducialName(const FiducialPattern & pattern, int label)
{
  return label >= 0 && label < static_cast<int>(pattern.size()) ? pattern.GetFiducials()[label].name : std::string();
}

} // namespace

FitCounts
CountFit(const std::vector<SliceObservation> & slices, const PoseResult & result)
{
  FitCounts counts;
  counts.slicesFound = static_cast<int>(slices.size());
  for (const SliceObservation & s : slices)
  {
    counts.pointsFound += static_cast<int>(s.points.size());
  }
  for (const SliceResult & s : result.slices)
  {
    counts.pointsUsed += s.used ? s.pointsUsed : 0;
    counts.slicesUsed += s.used ? 1 : 0;
  }
  return counts;
}

double
PredictTargetError(const PoseResult & result, const Vector3 & deviceTarget)
{
  if (!result.hasCovariance)
  {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return TargetErrorRMS(result.covariance, deviceTarget);
}

RigidTransform
ImageFromRobot(const PoseResult & result, const RegistrationContext & context)
{
  const RigidTransform imageFromDevice = result.deviceFromImage.Inverse();
  return context.hasRobotFromDevice ? imageFromDevice * context.robotFromDevice.Inverse() : imageFromDevice;
}

namespace
{
// The report's parts, each adding its fields in the schema's order (docs/report-schema.md).

void
AddRunAndPattern(Json & report, const FiducialPattern & pattern, const PoseResult & result,
                 const RegistrationContext & context)
{
  report["schema"] = RegistrationReportSchema;
  report["tool"] = { { "name", context.tool }, { "version", context.toolVersion } };
  report["status"] = ToString(result.status);
  report["success"] = result.Succeeded();
  report["message"] = result.message;
  report["input"] = { { "path", context.input },
                      { "kind", context.inputKind },
                      { "series_uid", context.seriesUID },
                      { "warnings", context.inputWarnings } };
  Json fiducials = Json::array();
  for (const Fiducial & f : pattern.GetFiducials())
  {
    fiducials.push_back(f.name);
  }
  report["pattern"] = { { "name", pattern.GetName() },
                        { "source", context.patternSource.empty() ? pattern.GetName() : context.patternSource },
                        { "tube_diameter_mm", pattern.GetTubeDiameter() },
                        { "fiducials", fiducials } };
}

// Every direction of the pose; null without a pose.
void
AddTransforms(Json & report, const PoseResult & result, const RegistrationContext & context)
{
  const bool           ok = result.Succeeded();
  const RigidTransform deviceFromImage = result.deviceFromImage;
  const RigidTransform imageFromDevice = deviceFromImage.Inverse();
  const RigidTransform imageFromRobot = ImageFromRobot(result, context);
  report["frames"] = "image: DICOM patient space, LPS, mm; device: the pattern's frame, mm; robot: robot_from_device "
                     "applied to the device frame (the device frame when not given). A_from_B maps points of B to A: "
                     "x_A = M x_B, M 4x4 row-major.";
  report["image_from_device"] = ok ? MatrixJson(imageFromDevice.Matrix()) : Json(nullptr);
  report["device_from_image"] = ok ? MatrixJson(deviceFromImage.Matrix()) : Json(nullptr);
  report["robot_from_device"] =
    context.hasRobotFromDevice ? MatrixJson(context.robotFromDevice.Matrix()) : Json(nullptr);
  report["image_from_robot"] = ok ? MatrixJson(imageFromRobot.Matrix()) : Json(nullptr);
  report["robot_from_image"] = ok ? MatrixJson(imageFromRobot.Inverse().Matrix()) : Json(nullptr);
}

// The algorithm, the fit, the noise and the pose's covariance.
void
AddFit(Json & report, const PoseResult & result, const RegistrationContext & context)
{
  report["algorithm"] = { { "name", ToString(result.algorithm) }, { "iterations", result.iterations } };
  report["rms_residual_mm"] = result.Succeeded() ? Json(result.rmsResidual) : Json(nullptr);
  report["noise_sigma_mm"] = result.noiseSigma > 0 ? Json(result.noiseSigma) : Json(nullptr);
  report["noise_sigma_source"] = context.noiseSigmaGiven > 0 ? "given" : (result.noiseSigma > 0 ? "estimated" : "none");
  if (!result.hasCovariance)
  {
    report["covariance"] = nullptr;
    return;
  }
  Json cov = Json::array();
  for (int r = 0; r < 6; ++r)
  {
    Json row = Json::array();
    for (int c = 0; c < 6; ++c)
    {
      row.push_back(result.covariance(r, c));
    }
    cov.push_back(row);
  }
  report["covariance"] = { { "parameters",
                             "theta_x, theta_y, theta_z [rad], t_x, t_y, t_z [mm]: "
                             "device_from_image perturbed as x -> exp(matr(theta)) x + t" },
                           { "matrix", cov } };
}

// The robust solver's verdict, its scale check and what its search did (null when not judged).
void
AddVerdict(Json & report, const PoseResult & result)
{
  const Verdict & v = result.verdict;
  report["verdict"] = !v.judged ? Json(nullptr)
                                : Json{ { "passed", v.Passed() },
                                        { "expected_noise_sigma_mm", v.expectedSigma },
                                        { "expected_noise_source", v.expectedSigmaSource },
                                        { "residual_chi_square", v.residualChiSquare },
                                        { "residual_dof", v.residualDof },
                                        { "residual_bound", v.residualBound },
                                        { "residual_consistent", v.residualConsistent },
                                        { "crossings_predicted", v.crossingsPredicted },
                                        { "crossings_found", v.crossingsFound },
                                        { "points_explained", v.pointsExplained },
                                        { "points_total", v.pointsTotal },
                                        { "tracks_split", v.tracksSplit },
                                        { "tracks_unexplained", v.tracksUnexplained },
                                        { "explains_frame", v.explainsFrame },
                                        { "log10_false_alarms", NumberOrNull(v.log10FalseAlarms) },
                                        { "significant", v.significant },
                                        { "within_tolerance", v.withinTolerance },
                                        { "split_consistent", v.splitConsistent },
                                        { "warnings", v.warnings } };
  const ScaleCheck & c = result.scale;
  report["scale_check"] =
    !c.estimated ? Json(nullptr)
                 : Json{ { "scale", c.scale },
                         { "sigma", c.sigma },
                         { "in_plane", c.separate ? Json(c.inPlane) : Json(nullptr) },
                         { "in_plane_sigma", c.separate ? Json(c.inPlaneSigma) : Json(nullptr) },
                         { "through_plane", c.separate ? Json(c.throughPlane) : Json(nullptr) },
                         { "through_plane_sigma", c.separate ? Json(c.throughPlaneSigma) : Json(nullptr) },
                         { "tolerance", c.tolerance },
                         { "fitted_rms_mm", c.fittedRms },
                         { "judged_in_mm", c.inMillimetres },
                         { "box_effect_mm", c.boxEffect },
                         { "in_plane_effect_mm", c.separate ? Json(c.inPlaneEffect) : Json(nullptr) },
                         { "through_plane_effect_mm", c.separate ? Json(c.throughPlaneEffect) : Json(nullptr) },
                         { "reference_tre_mm", c.referenceTRE },
                         { "warning", c.warning },
                         { "message", c.message } };
  const SearchSummary & s = result.search;
  report["search"] = { { "hypotheses", s.hypotheses }, { "budget", s.budget },
                       { "seconds", s.seconds },       { "budget_spent", s.budgetSpent },
                       { "spent", s.spent },           { "tracks", s.tracks },
                       { "seed_slices", s.seeds },     { "across_slices", s.acrossSlices } };
}

// The residual's noise and model error (cfrErrorModel.h) and the split test (cfrSplitTest.h).
void
AddErrorModel(Json & report, const PoseResult & result)
{
  const ModelError & m = result.errorModel;
  report["error_model"] = !m.estimated ? Json(nullptr)
                                       : Json{ { "noise_sigma_mm", m.noiseSigma },
                                               { "noise_source", m.noiseSource },
                                               { "track_differences", m.tracks.differences },
                                               { "residual_rms_mm", m.residualRms },
                                               { "systematic_rms_mm", m.systematicRms },
                                               { "unstructured_sigma_mm", m.unstructuredSigma },
                                               { "random_sigma_mm", m.randomSigma },
                                               { "offset_sigma_mm", m.offsetSigma },
                                               { "trend_sigma", m.trendSigma },
                                               { "fiducials_fitted", m.fiducials },
                                               { "noise_explains_residual", m.noiseExplainsResidual },
                                               { "tolerance_rms_mm", m.toleranceRms },
                                               { "tolerance_chi_square", m.toleranceChiSquare },
                                               { "tolerance_dof", m.toleranceDof },
                                               { "tolerance_bound", m.toleranceBound },
                                               { "within_tolerance", m.withinTolerance },
                                               { "noise_tre_mm", m.noiseTRE },
                                               { "model_tre_mm", m.modelTRE } };
  const SplitTest & t = result.split;
  Json              splits = Json::array();
  for (const SplitHalves & h : t.splits)
  {
    splits.push_back({ { "halves", h.name },
                       { "computed", h.computed },
                       { "points", { h.points[0], h.points[1] } },
                       { "ratio", h.computed ? Json(h.ratio) : Json(nullptr) },
                       { "white_noise_ratio", h.computed ? Json(h.whiteRatio) : Json(nullptr) },
                       { "box_difference_mm", h.computed ? Json(h.boxDifference) : Json(nullptr) } });
  }
  report["split_test"] = !t.computed ? Json(nullptr)
                                     : Json{ { "limit", SplitTest::Limit },
                                             { "max_ratio", t.maxRatio },
                                             { "max_white_noise_ratio", t.maxWhiteRatio },
                                             { "max_box_difference_mm", t.maxBoxDifference },
                                             { "warning", t.warning },
                                             { "splits", splits },
                                             { "message", t.message } };
}

// One slice: its plane, its points with their labels and residuals, its fit.
Json
SliceJson(const FiducialPattern & pattern, std::size_t k, const SliceObservation & obs, const SliceResult * sr,
          const RegistrationContext & context)
{
  Json s;
  s["index"] = static_cast<int>(k);
  s["id"] = k < context.sliceIds.size() ? Json(context.sliceIds[k]) : Json(nullptr);
  s["image_slice_index"] =
    k < context.sliceIndices.size() && context.sliceIndices[k] >= 0 ? Json(context.sliceIndices[k]) : Json(nullptr);
  s["plane_origin_mm"] = VectorJson(obs.plane.origin);
  s["plane_normal"] = VectorJson(obs.plane.Normal());
  s["position_mm"] = obs.plane.origin.dot(obs.plane.Normal()); // along the normal: the slice's own position
  s["points_found"] = static_cast<int>(obs.points.size());
  s["points_used"] = sr && sr->used ? sr->pointsUsed : 0;
  Json labels = Json::array(), points = Json::array();
  for (std::size_t p = 0; p < obs.points.size(); ++p)
  {
    const int    label = sr && p < sr->labels.size() ? sr->labels[p] : -1;
    const double residual =
      sr && p < sr->residuals.size() ? sr->residuals[p] : std::numeric_limits<double>::quiet_NaN();
    const Json name = label >= 0 ? Json(FiducialName(pattern, label)) : Json(nullptr);
    labels.push_back(name);
    points.push_back({ { "position_mm", VectorJson(obs.points[p].position) },
                       { "label", name },
                       { "residual_mm", NumberOrNull(residual) } });
  }
  s["labels"] = labels;
  s["points"] = points;
  s["rms_residual_mm"] = sr && sr->used ? Json(sr->rmsResidual) : Json(nullptr);
  s["used"] = sr && sr->used;
  s["status"] = sr ? sr->status : std::string("not processed");
  return s;
}

void
AddSlices(Json & report, const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
          const PoseResult & result, const RegistrationContext & context)
{
  Json sliceArray = Json::array();
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    const SliceResult * sr = k < result.slices.size() ? &result.slices[k] : nullptr;
    sliceArray.push_back(SliceJson(pattern, k, slices[k], sr, context));
  }
  const FitCounts counts = CountFit(slices, result);
  report["points_found"] = counts.pointsFound;
  report["points_used"] = counts.pointsUsed;
  report["slices_found"] = counts.slicesFound;
  report["slices_used"] = counts.slicesUsed;
  report["slices"] = sliceArray;
}

// The targets in every frame and their predicted TRE.
void
AddTargets(Json & report, const PoseResult & result, const RegistrationContext & context)
{
  const RigidTransform imageFromRobot = ImageFromRobot(result, context);
  Json                 targets = Json::array(), tre = Json::array();
  for (const Vector3 & target : context.targets)
  {
    Json t;
    t["image_mm"] = VectorJson(target);
    if (result.Succeeded())
    {
      const Vector3 device = result.deviceFromImage(target);
      const double  e = PredictTargetError(result, device);
      t["device_mm"] = VectorJson(device);
      t["robot_mm"] = VectorJson(imageFromRobot.Inverse()(target));
      t["predicted_tre_mm"] = NumberOrNull(e);
      tre.push_back(NumberOrNull(e));
    }
    targets.push_back(t);
  }
  report["targets"] = targets;
  report["predicted_tre_mm"] = tre;
}

// The other poses of an ambiguous result, the region of interest, what was written, the time.
void
AddAlternativesAndOutputs(Json & report, const PoseResult & result, const RegistrationContext & context)
{
  Json alternatives = Json::array(), fits = Json::array();
  for (const RigidTransform & a : result.alternatives)
  {
    alternatives.push_back(MatrixJson(a.Matrix()));
  }
  report["alternatives_device_from_image"] = alternatives;
  // Ambiguous: every pose with its fit, the one the solver ranked first included.
  std::vector<AlternativePose> poses;
  if (result.status == PoseStatus::Ambiguous)
  {
    AlternativePose first;
    first.deviceFromImage = result.deviceFromImage;
    first.rmsResidual = result.rmsResidual;
    first.pointsUsed = CountFit(std::vector<SliceObservation>(), result).pointsUsed;
    first.hasCovariance = result.hasCovariance;
    first.covariance = result.covariance;
    first.verdict = result.verdict;
    poses.push_back(first);
    poses.insert(poses.end(), result.alternativeFits.begin(), result.alternativeFits.end());
  }
  for (const AlternativePose & a : poses)
  {
    Json tre = Json::array();
    for (const Vector3 & target : context.targets)
    {
      tre.push_back(a.hasCovariance ? NumberOrNull(TargetErrorRMS(a.covariance, a.deviceFromImage(target)))
                                    : Json(nullptr));
    }
    fits.push_back(
      { { "device_from_image", MatrixJson(a.deviceFromImage.Matrix()) },
        { "points_used", a.pointsUsed },
        { "rms_residual_mm", a.rmsResidual },
        { "predicted_tre_mm", tre },
        { "verdict_passed", a.verdict.judged ? Json(a.verdict.Passed()) : Json(nullptr) },
        { "crossings_found", a.verdict.judged ? Json(a.verdict.crossingsFound) : Json(nullptr) },
        { "crossings_predicted", a.verdict.judged ? Json(a.verdict.crossingsPredicted) : Json(nullptr) } });
  }
  report["alternatives"] = fits;
  Json axes = Json::array();
  for (int k = 0; k < 3; ++k)
  {
    axes.push_back(VectorJson(context.regionAxes.col(k)));
  }
  report["region_of_interest"] = context.hasRegionOfInterest ? Json{ { "center_mm", VectorJson(context.regionCenter) },
                                                                     { "radius_mm", VectorJson(context.regionRadius) },
                                                                     { "axes", axes } }
                                                             : Json(nullptr);
  Json outputs = Json::object();
  for (const auto & o : context.outputs)
  {
    outputs[o.first] = o.second;
  }
  outputs["qc_pictures"] = context.qcPictures;
  report["outputs"] = outputs;
  report["elapsed_seconds"] = context.elapsedSeconds;
}
// The best pose of a refused result, as the report and the summary show it: what it explains,
// and per fiducial its points and RMS residual (none when no hypothesis explained any point).
Json
RefusedPoseJson(const FiducialPattern & pattern, const PoseResult & result)
{
  std::vector<int>    points(pattern.size(), 0);
  std::vector<double> squares(pattern.size(), 0.0);
  int                 used = 0;
  for (const SliceResult & sr : result.slices)
  {
    for (std::size_t p = 0; p < sr.labels.size() && p < sr.residuals.size(); ++p)
    {
      const int label = sr.labels[p];
      if (label >= 0 && label < static_cast<int>(pattern.size()) && std::isfinite(sr.residuals[p]))
      {
        ++points[label];
        squares[label] += sr.residuals[p] * sr.residuals[p];
        ++used;
      }
    }
  }
  if (used == 0)
  {
    return nullptr;
  }
  Json fiducials = Json::array();
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    fiducials.push_back({ { "fiducial", FiducialName(pattern, static_cast<int>(f)) },
                          { "points_used", points[f] },
                          { "rms_residual_mm", points[f] ? Json(std::sqrt(squares[f] / points[f])) : Json(nullptr) } });
  }
  return { { "note", "refused: shown to judge the refusal, not for the robot" },
           { "device_from_image", MatrixJson(result.deviceFromImage.Matrix()) },
           { "points_used", used },
           { "rms_residual_mm", result.rmsResidual },
           { "fiducials", fiducials } };
}

// The rule behind a "no frame found" (exit 4), as docs/slicer.md states it.
const char *
RefusalRule(const std::string & status)
{
  if (status == "no-fiducials")
  {
    return "no candidate cross-section was detected (inside --roi, if given)";
  }
  if (status == "no-frame")
  {
    return "no frame: an image of fewer than 4 candidates, or a best placement that explains no more than chance "
           "or finds under a quarter of the crossings it predicts, with fewer than 3 tracks of blobs left "
           "unexplained";
  }
  return "";
}

// Why the tool refused the result, and the best pose it had; null when it did not refuse.
void
AddRefusal(Json & report, const FiducialPattern & pattern, const PoseResult & result,
           const RegistrationContext & context)
{
  const RegistrationRefusal & r = context.refusal;
  report["refusal"] = r.exitCode == 0 ? Json(nullptr)
                                      : Json{ { "exit_code", r.exitCode },
                                              { "status", r.status },
                                              { "reason", r.reason },
                                              { "rule", RefusalRule(r.status) },
                                              { "search_end", ToString(result.search.end) },
                                              { "search_spent", result.search.spent },
                                              { "best_pose", RefusedPoseJson(pattern, result) } };
}
// The summary's lines of a refusal: the status and exit, and the best pose it had.
std::string
RefusalSummary(const FiducialPattern & pattern, const PoseResult & result, const RegistrationContext & context)
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  if (context.refusal.exitCode != 0)
  {
    out << "\n  refused   " << context.refusal.status << " (exit " << context.refusal.exitCode
        << "): no transform written";
    if (RefusedPoseJson(pattern, result).is_object())
    {
      out << "\n  best pose device_from_image " << DescribeRigidTransform(result.deviceFromImage) << ", RMS "
          << result.rmsResidual << " mm (not for the robot)";
    }
  }
  return out.str();
}
} // namespace

std::string
RegistrationReportToJson(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                         const PoseResult & result, const RegistrationContext & context)
{
  Json report;
  AddRunAndPattern(report, pattern, result, context);
  AddTransforms(report, result, context);
  AddFit(report, result, context);
  AddVerdict(report, result);
  AddErrorModel(report, result);
  AddSlices(report, pattern, slices, result, context);
  AddTargets(report, result, context);
  AddAlternativesAndOutputs(report, result, context);
  AddRefusal(report, pattern, result, context);
  return report.dump(2) + "\n";
}

void
WriteRegistrationReport(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                        const PoseResult & result, const RegistrationContext & context, const std::string & path)
{
  WriteFileAtomically(path, RegistrationReportToJson(pattern, slices, result, context));
}

std::string
DescribeRigidTransform(const RigidTransform & transform)
{
  const Vector3      w = VectorFromRotation(transform.R);
  const double       angle = w.norm();
  const Vector3      axis = angle > 0 ? Vector3(w / angle) : Vector3::UnitZ();
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "rotation " << angle * 180 / Pi << " deg about (" << axis.x() << ", "
      << axis.y() << ", " << axis.z() << "), translation (" << transform.b.x() << ", " << transform.b.y() << ", "
      << transform.b.z() << ") mm";
  return out.str();
}

namespace
{
// The verdict's line and each of its warnings.
void
VerdictLines(const PoseResult & result, std::ostringstream & out)
{
  if (result.verdict.judged)
  {
    const Verdict & v = result.verdict;
    out << "\n  verdict   " << (v.Passed() ? "passed" : "failed") << ": residual chi2 " << std::setprecision(1)
        << v.residualChiSquare << " of at most " << v.residualBound << " (sigma " << std::setprecision(3)
        << v.expectedSigma << " mm, " << v.expectedSigmaSource << "), " << v.crossingsFound << " of "
        << v.crossingsPredicted << " predicted crossings found, false alarms 10^" << std::setprecision(1)
        << v.log10FalseAlarms << std::setprecision(3);
  }
  for (const std::string & w : result.verdict.warnings)
  {
    out << "\n  WARNING   " << w;
  }
  if (result.scale.warning && !result.verdict.judged)
  {
    out << "\n  WARNING   " << result.scale.message;
  }
}
} // namespace

std::string
RegistrationSummary(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                    const PoseResult & result, const RegistrationContext & context)
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  const FitCounts counts = CountFit(slices, result);
  out << context.tool << ": " << ToString(result.status) << " (" << ToString(result.algorithm) << ", "
      << result.iterations << " iterations)";
  if (!result.message.empty())
  {
    out << ": " << result.message;
  }
  out << "\n  input     " << (context.input.empty() ? std::string("-") : context.input)
      << (context.inputKind.empty() ? std::string() : " (" + context.inputKind + ")");
  out << "\n  pattern   " << pattern.GetName() << ", " << pattern.size() << " fiducials";
  out << "\n  slices    " << counts.slicesUsed << " of " << counts.slicesFound << " used, " << counts.pointsUsed
      << " of " << counts.pointsFound << " points";
  VerdictLines(result, out);
  if (result.Succeeded())
  {
    out << "\n  residual  RMS " << result.rmsResidual << " mm";
    if (result.noiseSigma > 0)
    {
      out << " (noise sigma " << result.noiseSigma << " mm, " << (context.noiseSigmaGiven > 0 ? "given" : "estimated")
          << ")";
    }
    out << "\n  image_from_device  " << DescribeRigidTransform(result.deviceFromImage.Inverse());
    const Matrix4 m = result.deviceFromImage.Inverse().Matrix();
    for (int r = 0; r < 3; ++r)
    {
      out << "\n    [" << std::setw(9) << m(r, 0) << ' ' << std::setw(9) << m(r, 1) << ' ' << std::setw(9) << m(r, 2)
          << ' ' << std::setw(10) << m(r, 3) << ']';
    }
    if (context.hasRobotFromDevice)
    {
      out << "\n  robot_from_device  " << DescribeRigidTransform(context.robotFromDevice);
    }
    for (std::size_t t = 0; t < context.targets.size(); ++t)
    {
      const double e = PredictTargetError(result, result.deviceFromImage(context.targets[t]));
      out << "\n  target " << t + 1 << "  (" << context.targets[t].x() << ", " << context.targets[t].y() << ", "
          << context.targets[t].z() << ") LPS mm: predicted TRE ";
      if (std::isfinite(e))
      {
        out << e << " mm";
      }
      else
      {
        out << "unavailable (no covariance from " << ToString(result.algorithm) << ")";
      }
    }
  }
  out << RefusalSummary(pattern, result, context);
  for (const auto & o : context.outputs)
  {
    if (o.first != "transform_direction")
    {
      out << "\n  " << std::left << std::setw(17) << o.first << std::right << ' ' << o.second
          << (o.first == "transform" ? " (image_from_robot)" : "");
    }
  }
  for (const std::string & q : context.qcPictures)
  {
    out << "\n  qc_picture        " << q;
  }
  return out.str();
}

} // namespace cfr
