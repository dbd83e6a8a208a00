/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialCandidateSource_hxx
#define itkFiducialCandidateSource_hxx

#include "itkFiducialCandidateSource.h"

#include "itkExpectedCentroidNoise.h"
#include "itkMultiThreaderBase.h"

namespace itk
{
template <typename TInputImage>
FiducialCandidateSource<TInputImage>::FiducialCandidateSource()
{
  this->SetNumberOfRequiredInputs(1);
  this->AddOptionalInputName("MaskImage");
  this->SetNumberOfRequiredOutputs(1);
  this->SetNthOutput(0, this->MakeOutput(0));
}

template <typename TInputImage>
void
FiducialCandidateSource<TInputImage>::SetInput(const InputImageType * image)
{
  this->SetNthInput(0, const_cast<InputImageType *>(image));
}

template <typename TInputImage>
auto
FiducialCandidateSource<TInputImage>::GetInput() const -> const InputImageType *
{
  return itkDynamicCastInDebugMode<const InputImageType *>(this->GetPrimaryInput());
}

template <typename TInputImage>
void
FiducialCandidateSource<TInputImage>::SetRegionOfInterest(const cfr::OrientedBox & box)
{
  m_Region = box;
  m_UseRegionOfInterest = true;
  this->Modified();
}

template <typename TInputImage>
void
FiducialCandidateSource<TInputImage>::SetRegionOfInterest(const cfr::Vector3 & lowerCorner,
                                                          const cfr::Vector3 & upperCorner)
{
  this->SetRegionOfInterest(cfr::OrientedBox::FromCorners(lowerCorner, upperCorner));
}

template <typename TInputImage>
void
FiducialCandidateSource<TInputImage>::ClearRegionOfInterest()
{
  m_UseRegionOfInterest = false;
  this->Modified();
}

template <typename TInputImage>
auto
FiducialCandidateSource<TInputImage>::GetOutput() -> OutputType *
{
  return static_cast<OutputType *>(this->ProcessObject::GetOutput(0));
}

template <typename TInputImage>
auto
FiducialCandidateSource<TInputImage>::GetOutput() const -> const OutputType *
{
  return static_cast<const OutputType *>(this->ProcessObject::GetOutput(0));
}

template <typename TInputImage>
DataObject::Pointer
FiducialCandidateSource<TInputImage>::MakeOutput(DataObjectPointerArraySizeType)
{
  return FiducialCandidateSet::New().GetPointer();
}

template <typename TInputImage>
double
FiducialCandidateSource<TInputImage>::EffectiveSliceThickness() const
{
  return SliceThicknessOf(this->GetInput(), m_SliceThickness);
}

template <typename TInputImage>
bool
FiducialCandidateSource<TInputImage>::InsideRegionAndMask(const cfr::Vector3 & position) const
{
  if (m_UseRegionOfInterest && !m_Region.Contains(position))
  {
    return false;
  }
  if (const MaskImageType * mask = this->GetMaskImage())
  {
    typename MaskImageType::PointType p;
    for (unsigned d = 0; d < 3; ++d)
    {
      p[d] = position[d];
    }
    typename MaskImageType::IndexType index;
    if (!mask->TransformPhysicalPointToIndex(p, index) || mask->GetPixel(index) == 0)
    {
      return false;
    }
  }
  return true;
}

template <typename TInputImage>
void
FiducialCandidateSource<TInputImage>::GenerateData()
{
  // The volume's slices through the slice-by-slice entry points: one code path for both uses.
  const InputImageType * image = this->GetInput();
  if (image && !image->GetBufferPointer() && image->GetBufferedRegion().GetNumberOfPixels() > 0)
  {
    itkExceptionMacro("the input image holds no pixels (a grid from StreamDicomSeriesPixels?): feed its slices with "
                      "BeginSlices, AddSlice and EndSlices");
  }
  this->BeginSlices();
  const auto        region = image->GetBufferedRegion();
  const std::size_t slicePixels = region.GetSize()[0] * region.GetSize()[1];
  this->GetMultiThreader()->ParallelizeArray(
    0,
    region.GetSize()[2],
    [&](SizeValueType k) {
      this->AddSlice(region.GetIndex()[2] + IndexValueType(k), image->GetBufferPointer() + k * slicePixels);
    },
    this);
  this->GetOutput()->SetSlices(std::move(this->EndSlices()->GetSlices()));
}

template <typename TInputImage>
void
FiducialCandidateSource<TInputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "TubeDiameter: " << m_TubeDiameter << std::endl;
  os << indent << "SliceThickness: " << m_SliceThickness << std::endl;
  os << indent << "MaximumTilt: " << m_MaximumTilt << std::endl;
  os << indent << "UseRegionOfInterest: " << m_UseRegionOfInterest << std::endl;
  os << indent << "Region: centre " << m_Region.center.transpose() << ", half-widths " << m_Region.radius.transpose()
     << ", axes (columns) " << m_Region.axes.row(0) << "; " << m_Region.axes.row(1) << "; " << m_Region.axes.row(2)
     << std::endl;
}

} // namespace itk

#endif
