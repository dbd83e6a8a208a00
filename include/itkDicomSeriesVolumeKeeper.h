/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomSeriesVolumeKeeper_h
#define itkDicomSeriesVolumeKeeper_h

#include "itkDicomSeriesTypedSliceConsumer.h"

#include <cstddef>

namespace itk
{
/** \class DicomSeriesVolumeKeeper
 * \brief A DicomSeriesSliceConsumer that keeps the volume while another consumes the slices:
 * StreamDicomSeriesPixels(series, keeper) then returns the grid with every slice in its buffer,
 * the image ReadDicomSeriesPixels(series) gives (grid, dictionary, voxels), read once.
 *
 * Begin hands the grid to the inner consumer first (it may refuse it by throwing, before any
 * pixel memory is taken), then allocates the grid's buffer for first touch (2 MiB pages, no
 * zero fill: every slice is written). Each slice is copied into slice k of the buffer, then
 * handed on while it is in cache; slices come from any thread, each writes its own slice
 * only. When the stream gives up (null: a slice leaves the first slice's type) the buffer is
 * partly written and of no use.
 * \ingroup CurveFiducialRegistration */
class DicomSeriesVolumeKeeper : public DicomSeriesTypedSliceConsumer<DicomSeriesVolumeKeeper>
{
public:
  explicit DicomSeriesVolumeKeeper(DicomSeriesSliceConsumer & inner)
    : m_Inner(inner)
  {}

  void
  Begin(ImageBase<3> * grid) override;
  /** Slice k copied into the volume, then handed on (short, unsigned short or float). */
  template <typename TPixel>
  void
  ConsumeSlice(IndexValueType k, const TPixel * pixels);

private:
  DicomSeriesSliceConsumer & m_Inner;
  void *                     m_Buffer = nullptr; // the grid's, in its pixel type
  std::size_t                m_SliceBytes = 0;
};

} // namespace itk

#endif
