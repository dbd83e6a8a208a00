/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRegistrationTool_h
#define cfrRegistrationTool_h

#include "cfrCommandLine.h"
#include "cfrRegistrationOutput.h"

namespace cfr
{
namespace cli
{
/** The registration tool's outputs, in the order of their parameters: the transform file, the
 * report, the resampled volume, the QC picture, OpenIGTLink, the DICOM registration object. */
RegistrationOutputs
StandardRegistrationOutputs();

/** The parameter table of CurveFiducialRegistration (parser, --help, --xml), with `outputs`'
 * parameters (the standard ones when not given). */
ParameterTable
RegistrationParameters();
ParameterTable
RegistrationParameters(const RegistrationOutputs & outputs);

/** The whole tool: parse, read, detect, solve, write `outputs` (the standard ones when not
 * given); the demo when no input is given. Returns the exit code (ExitCode); messages go to
 * standard error. */
int
RunRegistrationTool(int argc, const char * const * argv);
int
RunRegistrationTool(int argc, const char * const * argv, RegistrationOutputs outputs);

/** The parameter table of CurveFiducialPhantom. */
ParameterTable
PhantomParameters();

/** The phantom tool: render a phantom, write it as a DICOM series or a volume, and its truth. */
int
RunPhantomTool(int argc, const char * const * argv);

/** Commit every (temporary, final) pair (cfr::CommitTemporary: flushed, renamed, the directory
 * flushed), or none: on a failure the ones done are kept and the remaining temporaries removed;
 * throws ToolError(ExitOutputFailed) naming the file and the system's reason. */
void
CommitFiles(const std::vector<std::pair<std::string, std::string>> & temporaryToFinal);

} // namespace cli
} // namespace cfr

#endif
