/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialPhantomTruth_h
#define itkCurveFiducialPhantomTruth_h

#include "itkCurveFiducialPhantomGenerator.h"

#include <string>

namespace itk
{
namespace CurveFiducialPhantomDetail
{
/** CurveFiducialPhantomGenerator::WriteTruth: the JSON truth of the generator's phantom (its
 * pattern, grid, pose, distractor settings and metal pieces) and, if `transformPath` is not
 * empty, image_from_device as an ITK transform file. */
void
WritePhantomTruth(const CurveFiducialPhantomGenerator & g, const std::string & jsonPath,
                  const std::string & transformPath);
} // namespace CurveFiducialPhantomDetail
} // namespace itk

#endif
