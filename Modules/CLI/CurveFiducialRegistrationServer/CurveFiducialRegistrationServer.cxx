/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node (a 3D Slicer CLI module).
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrServerTool.h"

int
main(int argc, char * argv[])
{
  return cfr::cli::RunRegistrationServer(argc, argv);
}
