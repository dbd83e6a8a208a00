/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrServerTool_h
#define cfrServerTool_h

namespace cfr
{
namespace cli
{
/** The whole node: parse (the command line over the --config file), listen, store and register
 * each series until SIGTERM or SIGINT, then finish the series in flight. Returns the exit code. */
int
RunRegistrationServer(int argc, const char * const * argv);

} // namespace cli
} // namespace cfr

#endif
