/*=========================================================================
 *  CurveFiducialRegistration — the registration tool (a 3D Slicer CLI module).
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRegistrationDemo.h"
#include "cfrRegistrationTool.h"

int
main(int argc, char * argv[])
{
  return cfr::cli::RunRegistrationTool(argc, argv, cfr::cli::RunRegistrationDemo);
}
