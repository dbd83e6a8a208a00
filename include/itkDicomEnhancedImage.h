/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomEnhancedImage_h
#define itkDicomEnhancedImage_h

#include "itkDicomHeaderCheck.h"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace gdcm
{
class DataSet;
class ImageReader;
class PixelFormat;
} // namespace gdcm

namespace itk
{
/** Whether a SOP Class UID is a multi-frame image read frame by frame: Enhanced CT, Enhanced MR,
 * Legacy Converted Enhanced CT or MR Image Storage. */
bool
IsMultiFrameImageSopClass(const std::string & sopClassUID);

/** The frames of a multi-frame file whose file-level header `file` passed the checks of its
 * identity, pixel module and pixel data: one header per frame, each a copy of `file` with
 * `frameNumber` set and the frame's own Plane Position, Plane Orientation, Pixel Measures and
 * Pixel Value Transformation (its per-frame functional group, else the shared one), Stack ID and
 * Dimension Index Values (Frame Content). Each frame is checked as a single-frame header is (the
 * geometry refuses the series, the rescale leaves the frame out), the fault's field naming the
 * frame. A file whose Per-frame Functional Groups Sequence is missing or does not hold one item
 * per frame gets a LeaveOut fault and no frame. Several stacks (Stack IDs, or frames of different
 * orientations) give each frame its `stack`: the Stack ID, or 1, 2, … in the order of their
 * first frame; one stack leaves `stack` empty. */
std::vector<DicomSliceHeader>
ReadMultiFrameHeaders(const gdcm::DataSet & dataSet, DicomSliceHeader & file);

/** The memory a read of `slices` takes besides its volume to decode its largest multi-frame file
 * (GDCM's copy of its pixel data and the decoded one: twice its stored bytes); 0 without one. */
std::uint64_t
MultiFrameDecodeBytes(const std::vector<DicomSliceHeader> & slices);

/** \class DicomMultiFrameDecoder
 * \brief The frames of a series' multi-frame files, each file decoded once by GDCM (at the first
 * of its frames asked for) and released when its last frame has been copied out. Thread safe:
 * frames of one file wait for its one decode, frames of different files do not wait for each other.
 * \ingroup CurveFiducialRegistration
 */
class DicomMultiFrameDecoder
{
public:
  /** The multi-frame files among `slices` (the frames of a checked series), each with its count. */
  explicit DicomMultiFrameDecoder(const std::vector<DicomSliceHeader> & slices);
  ~DicomMultiFrameDecoder();
  DicomMultiFrameDecoder(const DicomMultiFrameDecoder &) = delete;
  DicomMultiFrameDecoder &
  operator=(const DicomMultiFrameDecoder &) = delete;

  /** The stored bytes of `frame` (a header with frameNumber > 0) into `raw`, their format into
   * `format`; `reader` decodes the file if it is not decoded yet (so that it holds the file's
   * data set afterwards). Throws ExceptionObject naming the file when GDCM cannot decode it or its
   * pixel data are not Rows × Columns × Number of Frames pixels of one sample. */
  void
  CopyFrame(const DicomSliceHeader & frame, gdcm::ImageReader & reader, std::vector<char> & raw,
            gdcm::PixelFormat & format);

private:
  struct File;
  std::map<std::string, std::unique_ptr<File>> m_Files;
};

} // namespace itk

#endif
