/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkResampleIntoRobotFrameImageFilter_hxx
#define itkResampleIntoRobotFrameImageFilter_hxx

#include "itkResampleIntoRobotFrameImageFilter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::GenerateOutputInformation()
{
  // The grid follows from the transform's value: the upstream registration runs now.
  if (auto * decorated = const_cast<DecoratedTransformType *>(this->GetTransformInput()))
  {
    decorated->Update();
  }
  const InputImageType * image = this->GetInput();
  const TransformType *  imageFromRobot = this->GetTransform();
  if (!image || !imageFromRobot)
  {
    itkExceptionMacro("ResampleIntoRobotFrameImageFilter needs an input image and the image_from_robot transform");
  }
  const auto robotFromImage = imageFromRobot->GetInverseTransform();
  if (!robotFromImage)
  {
    itkExceptionMacro("ResampleIntoRobotFrameImageFilter: the transform " << imageFromRobot->GetNameOfClass()
                                                                          << " has no inverse");
  }
  const auto & inSpacing = image->GetSpacing();
  const double spacing =
    m_IsotropicSpacing > 0 ? m_IsotropicSpacing : std::min({ inSpacing[0], inSpacing[1], inSpacing[2] });

  // The robot-frame bounding box of the input's voxel corners (index ± 0.5).
  const auto region = image->GetLargestPossibleRegion();
  double     lo[3], hi[3];
  std::fill(lo, lo + 3, std::numeric_limits<double>::infinity());
  std::fill(hi, hi + 3, -std::numeric_limits<double>::infinity());
  for (int corner = 0; corner < 8; ++corner)
  {
    ContinuousIndex<double, 3> ci;
    for (unsigned d = 0; d < 3; ++d)
    {
      ci[d] = region.GetIndex()[d] - 0.5 + ((corner >> d) & 1 ? double(region.GetSize()[d]) : 0.0);
    }
    typename InputImageType::PointType p;
    image->TransformContinuousIndexToPhysicalPoint(ci, p);
    const auto q = robotFromImage->TransformPoint(p);
    for (unsigned d = 0; d < 3; ++d)
    {
      lo[d] = std::min(lo[d], q[d]);
      hi[d] = std::max(hi[d], q[d]);
    }
  }
  typename OutputImageType::SizeType    size;
  typename OutputImageType::PointType   origin;
  typename OutputImageType::SpacingType outSpacing;
  for (unsigned d = 0; d < 3; ++d)
  {
    size[d] = static_cast<SizeValueType>(std::ceil((hi[d] - lo[d]) / spacing));
    origin[d] = lo[d] + 0.5 * spacing; // voxel centres inside the box
    outSpacing[d] = spacing;
  }
  if (double(size[0]) * double(size[1]) * double(size[2]) > 2.0e9)
  {
    itkExceptionMacro("a grid of " << size[0] << " x " << size[1] << " x " << size[2] << " voxels of " << spacing
                                   << " mm would cover the input; give a larger spacing");
  }
  typename OutputImageType::DirectionType axes;
  axes.SetIdentity(); // the robot's axes
  // The setters change nothing (and do not mark the filter modified) when the grid is the same.
  this->SetSize(size);
  this->SetOutputOrigin(origin);
  this->SetOutputSpacing(outSpacing);
  this->SetOutputDirection(axes);
  this->SetOutputStartIndex(typename OutputImageType::IndexType());
  this->SetUseReferenceImage(false);
  Superclass::GenerateOutputInformation();
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "IsotropicSpacing: " << m_IsotropicSpacing << (m_IsotropicSpacing > 0 ? " mm" : " (the input's smallest)")
     << std::endl;
}

} // namespace itk

#endif
