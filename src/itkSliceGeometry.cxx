/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkSliceGeometry.h"

#include "itkMetaDataObject.h"

namespace itk
{
namespace
{
const char * const SlicePlanesKey = "CurveFiducial_SlicePlanes";
}

void
AttachSlicePlanes(ImageBase<3> * image, const std::vector<cfr::ImagePlane> & planes)
{
  EncapsulateMetaData<std::vector<cfr::ImagePlane>>(image->GetMetaDataDictionary(), SlicePlanesKey, planes);
}

std::vector<cfr::ImagePlane>
AttachedSlicePlanes(const ImageBase<3> * image)
{
  std::vector<cfr::ImagePlane> planes;
  if (!ExposeMetaData<std::vector<cfr::ImagePlane>>(image->GetMetaDataDictionary(), SlicePlanesKey, planes) ||
      planes.size() != image->GetLargestPossibleRegion().GetSize(2))
  {
    planes.clear();
  }
  return planes;
}

void
PlaceCandidatesOnSlicePlanes(FiducialCandidateSet & candidates, const std::vector<cfr::ImagePlane> & planes)
{
  if (planes.empty())
  {
    return;
  }
  for (const FiducialCandidateSlice & slice : candidates.GetSlices()) // all or nothing
  {
    if (slice.sliceIndex < 0 || static_cast<std::size_t>(slice.sliceIndex) >= planes.size())
    {
      itkGenericExceptionMacro(<< "slice " << slice.sliceIndex << " has no plane of its own (" << planes.size()
                               << " planes)");
    }
  }
  for (FiducialCandidateSlice & slice : candidates.GetSlices())
  {
    const cfr::ImagePlane & own = planes[slice.sliceIndex];
    for (FiducialCandidate & c : slice.candidates)
    {
      c.position = own.FromPlane(slice.plane.ToPlane(c.position));
    }
    slice.plane = own;
  }
}

} // namespace itk
