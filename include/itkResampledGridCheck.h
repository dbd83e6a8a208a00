/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkResampledGridCheck_h
#define itkResampledGridCheck_h

#include "itkImageBase.h"
#include "itkResampleIntoRobotFrameImageFilter.h"

#include <array>
#include <limits>
#include <string>

namespace itk
{
/** \class ResampledGridRequest
 * \brief The grid ResampleIntoRobotFrameImageFilter is asked for, as the tool's options name it
 * (ResampledGridRefusal's messages name them).
 * \ingroup CurveFiducialRegistration */
struct ResampledGridRequest
{
  ResampleIntoRobotFrameImageFilterEnums::GridAxes grid = ResampleIntoRobotFrameImageFilterEnums::GridAxes::Input;
  std::string                                      gridName = "input";   ///< --resampleGrid
  std::string                                      regionName = "input"; ///< --resampleRegion
  double                                           spacing = 0;          ///< --resampleSpacing, mm; 0: the input's
  /** The clip box's extent along the robot's axes (mm); infinite: not clipped. */
  std::array<double, 3> clipExtent = { std::numeric_limits<double>::infinity(),
                                       std::numeric_limits<double>::infinity(),
                                       std::numeric_limits<double>::infinity() };
  std::string           outputPath; ///< written slab by slab when .nrrd, else held whole in memory
};

/** Why the volume resampled into robot coordinates cannot be made from `input` (its grid; its
 * pixels need not be read), empty when it can. It depends on the pose, so it is judged at its
 * largest for any pose (MostRobotFrameGridVoxels), within the filter's limit
 * (MaximumNumberOfVoxels) and, for a file not written slab by slab, the memory available
 * (MemoryShortfall). The message says the smallest isotropic spacing that fits.
 * \ingroup CurveFiducialRegistration */
std::string
ResampledGridRefusal(const ImageBase<3> * input, const ResampledGridRequest & request);

} // namespace itk

#endif
