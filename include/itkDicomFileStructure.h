/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomFileStructure_h
#define itkDicomFileStructure_h

#include <cstdint>
#include <string>

namespace itk
{
/** \class DicomFileStructure
 * \brief What a walk over the bytes of a DICOM Part 10 file found: its transfer syntax and
 * where its pixel data lie, or why the file is not well formed.
 *
 * GDCM's own parser asserts (aborts the process, Debian builds it with assertions on) on some
 * malformed element streams, e.g. a file meta element of VR UI with length 0xFFFF. This walk
 * reads nothing but tags, VRs and lengths: every element's length must fit in the file (or in its
 * sequence item), undefined lengths only where DICOM allows them (sequences, items, encapsulated
 * pixel data), sequences nested at most 16 deep, the file meta group explicit VR little endian.
 * Only a file it accepts is handed to GDCM.
 * \ingroup CurveFiducialRegistration
 */
struct DicomFileStructure
{
  std::string   fault;          ///< empty when the file is well formed, else what is wrong (and where)
  bool          unsupported = false; ///< well formed, but in a transfer syntax we do not read
  std::string   transferSyntax; ///< (0002,0010), trimmed
  bool          explicitVR = true;
  bool          encapsulated = false;         ///< compressed pixel data (fragments)
  bool          hasPixelData = false;         ///< (7FE0,0010) at the top level
  std::uint64_t pixelDataOffset = 0;          ///< of the value, from the start of the file
  std::uint64_t pixelDataLength = 0;          ///< declared (native pixel data), or the fragments' total
  std::uint64_t pixelDataAvailable = 0;       ///< bytes of it the file holds (< length: truncated)
  bool          needMore = false;             ///< the buffer ended before the walk could: give more of the file

  bool
  WellFormed() const
  {
    return fault.empty();
  }
};

/** Walk the `size` bytes at `data`, the beginning of a file of `fileSize` bytes (the walk stops
 * at native pixel data and needs nothing after their header; encapsulated fragments are walked
 * to their end). When the buffer ends before the walk, `needMore` is set: call again with more of
 * the file. Never reads outside the buffer. */
DicomFileStructure
WalkDicomFile(const unsigned char * data, std::uint64_t size, std::uint64_t fileSize);

} // namespace itk

#endif
