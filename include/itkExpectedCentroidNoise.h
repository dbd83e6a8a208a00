/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkExpectedCentroidNoise_h
#define itkExpectedCentroidNoise_h

#include "itkMetaDataObject.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

namespace itk
{
/** The thickness of an image's slices (mm): `given` if positive, else DICOM's Slice Thickness
 * (0018,0050) if the image carries it, else the spacing along the third axis. */
template <typename TImage>
double
SliceThicknessOf(const TImage * image, double given)
{
  if (given > 0)
  {
    return given;
  }
  std::string value;
  if (ExposeMetaData<std::string>(image->GetMetaDataDictionary(), "0018|0050", value) && std::atof(value.c_str()) > 0)
  {
    return std::atof(value.c_str());
  }
  return image->GetSpacing()[2];
}

/** The centroid noise an image's sampling allows (mm per in-plane axis), for the robust solver's
 * verdict (cfr::SolverOptions::expectedNoiseSigma): sqrt((p / 2)² + (0.15 T)²), p the larger
 * pixel spacing, T the slice thickness. Half a pixel: a blob's intensity-weighted centroid is
 * within a quarter pixel of its true centre in a clean image, twice that allows for noise and
 * uneven brightness. 0.15 T: a slab of thickness T smears an oblique tube (45°) over T along its
 * direction, and uneven brightness along the smear moves the centroid by a fraction of it. An
 * allowance — what a residual may reach without the pattern being wrong —, not an estimate. */
template <typename TImage>
double
ExpectedCentroidNoise(const TImage * image, double sliceThickness)
{
  const double p = std::max(image->GetSpacing()[0], image->GetSpacing()[1]);
  const double t = SliceThicknessOf(image, sliceThickness);
  return std::sqrt(0.25 * p * p + 0.0225 * t * t);
}

} // namespace itk

#endif
