/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkSliceGeometry_h
#define itkSliceGeometry_h

#include "itkFiducialCandidateSet.h"
#include "itkImageBase.h"

#include <vector>

namespace itk
{
/** Each slice's own plane, for an image whose slices do not lie on its regular grid: a DICOM series
 * with a gap, uneven steps or a tilted gantry, read into one volume, keeps the plane of each file
 * (its Image Position and Orientation Patient) here, in the image's meta-data dictionary. The
 * grid's plane of slice k is `SlicePlane(image, k)`; its own plane, `AttachedSlicePlanes(image)[k]`.
 * \ingroup CurveFiducialRegistration */
void
AttachSlicePlanes(ImageBase<3> * image, const std::vector<cfr::ImagePlane> & planes);

/** The planes attached to `image` if there are as many as it has slices, else none. */
std::vector<cfr::ImagePlane>
AttachedSlicePlanes(const ImageBase<3> * image);

/** Move each slice's candidates from the plane they were found in (the grid's, `slice.plane`) onto
 * the slice's own plane `planes[slice.sliceIndex]`, keeping their in-plane coordinates, and make
 * that the slice's plane. No planes: nothing changes. Throws ExceptionObject when a slice index has
 * no plane (and then moves nothing). */
void
PlaceCandidatesOnSlicePlanes(FiducialCandidateSet & candidates, const std::vector<cfr::ImagePlane> & planes);

} // namespace itk

#endif
