/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrCommandLine_h
#define cfrCommandLine_h

// The one include of a tool: its parameter table, the parsed arguments, the return values,
// the exit codes, and RunTool that ties them together.
#include "cfrArguments.h"
#include "cfrParameter.h"
#include "cfrParameterTable.h"
#include "cfrReturnValues.h"
#include "cfrToolError.h"

#include <functional>

namespace cfr
{
namespace cli
{
/** Run a tool: parse `argv` by `table`, answer --xml, --help and --version, else call `body`.
 * Every error ends as its message on standard error and its exit code. With
 * `usageWhenEmpty`, no arguments at all print the usage and exit with ExitBadArguments.
 * With --returnparameterfile, what the body set in its ReturnValues is written there once
 * the body has returned or thrown (atomically); a file that cannot be written turns a
 * success into ExitOutputFailed. */
int
RunTool(const ParameterTable & table, int argc, const char * const * argv,
        const std::function<int(const Arguments &, ReturnValues &)> & body, bool usageWhenEmpty = false);
/** The same for a tool without return parameters. */
int
RunTool(const ParameterTable & table, int argc, const char * const * argv,
        const std::function<int(const Arguments &)> & body, bool usageWhenEmpty = false);

} // namespace cli
} // namespace cfr

#endif
