/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrPhantomTool_h
#define cfrPhantomTool_h

#include "cfrCommandLine.h"

namespace cfr
{
namespace cli
{
/** The parameter table of CurveFiducialPhantom. */
ParameterTable
PhantomParameters();

/** The phantom tool: render a phantom, write it as a DICOM series or a volume, and its truth. */
int
RunPhantomTool(int argc, const char * const * argv);

} // namespace cli
} // namespace cfr

#endif
