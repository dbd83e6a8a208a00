/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomSeriesTypedSliceConsumer_h
#define itkDicomSeriesTypedSliceConsumer_h

#include "itkDicomSeriesSliceConsumer.h"

namespace itk
{
/** \class DicomSeriesTypedSliceConsumer
 * \brief A DicomSeriesSliceConsumer whose slices, of whichever pixel type the grid has, go to
 * one templated member of TDerived: `template <typename TPixel> void ConsumeSlice(IndexValueType
 * k, const TPixel * pixels)` (called as DicomSeriesSliceConsumer::Slice is: from any thread,
 * once per slice). TDerived still implements Begin.
 * \ingroup CurveFiducialRegistration */
template <typename TDerived>
class DicomSeriesTypedSliceConsumer : public DicomSeriesSliceConsumer
{
public:
  void
  Slice(IndexValueType k, const short * pixels) final
  {
    static_cast<TDerived *>(this)->ConsumeSlice(k, pixels);
  }
  void
  Slice(IndexValueType k, const unsigned short * pixels) final
  {
    static_cast<TDerived *>(this)->ConsumeSlice(k, pixels);
  }
  void
  Slice(IndexValueType k, const float * pixels) final
  {
    static_cast<TDerived *>(this)->ConsumeSlice(k, pixels);
  }
};

} // namespace itk

#endif
