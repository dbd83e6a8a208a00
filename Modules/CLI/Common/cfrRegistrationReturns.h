/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRegistrationReturns_h
#define cfrRegistrationReturns_h

#include "cfrCommandLine.h"
#include "cfrEnumNames.h"
#include "cfrRegistrationReport.h"

namespace cfr
{
namespace cli
{
/** The "Results" group of CurveFiducialRegistration's table: its SlicerExecutionModel return
 * parameters, what 3D Slicer shows in the module once a run has succeeded (docs/slicer.md).
 * The status's values end with the outputs' failures (RegistrationOutputs::Failures). */
void
AddRegistrationReturnParameters(ParameterTable & table, const std::vector<EnumName<ExitCode>> & outputFailures);

/** The figures of a run that produced a pose result, converged or not: status, counts, RMS
 * residual, predicted TRE at each target, the solver's message. */
void
SetRegistrationReturnValues(ReturnValues & values, const std::vector<SliceObservation> & slices,
                            const PoseResult & result, const RegistrationContext & context);

/** A run that ended with `error`: its status (from the exit code, an output's failure named as
 * in `outputFailures`) and its message. */
void
SetFailureReturnValues(ReturnValues & values, const ToolError & error,
                       const std::vector<EnumName<ExitCode>> & outputFailures);

} // namespace cli
} // namespace cfr

#endif
