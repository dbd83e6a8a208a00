/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomSeriesScan_h
#define itkDicomSeriesScan_h

#include "itkDicomHeaderCheck.h"
#include "itkMacro.h"

namespace itk
{
/** \class DicomInputRefused
 * \brief A DICOM series or file that cannot be registered safely; the description names the file
 * and the field (tools: exit 3).
 * \ingroup CurveFiducialRegistration
 */
class DicomInputRefused : public ExceptionObject
{
public:
  explicit DicomInputRefused(const std::string & message)
    : ExceptionObject(__FILE__, __LINE__, message, "DicomSeriesScan")
  {}
  const char *
  GetNameOfClass() const override
  {
    return "DicomInputRefused";
  }
};

/** \class DicomSeriesSummary
 * \brief One image series found in a directory.
 * \ingroup CurveFiducialRegistration
 */
struct DicomSeriesSummary
{
  std::string uid;         ///< Series Instance UID (0020,000E), "#stack" added for a stack of a multi-frame file
  std::string description; ///< Series Description (0008,103E)
  std::string modality;    ///< Modality (0008,0060)
  std::size_t numberOfFiles = 0;
  std::size_t numberOfFrames = 0; ///< of its multi-frame files (0: one slice a file)
};

/** \class DicomDirectoryScan
 * \brief Every file of a DICOM input (ListDicomInputFiles: a directory and its subfolders, or a
 * DICOMDIR's files) with its checked header, a multi-frame file as one header per frame: the one
 * pass over the input. The series, the files of each and their geometry all come from it.
 * \ingroup CurveFiducialRegistration
 */
struct DicomDirectoryScan
{
  std::string                   directory;
  std::vector<DicomSliceHeader> files; ///< every regular file, sorted by path (a multi-frame file: its frames)

  /** The image series (CT, MR, PET slices, damaged or not), in the order of their first file. */
  std::vector<DicomSeriesSummary>
  Series() const;
  /** The files that belong to no image series (not DICOM, empty, not an image object), as
   * warnings. */
  std::vector<DicomFault>
  FilesOutsideSeries() const;
};

/** Scan a DICOM input: ReadDicomSliceHeaders on the files ListDicomInputFiles gives for it (a
 * directory and its subfolders, a DICOMDIR's files, or one file). Throws DicomInputRefused when
 * `directory` is neither a readable directory nor a file. */
DicomDirectoryScan
ScanDicomDirectory(const std::string & directory);

/** \class DicomReadLimits
 * \brief How much memory a series may take.
 * \ingroup CurveFiducialRegistration
 */
struct DicomReadLimits
{
  std::uint64_t availableMemory = 0;  ///< bytes; 0: what the machine has available now (MemAvailable, cgroup limit)
  double        memoryFraction = 0.5; ///< of it, the float volume may take at most this much
};

/** \class DicomSeriesSlices
 * \brief The slices of one series that will be read, each with its own geometry, sorted along the
 * normal, and every warning about the series.
 * \ingroup CurveFiducialRegistration
 */
struct DicomSeriesSlices
{
  std::string                   uid;
  std::vector<DicomSliceHeader> slices;                         ///< used, sorted by position along `normal`
  std::vector<double>           positions;                      ///< slices[k].position · normal, mm, increasing
  cfr::Vector3                  normal = cfr::Vector3::UnitZ(); ///< row × column direction of the series
  std::vector<DicomFault>       warnings;       ///< files left out, duplicates collapsed, gaps, uneven steps, tilt
  std::uint64_t                 floatBytes = 0; ///< the volume's size as float voxels

  std::vector<std::string>
  FileNames() const;
  /** The slice planes, in order (origin: each slice's own Image Position Patient). */
  std::vector<cfr::ImagePlane>
  Planes() const;
};

/** Check the files of one series and choose the slices to read, by the rule of
 * docs/dicom-input.md:
 * - a file with a LeaveOut fault is left out with a warning;
 * - a slice with a RefuseSeries fault (Pixel Spacing, Image Position/Orientation Patient) refuses
 *   the series;
 * - the slices must agree in Rows/Columns, orientation (1e-4) and pixel spacing (1e-4 relative):
 *   a slice that differs from the others refuses the series, naming it;
 * - slices at one position (within 1e-3 mm along the normal): one file copied twice (the same SOP
 *   Instance UID) is collapsed to one with a warning; two different slices there refuse the series;
 * - gaps, uneven steps and origins that move across the plane (gantry tilt) are warnings: each
 *   slice is placed at its own position;
 * - the volume as float must fit in `limits`.
 * Throws DicomInputRefused naming the file and the field. */
DicomSeriesSlices
CheckDicomSeries(const std::vector<DicomSliceHeader> & files, const std::string & uid,
                 const DicomReadLimits & limits = {});

/** The files of `uid` (a series' SeriesKey: its UID, "#stack" for one stack of several) in a scan, through
 * CheckDicomSeries; the files outside every series are added to the warnings. Throws DicomInputRefused if the scan
 * holds no such series. */
DicomSeriesSlices
SelectDicomSeries(const DicomDirectoryScan & scan, const std::string & uid, const DicomReadLimits & limits = {});

/** The memory available to this process now, in bytes: MemAvailable from /proc/meminfo, lowered to
 * the cgroup's limit if one is set. */
std::uint64_t
AvailableMemory();

/** "" when `bytes` fit in `limits`, else why not: "need 12.0 GiB, more than 50% of the 3.1 GiB
 * available". */
std::string
MemoryShortfall(std::uint64_t bytes, const DicomReadLimits & limits = {});

} // namespace itk

#endif
