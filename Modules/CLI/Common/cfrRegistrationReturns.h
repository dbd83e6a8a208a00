/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRegistrationReturns_h
#define cfrRegistrationReturns_h

#include "cfrCommandLine.h"
#include "cfrRegistrationReport.h"

namespace cfr
{
namespace cli
{
/** The "Results" group of CurveFiducialRegistration's table: its SlicerExecutionModel return
 * parameters, what 3D Slicer shows in the module once a run has succeeded (docs/slicer.md). */
void
AddRegistrationReturnParameters(ParameterTable & table);

/** The figures of a run that produced a pose result, converged or not: status, counts, RMS
 * residual, predicted TRE at each target, the solver's message. */
void
SetRegistrationReturnValues(ReturnValues & values, const std::vector<SliceObservation> & slices,
                            const PoseResult & result, const RegistrationContext & context);

/** A run that ended with `error`: its status (from the exit code) and its message. */
void
SetFailureReturnValues(ReturnValues & values, const ToolError & error);

} // namespace cli
} // namespace cfr

#endif
