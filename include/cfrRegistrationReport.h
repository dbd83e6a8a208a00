/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRegistrationReport_h
#define cfrRegistrationReport_h

#include "cfrPoseSolver.h"

#include <string>
#include <utility>

namespace cfr
{
/** The schema name and version written as "schema" in every report (docs/report-schema.md). */
constexpr const char * RegistrationReportSchema = "curve-fiducial-registration-report/1";

/** \class RegistrationRefusal
 * \brief Why a run that found no pose to trust wrote no transform: the tool's exit code (4, 5, 6
 * or 8), its status name (the return parameter's) and the message it printed, advice included.
 * \ingroup CurveFiducialRegistration
 */
struct RegistrationRefusal
{
  int         exitCode = 0; ///< 0: not refused
  std::string status;       ///< "no-frame", "does-not-fit", "ambiguous", "budget-spent", …
  std::string reason;
};

/** \class RegistrationContext
 * \brief What a report says besides the PoseResult: where the data came from, the
 * calibration, the targets and the files written. Every member is optional.
 * \ingroup CurveFiducialRegistration
 */
struct RegistrationContext
{
  std::string tool = "CurveFiducialRegistration";
  std::string toolVersion;
  std::string input;     ///< the path given
  std::string inputKind; ///< "dicom-directory", "dicom-file", "volume", "points" or "phantom"
  std::string seriesUID;
  std::string patternSource; ///< the built-in name or pattern file as given

  /** Per observation: a name (points file slice id) and the image slice index (-1: none). */
  std::vector<std::string> sliceIds;
  std::vector<int>         sliceIndices;

  bool           hasRobotFromDevice = false;
  RigidTransform robotFromDevice; ///< x_robot = R x_device + b
  std::string    robotFromDeviceFile;

  std::vector<Vector3> targets; ///< in the image frame (LPS mm), as 3D Slicer gives points

  double noiseSigmaGiven = 0.0; ///< 0: the solver estimated it

  bool    hasRegionOfInterest = false;
  Vector3 regionCenter = Vector3::Zero();   ///< LPS mm
  Vector3 regionRadius = Vector3::Zero();   ///< mm, half-widths along the axes
  Matrix3 regionAxes = Matrix3::Identity(); ///< the box's axes as columns (a rotated 3D Slicer ROI)

  /** What reading the input warned about: files left out, gaps, uneven steps, tilt, each naming the
   * file and the field (docs/dicom-input.md). */
  std::vector<std::string> inputWarnings;

  /** Files written, as (role, path): "transform", "report", "resampled_volume", … */
  std::vector<std::pair<std::string, std::string>> outputs;
  std::vector<std::string>                         qcPictures;

  double elapsedSeconds = 0.0;

  RegistrationRefusal refusal; ///< set when the tool refused the result (docs/report-schema.md)
};

/** The counts a run is judged by, as the report, the summary and the tool's return parameters
 * give them: candidates found and points used, slices found and used. */
struct FitCounts
{
  int pointsFound = 0, pointsUsed = 0, slicesFound = 0, slicesUsed = 0;
};
FitCounts
CountFit(const std::vector<SliceObservation> & slices, const PoseResult & result);

/** The predicted RMS target registration error (mm) at a point of the device frame, from the
 * pose covariance (perturbation x ↦ exp(matr(θ)) x + t: δ = −matr(x) θ + t); NaN when the
 * result has no covariance. */
double
PredictTargetError(const PoseResult & result, const Vector3 & deviceTarget);

/** The transform that goes into the transform file (conventions.md): image_from_robot =
 * image_from_device ∘ device_from_robot; robot = device without a calibration. */
RigidTransform
ImageFromRobot(const PoseResult & result, const RegistrationContext & context);

/** The JSON report (schema RegistrationReportSchema, documented in docs/report-schema.md). */
std::string
RegistrationReportToJson(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                         const PoseResult & result, const RegistrationContext & context);

/** Write the JSON report (temporary name, then rename). */
void
WriteRegistrationReport(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                        const PoseResult & result, const RegistrationContext & context, const std::string & path);

/** The same figures as a short human summary for a terminal (several lines, no trailing newline). */
std::string
RegistrationSummary(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                    const PoseResult & result, const RegistrationContext & context);

/** A rigid transform as "rotation A° about (x, y, z), translation (x, y, z) mm". */
std::string
DescribeRigidTransform(const RigidTransform & transform);

} // namespace cfr

#endif
