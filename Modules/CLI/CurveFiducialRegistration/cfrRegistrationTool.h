/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRegistrationTool_h
#define cfrRegistrationTool_h

#include "cfrCommandLine.h"
#include "cfrPoseSolver.h"
#include "cfrRegistrationOutput.h"
#include "cfrProgressReporter.h"

#include <functional>
#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** The registration tool's outputs, in the order of their parameters: the transform file, the
 * report, the resampled volume, the QC picture, OpenIGTLink, the DICOM registration object. */
RegistrationOutputs
StandardRegistrationOutputs();

/** The parameter table of CurveFiducialRegistration (parser, --help, --xml), with `outputs`'
 * parameters. */
ParameterTable
RegistrationParameters(const RegistrationOutputs & outputs = StandardRegistrationOutputs());

/** The demo, run when the tool is called without any argument (the arguments' defaults). */
using DemoFunction = std::function<int(const Arguments & args, ProgressReporter::Mode mode)>;

/** The whole tool: parse, read, detect, solve, write `outputs`; `demo` (if any) when no argument
 * is given. Returns the exit code (ExitCode); messages go to standard error. */
int
RunRegistrationTool(int argc, const char * const * argv, const DemoFunction & demo,
                    RegistrationOutputs outputs = StandardRegistrationOutputs());

/** \class DemoRegistration
 * \brief What the demo asks of the tool (the input, and the targets and outputs wherever the
 * arguments give none) and what it gets back (the targets and outputs used, the summary, the pose).
 * \ingroup CurveFiducialRegistration */
struct DemoRegistration
{
  std::string          input;
  std::vector<Vector3> targets;
  std::string          outputTransform, outputReport, qcPicture;
  std::string          summary; ///< RegistrationSummary of the run
  PoseResult           result;
};

/** One run of the tool as the arguments ask, on the demo's input. */
void
RunDemoRegistration(const Arguments & args, ProgressReporter & progress, DemoRegistration & demo);

} // namespace cli
} // namespace cfr

#endif
