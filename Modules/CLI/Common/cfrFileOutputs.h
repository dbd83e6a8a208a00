/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrFileOutputs_h
#define cfrFileOutputs_h

#include "cfrRegistrationOutput.h"
#include "itkResampleIntoRobotFrameImageFilter.h"

namespace cfr
{
namespace cli
{
/** The file outputs of the "Output" group: image_from_robot as an ITK transform file
 * (--outputTransform), the JSON report (--report, written after the other files: it lists them),
 * the input resampled into robot coordinates (--outputVolume and its options), the PNG montage of
 * the slices used (--qcPicture). */
std::unique_ptr<RegistrationOutput>
MakeTransformFileOutput();
std::unique_ptr<RegistrationOutput>
MakeReportOutput();
std::unique_ptr<RegistrationOutput>
MakeResampledVolumeOutput();
std::unique_ptr<RegistrationOutput>
MakeQCPictureOutput();

/** What --outputVolume covers (--resampleRegion). */
enum class ResampleRegion
{
  Input,
  Frame,
  Roi
};

/** The resampled volume asked for, as its grid's check before the work reads it. */
struct ResampledVolume
{
  using GridAxes = itk::ResampleIntoRobotFrameImageFilterEnums::GridAxes;
  std::string    path;
  double         spacing = 0; ///< 0: the input's
  ResampleRegion region = ResampleRegion::Input;
  GridAxes       grid = GridAxes::Input;
};

/** The resampled volume `outputs` were asked for (MakeResampledVolumeOutput's), or null. */
const ResampledVolume *
RequestedVolume(const RegistrationOutputs & outputs);

/** The options' values: "frame", "robot". */
const char *
ResampleRegionName(ResampleRegion region);
const char *
GridAxesName(ResampledVolume::GridAxes grid);

} // namespace cli
} // namespace cfr

#endif
