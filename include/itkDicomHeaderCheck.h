/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomHeaderCheck_h
#define itkDicomHeaderCheck_h

#include "cfrGeometry.h"

#include <cstdint>
#include <string>
#include <vector>

namespace itk
{
/** \class DicomFault
 * \brief One thing wrong with a DICOM file, the field it is in, and what it does to the series
 * (docs/dicom-input.md gives the rule):
 * - LeaveOut: the file is not a usable slice (not DICOM, empty, unreadable, malformed, not a
 *   CT/MR/PET image, pixel data that do not match Rows × Columns × Bits Allocated, ...). It is
 *   left out of its series with a warning; a series left with no slice is refused.
 * - RefuseSeries: the file is a slice whose geometry cannot be trusted (Pixel Spacing, Image
 *   Position or Image Orientation Patient missing or impossible). The whole series is refused:
 *   one slice placed wrongly would move the registration, and the same writer wrote the others.
 * - Warning: the series is read, the report says what was odd (a gap, a duplicate left out).
 * \ingroup CurveFiducialRegistration
 */
struct DicomFault
{
  enum class Effect
  {
    Warning,
    LeaveOut,
    RefuseSeries
  };
  std::string file;  ///< the path
  std::string field; ///< e.g. "Pixel Spacing (0028,0030)"; empty for the file as a whole
  std::string what;  ///< the fault, and what to do
  Effect      effect = Effect::LeaveOut;

  /** "file: field: what". */
  std::string
  Message() const;
  /** "field: what" (the message without the file). */
  std::string
  Detail() const;
};

/** \class DicomSliceHeader
 * \brief What one DICOM file's header says, read with GDCM up to its pixel data, and what is
 * wrong with it. The geometry is the file's own: each slice is placed by its Image Position and
 * Orientation Patient, not by its neighbours.
 * \ingroup CurveFiducialRegistration
 */
struct DicomSliceHeader
{
  std::string   file;
  std::uint64_t fileSize = 0;
  bool          isDicom = false; ///< a well-formed DICOM Part 10 file (whatever it holds)
  bool          isImage = false; ///< … of a CT, MR or PET image SOP class (a slice, maybe a damaged one)

  std::string transferSyntax;    ///< (0002,0010)
  std::string sopClassUID;       ///< (0008,0016)
  std::string sopInstanceUID;    ///< (0008,0018)
  std::string modality;          ///< (0008,0060)
  std::string seriesDescription; ///< (0008,103E)
  std::string seriesInstanceUID; ///< (0020,000E)
  std::string photometric;       ///< (0028,0004)

  unsigned rows = 0, columns = 0;                          ///< (0028,0010), (0028,0011)
  unsigned samplesPerPixel = 0, numberOfFrames = 1;        ///< (0028,0002), (0028,0008)
  unsigned bitsAllocated = 0, bitsStored = 0, highBit = 0; ///< (0028,0100..0102)
  unsigned pixelRepresentation = 0;                        ///< (0028,0103)
  double   rowSpacing = 0, columnSpacing = 0; ///< Pixel Spacing (0028,0030): between rows, between columns, mm
  double   sliceThickness = 0;                ///< (0018,0050), 0 when absent
  double   rescaleSlope = 1,
         rescaleIntercept = 0; ///< (0028,1053), (0028,1052): value = slope × stored + intercept; 1, 0 when absent
  cfr::Vector3 position = cfr::Vector3::Zero(); ///< Image Position Patient (0020,0032): first voxel's centre, LPS mm
  cfr::Vector3 rowDirection =
    cfr::Vector3::UnitX(); ///< Image Orientation Patient (0020,0037): along a row (column index grows)
  cfr::Vector3 columnDirection = cfr::Vector3::UnitY(); ///< … along a column (row index grows); both orthonormalised

  unsigned frameNumber = 0; ///< of a multi-frame file (Enhanced CT/MR): this header's frame, 1 …; 0: one slice a file
  std::string           stack; ///< of a multi-frame file with several stacks: this frame's (itkDicomEnhancedImage.h)
  std::vector<unsigned> dimensionIndex; ///< Dimension Index Values (0020,9157) of the frame

  std::uint64_t pixelDataLength = 0; ///< declared (native) or the fragments' total (compressed)
  bool          encapsulated = false;
  /** The lossy compression the pixels went through ("" when none is declared): the transfer
   * syntax's name, or Lossy Image Compression (0028,2110) = 01 and its method (0028,2114). */
  std::string lossyCompression;

  std::vector<DicomFault> faults; ///< empty: a usable slice

  bool
  Usable() const
  {
    return faults.empty();
  }
  /** Whether a fault leaves this file out (else, if any, it refuses the series). */
  bool
  LeftOut() const;
  /** The first fault, as a message ("" when usable). */
  std::string
  FirstFault() const;
  /** The first fault without the file name ("" when usable). */
  std::string
  FirstFaultDetail() const;

  cfr::Vector3
  Normal() const
  {
    return rowDirection.cross(columnDirection);
  }
  /** Rows × Columns × Samples × Frames × Bits Allocated / 8. */
  std::uint64_t
  DeclaredPixelBytes() const;
  /** The series it is listed and chosen as: the Series Instance UID, and "#stack" for a stack
   * of a multi-frame file holding several. */
  std::string
  SeriesKey() const
  {
    return stack.empty() ? seriesInstanceUID : seriesInstanceUID + "#" + stack;
  }
  /** The slice's plane: origin at its Image Position Patient, u along a row, v along a column. */
  cfr::ImagePlane
  Plane() const;
};

/** Read and check the header of one file, with GDCM only, before any ITK ImageIO touches it:
 * a walk over its element structure first (itkDicomFileStructure.h: GDCM asserts on some
 * malformed files), then GDCM's reader up to the pixel data, then the fields: a CT, MR or PET
 * image SOP class (0008,0016), one frame; Samples per Pixel 1, MONOCHROME1/2; Rows and Columns
 * 1…65535; Bits Allocated 8, 16 or 32, Bits Stored ≤ it (= 32 when 32: GDCM cannot mask 32-bit
 * pixels), High Bit = Bits Stored − 1; Pixel Representation 0 or 1; the pixel data exactly Rows ×
 * Columns × Bits Allocated / 8 bytes (one pad byte allowed) and all in the file; Rescale Slope and
 * Intercept finite, the slope not 0; a Series Instance UID; Pixel Spacing > 0 (≤ 1000 mm); Image
 * Position Patient three finite numbers (within ±1e6 mm); Image Orientation Patient two unit
 * vectors (within 1e-3) at right angles (within 1e-3). Reads at most the file's header (the walk
 * reads more only for compressed pixel data). Never throws: what is wrong is in `faults`. */
DicomSliceHeader
ReadDicomSliceHeader(const std::string & file);

/** ReadDicomSliceHeader on each file, in order; the headers that pass go to GDCM's probe
 * (itkDicomGdcmProbe.h) together, not one exchange per file. */
std::vector<DicomSliceHeader>
ReadDicomSliceHeaders(const std::vector<std::string> & files);

} // namespace itk

#endif
