/*=========================================================================
 *  CurveFiducialPhantom — phantoms with a known pose (a 3D Slicer CLI module).
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPhantomTool.h"

int
main(int argc, char * argv[])
{
  return cfr::cli::RunPhantomTool(argc, argv);
}
