/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkSlicePlane_h
#define itkSlicePlane_h

#include "cfrGeometry.h"

#include "itkIntTypes.h"

namespace itk
{
/** The plane of slice `k` (index axis 2) of a 3D image: origin at the physical point of
 * index (0, 0, k) (the slice's mid-plane), u and v the first two direction columns.
 * \ingroup CurveFiducialRegistration */
template <typename TImage>
cfr::ImagePlane
SlicePlane(const TImage * image, IndexValueType k)
{
  typename TImage::IndexType index;
  index.Fill(0);
  index[2] = k;
  typename TImage::PointType p;
  image->TransformIndexToPhysicalPoint(index, p);
  const auto &    d = image->GetDirection();
  cfr::ImagePlane plane;
  plane.origin = cfr::Vector3(p[0], p[1], p[2]);
  plane.u = cfr::Vector3(d[0][0], d[1][0], d[2][0]).normalized();
  plane.v = cfr::Vector3(d[0][1], d[1][1], d[2][1]).normalized();
  return plane;
}

} // namespace itk

#endif
