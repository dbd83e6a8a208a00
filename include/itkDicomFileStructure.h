/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomFileStructure_h
#define itkDicomFileStructure_h

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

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
 * The data set is walked in its transfer syntax (itkDicomTransferSyntax.h): big endian lengths
 * read as such, a deflated data set walked inflated (what GDCM parses is then what was walked).
 * Only a file it accepts is handed to GDCM.
 * \ingroup CurveFiducialRegistration
 */
struct DicomFileStructure
{
  std::string   fault;               ///< empty when the file is well formed, else what is wrong (and where)
  bool          unsupported = false; ///< well formed, but in a transfer syntax we do not read
  std::string   transferSyntax;      ///< (0002,0010), trimmed
  bool          explicitVR = true;
  bool          bigEndian = false;      ///< the data set after the file meta group is big endian
  bool          deflated = false;       ///< … is deflated; the offsets below are into it inflated
  bool          encapsulated = false;   ///< compressed pixel data (fragments)
  bool          hasPixelData = false;   ///< (7FE0,0010) at the top level
  std::uint64_t pixelDataOffset = 0;    ///< of the value, from the start of the file
  std::uint64_t pixelDataLength = 0;    ///< declared (native pixel data), or the fragments' total
  std::uint64_t pixelDataAvailable = 0; ///< bytes of it the file holds (< length: truncated)
  /** Compressed pixel data: each fragment's value (offset from the start of the file, length),
   * the Basic Offset Table first. */
  std::vector<std::pair<std::uint64_t, std::uint64_t>> fragments;
  bool needMore = false; ///< the buffer ended before the walk could: give more of the file

  bool
  WellFormed() const
  {
    return fault.empty();
  }
};

/** Walk the `size` bytes at `data`, the beginning of a file of `fileSize` bytes (the walk stops
 * at native pixel data and needs nothing after their header; encapsulated fragments are walked
 * to their end; a deflated data set needs the whole file). When the buffer ends before the walk, `needMore` is set:
 * call again with more of the file. Never reads outside the buffer. */
DicomFileStructure
WalkDicomFile(const unsigned char * data, std::uint64_t size, std::uint64_t fileSize);

/** Why one RLE Lossless frame (DICOM PS3.5 Annex G: a 64-byte header, then its segments) would
 * not decode to `segments` segments of exactly `segmentBytes` bytes each, or "" when it does.
 * GDCM's RLE decoder trusts the header (it divides by the segment count) and asserts that every
 * segment ends exactly at its size, so a frame must pass this dry run before GDCM decodes it:
 * 1 to 15 segments, as many as the pixel format needs, the first at byte 64, each run read
 * inside its own segment and the frame, and no run past the segment's size. */
std::string
RleFrameFault(const unsigned char * frame, std::uint64_t length, unsigned segments, std::uint64_t segmentBytes);

} // namespace itk

#endif
