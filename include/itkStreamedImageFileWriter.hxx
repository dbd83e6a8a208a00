/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkStreamedImageFileWriter_hxx
#define itkStreamedImageFileWriter_hxx

#include "itkStreamedImageFileWriter.h"

#include "cfrFileUtilities.h"
#include "itkByteSwapper.h"
#include "itkImageFileWriter.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <type_traits>

namespace itk
{
namespace CurveFiducialDetail
{
/** NRRD's name of a scalar pixel type; empty if it has none. */
template <typename T>
std::string
NrrdTypeName()
{
  if (std::is_same<T, signed char>::value || (std::is_same<T, char>::value && std::is_signed<char>::value))
  {
    return "signed char";
  }
  if (std::is_same<T, unsigned char>::value)
  {
    return "uchar";
  }
  if (std::is_integral<T>::value)
  {
    const std::string base = sizeof(T) == 2 ? "short" : sizeof(T) == 4 ? "int" : sizeof(T) == 8 ? "longlong" : "";
    return base.empty() ? base : (std::is_signed<T>::value ? base : "u" + base);
  }
  return std::is_same<T, float>::value ? "float" : std::is_same<T, double>::value ? "double" : "";
}

inline bool
EndsWith(const std::string & s, const std::string & suffix)
{
  return s.size() >= suffix.size() &&
         std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(), [](char a, char b) { return std::tolower(a) == b; });
}
} // namespace CurveFiducialDetail

template <typename TImage>
void
WriteImageStreamed(ImageSource<TImage> * source, const std::string & path, VolumeCompression compression,
                   std::size_t slabBytes)
{
  using PixelType = typename TImage::PixelType;
  static_assert(TImage::ImageDimension == 3, "WriteImageStreamed writes 3D images");
  TImage * image = source->GetOutput();
  image->UpdateOutputInformation();
  const auto        region = image->GetLargestPossibleRegion();
  const std::string type = CurveFiducialDetail::NrrdTypeName<PixelType>();
  if (!CurveFiducialDetail::EndsWith(path, ".nrrd") || type.empty() ||
      !ByteSwapper<std::uint16_t>::SystemIsLittleEndian())
  {
    // Another format: ImageFileWriter, streaming if the format's ImageIO can.
    auto writer = ImageFileWriter<TImage>::New();
    writer->SetInput(image);
    writer->SetUseCompression(compression != VolumeCompression::None);
    const double bytes = double(region.GetNumberOfPixels()) * sizeof(PixelType);
    writer->SetNumberOfStreamDivisions(
      unsigned(std::clamp(bytes / double(slabBytes), 1.0, double(region.GetSize()[2]))));
    try
    {
      cfr::WriteThroughTemporary(path, [&](const std::string & temporary) {
        writer->SetFileName(temporary);
        writer->Update();
      });
    }
    catch (const std::exception & e)
    {
      itkGenericExceptionMacro("cannot write the image \"" << path << "\": " << e.what());
    }
    return;
  }

  SizeValueType size[3];
  double        origin[3], spacing[3], direction[3][3];
  for (unsigned d = 0; d < 3; ++d)
  {
    size[d] = region.GetSize()[d];
    origin[d] = image->GetOrigin()[d];
    spacing[d] = image->GetSpacing()[d];
    for (unsigned e = 0; e < 3; ++e)
    {
      direction[d][e] = image->GetDirection()[d][e];
    }
  }
  NrrdStreamFile      file(path, type, size, origin, spacing, direction, compression);
  const std::size_t   sliceBytes = std::size_t(size[0]) * size[1] * sizeof(PixelType);
  const SizeValueType slab =
    std::max<SizeValueType>(1, SizeValueType(slabBytes / std::max<std::size_t>(1, sliceBytes)));
  for (SizeValueType z = 0; z < size[2]; z += slab)
  {
    auto piece = region;
    piece.SetIndex(2, region.GetIndex()[2] + IndexValueType(z));
    piece.SetSize(2, std::min(slab, size[2] - z));
    // As ImageFileWriter streams: the upstream filters compute this piece only.
    image->SetRequestedRegion(piece);
    image->PropagateRequestedRegion();
    image->UpdateOutputData();
    const PixelType * first = image->GetBufferPointer() + image->ComputeOffset(piece.GetIndex());
    file.Append(first, piece.GetNumberOfPixels() * sizeof(PixelType));
  }
  file.Commit();
}

} // namespace itk

#endif
