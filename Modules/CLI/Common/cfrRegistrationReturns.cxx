/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRegistrationReturns.h"

namespace cfr
{
namespace cli
{
void
AddRegistrationReturnParameters(ParameterTable & t)
{
  t.AddGroup("Results", "What the run found (filled in by the module after it has run).");
  t.Add({ "status",
          "",
          0,
          ParameterType::String,
          "output",
          "Status",
          "converged; else why there is no transform or it did not reach the robot: ambiguous, not-converged, "
          "under-determined, no-frame, does-not-fit, budget-spent, failed, no-fiducials, unreadable-input, "
          "bad-arguments, output-failed, robot-unreachable, "
          "robot-send-failed." });
  t.Add({ "pointsUsed",
          "",
          0,
          ParameterType::Integer,
          "output",
          "Points used",
          "Fiducial cross-sections matched to the frame and used for the pose." });
  t.Add({ "pointsFound",
          "",
          0,
          ParameterType::Integer,
          "output",
          "Points found",
          "Candidate cross-sections found in the image (or read from the points file)." });
  t.Add(
    { "slicesUsed", "", 0, ParameterType::Integer, "output", "Slices used", "Image slices that contributed points." });
  t.Add({ "rmsResidual",
          "",
          0,
          ParameterType::Float,
          "output",
          "RMS residual (mm)",
          "The in-plane distance from the points used to the registered frame's crossings, root mean square." });
  t.Add({ "predictedTRE",
          "",
          0,
          ParameterType::FloatVector,
          "output",
          "Predicted TRE at the targets (mm)",
          "Per target, in the order given: the RMS target registration error expected there from the pose's "
          "covariance (nan where it cannot be predicted)." });
  t.Add({ "scaleCheck",
          "",
          0,
          ParameterType::String,
          "output",
          "Scale check",
          "The image's scale against the frame's known dimensions, with its sigma (in-plane and through-plane apart "
          "where the slices allow), and a warning naming the calibration to check when it departs from 1." });
  t.Add({ "robotFrameUID",
          "",
          0,
          ParameterType::String,
          "output",
          "Robot Frame of Reference UID used",
          "The robot's Frame of Reference UID in the DICOM registration object (given or generated), when one was "
          "written." });
  t.Add({ "message", "", 0, ParameterType::String, "output", "Message", "The solver's or the error's message." });
}

void
SetRegistrationReturnValues(ReturnValues & values, const std::vector<SliceObservation> & slices,
                            const PoseResult & result, const RegistrationContext & context)
{
  const FitCounts counts = CountFit(slices, result);
  values.SetString("status", ToString(result.status));
  values.SetInteger("pointsUsed", counts.pointsUsed);
  values.SetInteger("pointsFound", counts.pointsFound);
  values.SetInteger("slicesUsed", counts.slicesUsed);
  values.SetFloat("rmsResidual", result.rmsResidual);
  std::vector<double> tre;
  for (const Vector3 & target : context.targets)
  {
    tre.push_back(result.Succeeded() ? PredictTargetError(result, result.deviceFromImage(target)) : std::nan(""));
  }
  values.SetFloats("predictedTRE", tre);
  if (!result.scale.message.empty())
  {
    values.SetString("scaleCheck", result.scale.message);
  }
  values.SetString("message", result.message);
  for (const auto & output : context.outputs)
  {
    if (output.first == "robot_frame_of_reference_uid")
    {
      values.SetString("robotFrameUID", output.second);
    }
  }
}

void
SetFailureReturnValues(ReturnValues & values, const ToolError & error)
{
  const char * status = "failed";
  switch (error.GetCode())
  {
    case ExitBadArguments:
      status = "bad-arguments";
      break;
    case ExitUnreadableInput:
      status = "unreadable-input";
      break;
    case ExitNoFiducials:
      status = "no-fiducials";
      break;
    case ExitRegistrationAmbiguous:
      status = "ambiguous";
      break;
    case ExitSearchSpent:
      status = "budget-spent";
      break;
    case ExitOutputFailed:
      status = "output-failed";
      break;
    case ExitRobotUnreachable:
      status = "robot-unreachable";
      break;
    case ExitRobotSendFailed:
      status = "robot-send-failed";
      break;
    default:
      break;
  }
  // A pose result's own status (e.g. "not converged") is more precise than the exit code's.
  if (!values.Has("status") || error.GetCode() == ExitRobotUnreachable || error.GetCode() == ExitRobotSendFailed ||
      error.GetCode() == ExitOutputFailed)
  {
    values.SetString("status", status);
  }
  values.SetString("message", error.what());
}

} // namespace cli
} // namespace cfr
