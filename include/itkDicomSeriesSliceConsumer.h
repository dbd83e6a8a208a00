/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomSeriesSliceConsumer_h
#define itkDicomSeriesSliceConsumer_h

#include "itkImageBase.h"

namespace itk
{
/** \class DicomSeriesSliceConsumer
 * \brief What StreamDicomSeriesPixels hands the grid and each decoded slice to.
 * \ingroup CurveFiducialRegistration */
class DicomSeriesSliceConsumer
{
public:
  virtual ~DicomSeriesSliceConsumer() = default;
  /** Once, before any slice: the grid ReadDicomSeriesPixels would give (regions, origin,
   * spacing, direction, meta-data dictionary), an Image<short | unsigned short | float, 3>
   * of the pixel type chosen, with no buffer. */
  virtual void
  Begin(ImageBase<3> * grid) = 0;
  /** Slice k, whole, in the grid's pixel type; called from any thread, once per slice, in no
   * particular order; the pixels live for the call only. */
  virtual void
  Slice(IndexValueType k, const short * pixels) = 0;
  virtual void
  Slice(IndexValueType k, const unsigned short * pixels) = 0;
  virtual void
  Slice(IndexValueType k, const float * pixels) = 0;
};

} // namespace itk

#endif
