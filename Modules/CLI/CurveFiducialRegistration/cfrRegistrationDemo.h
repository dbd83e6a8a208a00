/*=========================================================================
 *  CurveFiducialRegistration — the registration tool's demo.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRegistrationDemo_h
#define cfrRegistrationDemo_h

#include "cfrRegistrationTool.h"

namespace cfr
{
namespace cli
{
/** The demo: a CT phantom at a known pose written as a DICOM series in a new directory of
 * $TMPDIR, the whole tool on it, and the recovered pose and target errors against the truth.
 * Returns the exit code. */
int
RunRegistrationDemo(const Arguments & args, ProgressReporter::Mode mode);

} // namespace cli
} // namespace cfr

#endif
