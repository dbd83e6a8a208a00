/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomTransferSyntax.h"

namespace itk
{
const std::vector<DicomTransferSyntax> &
DicomTransferSyntaxes()
{
  using Codec = DicomTransferSyntax::Codec;
  static const std::vector<DicomTransferSyntax> syntaxes = {
    { "1.2.840.10008.1.2", "Implicit VR Little Endian", false, false, false, Codec::Native, false },
    { "1.2.840.10008.1.2.1", "Explicit VR Little Endian", true, false, false, Codec::Native, false },
    { "1.2.840.10008.1.2.1.99", "Deflated Explicit VR Little Endian", true, false, true, Codec::Native, false },
    { "1.2.840.10008.1.2.2", "Explicit VR Big Endian", true, true, false, Codec::Native, false },
    { "1.2.840.10008.1.2.5", "RLE Lossless", true, false, false, Codec::Rle, false },
    { "1.2.840.10008.1.2.4.50", "JPEG Baseline (Process 1)", true, false, false, Codec::Jpeg, true },
    { "1.2.840.10008.1.2.4.51", "JPEG Extended (Process 2 & 4)", true, false, false, Codec::Jpeg, true },
    { "1.2.840.10008.1.2.4.57", "JPEG Lossless (Process 14)", true, false, false, Codec::Jpeg, false },
    { "1.2.840.10008.1.2.4.70", "JPEG Lossless (Process 14, SV1)", true, false, false, Codec::Jpeg, false },
    { "1.2.840.10008.1.2.4.80", "JPEG-LS Lossless", true, false, false, Codec::JpegLs, false },
    { "1.2.840.10008.1.2.4.81", "JPEG-LS Near-Lossless", true, false, false, Codec::JpegLs, true },
    { "1.2.840.10008.1.2.4.90", "JPEG 2000 (Lossless Only)", true, false, false, Codec::Jpeg2000, false },
    { "1.2.840.10008.1.2.4.91", "JPEG 2000", true, false, false, Codec::Jpeg2000, true },
  };
  return syntaxes;
}

const DicomTransferSyntax *
FindDicomTransferSyntax(const std::string & uid)
{
  for (const DicomTransferSyntax & s : DicomTransferSyntaxes())
  {
    if (uid == s.uid)
    {
      return &s;
    }
  }
  return nullptr;
}

} // namespace itk
