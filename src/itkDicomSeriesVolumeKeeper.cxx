/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomSeriesVolumeKeeper.h"

#include "itkFirstTouchMemory.h"
#include "itkImage.h"

#include <cstring>

namespace itk
{
namespace
{
// The grid's buffer, if it is an Image<TPixel, 3>, taken for first touch (every voxel is then
// written by its slice: no zero fill, 2 MiB pages); its start and a slice's bytes.
template <typename TPixel>
bool
AllocateAs(ImageBase<3> * grid, void *& buffer, std::size_t & sliceBytes)
{
  auto * image = dynamic_cast<Image<TPixel, 3> *>(grid);
  if (!image)
  {
    return false;
  }
  AllocateForFirstTouch(image);
  buffer = image->GetBufferPointer();
  sliceBytes =
    image->GetLargestPossibleRegion().GetSize(0) * image->GetLargestPossibleRegion().GetSize(1) * sizeof(TPixel);
  return true;
}
} // namespace

void
DicomSeriesVolumeKeeper::Begin(ImageBase<3> * grid)
{
  m_Inner.Begin(grid); // a refusal of the grid comes before the volume's memory is taken
  if (!AllocateAs<short>(grid, m_Buffer, m_SliceBytes) && !AllocateAs<unsigned short>(grid, m_Buffer, m_SliceBytes) &&
      !AllocateAs<float>(grid, m_Buffer, m_SliceBytes))
  {
    throw ExceptionObject(
      __FILE__, __LINE__, "the grid's pixel type is not short, unsigned short or float", "DicomSeriesVolumeKeeper");
  }
}

template <typename TPixel>
void
DicomSeriesVolumeKeeper::ConsumeSlice(IndexValueType k, const TPixel * pixels)
{
  std::memcpy(static_cast<char *>(m_Buffer) + static_cast<std::size_t>(k) * m_SliceBytes, pixels, m_SliceBytes);
  m_Inner.Slice(k, pixels); // the thread's buffer, still in cache
}

template void
DicomSeriesVolumeKeeper::ConsumeSlice(IndexValueType, const short *);
template void
DicomSeriesVolumeKeeper::ConsumeSlice(IndexValueType, const unsigned short *);
template void
DicomSeriesVolumeKeeper::ConsumeSlice(IndexValueType, const float *);

} // namespace itk
