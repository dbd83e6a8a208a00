/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRegistrationReturns.h"

#include <algorithm>

namespace cfr
{
namespace cli
{
namespace
{
// The failures before any output is written, by exit code; an exit code not named is "failed".
constexpr EnumNames<ExitCode, 5> FailureNames{ { { ExitNoFiducials, "no-fiducials" },
                                                 { ExitUnreadableInput, "unreadable-input" },
                                                 { ExitBadArguments, "bad-arguments" },
                                                 { ExitRegistrationAmbiguous, "ambiguous" },
                                                 { ExitSearchSpent, "budget-spent" } } };

// Every status a run may end with, each once: the pose's, the run's, then the outputs' failures.
std::string
StatusValues(const std::vector<EnumName<ExitCode>> & outputFailures)
{
  std::vector<std::string> names = { "ambiguous",    "not-converged", "under-determined", "no-frame", "does-not-fit",
                                     "budget-spent", "failed" };
  const auto               add = [&names](const char * name) {
    if (std::find(names.begin(), names.end(), name) == names.end())
    {
      names.emplace_back(name);
    }
  };
  for (const EnumName<ExitCode> & f : FailureNames)
  {
    add(f.name);
  }
  for (const EnumName<ExitCode> & f : outputFailures)
  {
    add(f.name);
  }
  std::string text;
  for (const std::string & name : names)
  {
    text += (text.empty() ? "" : ", ") + name;
  }
  return text;
}
} // namespace

void
AddRegistrationReturnParameters(ParameterTable & t, const std::vector<EnumName<ExitCode>> & outputFailures)
{
  t.AddGroup("Results", "What the run found (filled in by the module after it has run).");
  t.Add({ "status",
          "",
          0,
          ParameterType::String,
          "output",
          "Status",
          "converged; else why there is no transform or it did not reach the robot: " + StatusValues(outputFailures) +
            "." });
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
  // A refusal's status is the one --help names for its exit (no candidate at all: no-fiducials).
  values.SetString("status", context.refusal.exitCode != 0 ? context.refusal.status : ToString(result.status));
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
SetFailureReturnValues(ReturnValues & values, const ToolError & error,
                       const std::vector<EnumName<ExitCode>> & outputFailures)
{
  const auto byOutput = std::find_if(outputFailures.begin(), outputFailures.end(), [&](const EnumName<ExitCode> & f) {
    return f.value == error.GetCode();
  });
  // A pose result's own status (e.g. "not converged") is more precise than the exit code's; an
  // output's failure comes after the pose.
  if (!values.Has("status") || byOutput != outputFailures.end())
  {
    values.SetString(
      "status", byOutput != outputFailures.end() ? byOutput->name : NameOf(FailureNames, error.GetCode(), "failed"));
  }
  values.SetString("message", error.what());
}

} // namespace cli
} // namespace cfr
