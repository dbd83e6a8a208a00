/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomTransferSyntax_h
#define itkDicomTransferSyntax_h

#include <string>
#include <vector>

namespace itk
{
/** \class DicomTransferSyntax
 * \brief One transfer syntax GDCM 3.0.21 decodes and the library reads: how its data set is
 * encoded, how its pixel data are compressed, and whether that compression may lose values
 * (docs/dicom-input.md has the table).
 * \ingroup CurveFiducialRegistration
 */
struct DicomTransferSyntax
{
  enum class Codec
  {
    Native,  ///< uncompressed pixel data
    Rle,     ///< RLE Lossless (PS3.5 Annex G)
    Jpeg,    ///< ISO 10918-1, the processes of the UID
    JpegLs,  ///< ISO 14495-1
    Jpeg2000 ///< ISO 15444-1
  };
  const char * uid;
  const char * name;
  bool         explicitVR;
  bool         bigEndian;
  bool         deflated; ///< the data set after the file meta group is zlib-deflated
  Codec        codec;
  bool         lossy; ///< the syntax allows lost values: the series is read with a warning
};

/** The transfer syntax of `uid` (trimmed), or null when it is not one the library reads. */
const DicomTransferSyntax *
FindDicomTransferSyntax(const std::string & uid);

/** Every transfer syntax the library reads, in the order of docs/dicom-input.md's table. */
const std::vector<DicomTransferSyntax> &
DicomTransferSyntaxes();

} // namespace itk

#endif
