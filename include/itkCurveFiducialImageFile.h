/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialImageFile_h
#define itkCurveFiducialImageFile_h

#include "itkCommand.h"
#include "itkDicomSeriesPixels.h"
#include "itkDicomSeriesScan.h"
#include "itkImage.h"

#include <string>
#include <vector>

namespace itk
{
/** The float image type (CT in HU after rescale): ReadCurveFiducialImage's, the phantom's. The
 * tools keep a volume in the type it is stored in (ReadCurveFiducialImageInStoredType). */
using CurveFiducialImageType = Image<float, 3>;

/** One DICOM image series found in a directory (itkDicomSeriesScan.h). */
using DicomSeriesInfo = DicomSeriesSummary;

/** The DICOM image series in `directory` (not recursive), from one scan of its headers
 * (ScanDicomDirectory). Throws itk::ExceptionObject if the directory does not exist. An empty
 * vector if it holds no DICOM image.
 * \ingroup CurveFiducialRegistration */
std::vector<DicomSeriesInfo>
ListDicomSeries(const std::string & directory);

/** A human-readable list of the series in a directory (one per line), for messages. */
std::string
DescribeDicomSeries(const std::vector<DicomSeriesInfo> & series);

/** Read an image for fiducial detection; what the path is, CurveFiducialInputKindOf decides
 * (itkCurveFiducialInputKind.h).
 *
 * - A directory: a DICOM series. One scan of the directory checks every file's header with
 *   GDCM before any image IO touches it, chooses the series (`seriesUID`, or the only one; with
 *   several the call throws DicomSeriesChoiceNeeded, listing each with its description, modality
 *   and number of files),
 *   and decides by the rule of docs/dicom-input.md which files are left out (with a warning)
 *   and whether the series is refused (DicomInputRefused, naming the file and the field). The
 *   slices it keeps are read, sorted by their position along the normal, each file parsed once
 *   by GDCM's image reader (ReadDicomSeriesPixels, itkDicomSeriesPixels.h). The volume's grid spaces them evenly; each
 * slice's own plane (its Image Position and Orientation Patient) is attached to the image (AttachedSlicePlanes), so
 * gaps, uneven steps and gantry tilt stay exact for the registration.
 * - A single DICOM file (one slice, the interventional-MRI case): the same check, then its plane
 *   from Image Position/Orientation Patient; the third spacing is whatever GDCM reports (slice
 *   thickness or 1), and the detector reads Slice Thickness (0018|0050) from the image's
 *   meta-data dictionary, which is kept.
 * - NRRD (.nrrd, .nhdr), NIfTI (.nii, .nii.gz) or MetaImage (.mha, .mhd) files, by their
 *   extension (space directions → LPS); no other reader is offered the file (GDCM's would assert
 *   on some).
 *
 * Before anything is allocated, the volume as float must fit in half the memory available.
 * Geometry is kept exactly: origin, spacing and (oblique) direction cosines in LPS.
 * Rescale Slope/Intercept are applied as GDCMImageIO applies them, so CT comes out in Hounsfield
 * units. The voxels are float here: ReadCurveFiducialImageInStoredType without the conversion.
 * What the read warned about is kept with the image (ReadWarnings), and for DICOM the file of
 * each slice (SliceFiles). `progress`, if given, observes the reader's ProgressEvent.
 * \ingroup CurveFiducialRegistration */
CurveFiducialImageType::Pointer
ReadCurveFiducialImage(const std::string & path, const std::string & seriesUID = "", Command * progress = nullptr);

/** ReadCurveFiducialImage without the conversion to float: the image in the type its voxels
 * are stored in — Image<short, 3> or Image<unsigned short, 3> when the stored values and their
 * integer rescale fit (DICOM: the rule of ReadDicomSeriesPixels; a volume file of short or
 * unsigned short), else Image<float, 3>. VisitCurveFiducialImage (itkCurveFiducialPixelTypes.h)
 * calls a function with it in its type. The same notes are attached (ReadWarnings, SliceFiles,
 * AttachedSlicePlanes).
 * \ingroup CurveFiducialRegistration */
ImageBase<3>::Pointer
ReadCurveFiducialImageInStoredType(const std::string & path, const std::string & seriesUID = "",
                                   Command * progress = nullptr);

/** ReadCurveFiducialImageInStoredType without the volume, for a DICOM directory or file: the
 * same checks, then each slice handed to `consumer` as it is decoded (StreamDicomSeriesPixels,
 * itkDicomSeriesPixels.h: the values ReadCurveFiducialImageInStoredType puts in that slice).
 * Returns the grid, with the same notes attached (ReadWarnings, SliceFiles,
 * AttachedSlicePlanes) and no pixels (the volume if `consumer` keeps it:
 * DicomSeriesVolumeKeeper). Returns null for a volume file (nothing consumed), or
 * when the series needs float after its first slice (some slices consumed): read the volume
 * then. Throws as ReadCurveFiducialImageInStoredType.
 * \ingroup CurveFiducialRegistration */
ImageBase<3>::Pointer
StreamCurveFiducialImageSlices(const std::string & path, const std::string & seriesUID,
                               DicomSeriesSliceConsumer & consumer, Command * progress = nullptr);

/** The warnings of the read of `image` (files left out, gaps, uneven steps, tilt, …; each names
 * the file and the field), none for an image not read by ReadCurveFiducialImage. */
std::vector<std::string>
ReadWarnings(const ImageBase<3> * image);

/** The file each slice of `image` was read from (a DICOM series or file), none for a volume file. */
std::vector<std::string>
SliceFiles(const ImageBase<3> * image);

/** Write an image file (NRRD, NIfTI, MetaImage, ...; the extension chooses), through a
 * temporary name in the same directory and a rename: never a half-written file. */
void
WriteCurveFiducialImage(const CurveFiducialImageType * image, const std::string & path, bool compress = true);

/** \class DicomWriteOptions
 * \brief How WriteDicomSeries labels a series. Empty UIDs are generated.
 * \ingroup CurveFiducialRegistration
 */
struct DicomWriteOptions
{
  std::string modality = "CT"; ///< "CT" (values in HU, stored with Rescale Intercept −1024) or "MR"
  std::string seriesDescription = "CurveFiducialRegistration phantom";
  std::string seriesInstanceUID;
  std::string studyInstanceUID;
  std::string frameOfReferenceUID;
  std::string studyDate; ///< YYYYMMDD of the study and series; empty: the day of writing
  std::string studyTime; ///< HHMMSS of the study and series; empty: the time of writing
  int         seriesNumber = 1;
  /** Body Part Examined: the phantom is imaged whole (an unpaired part, so no Laterality). */
  std::string bodyPartExamined = "WHOLEBODY";
  std::string patientName = "Phantom^CurveFiducial";
  std::string patientID = "CFR-PHANTOM";
  double      sliceThickness = 0; ///< mm; 0: the spacing along index axis 2
  std::string fileNamePrefix = "IMG";
  /** Number the files against the slice order (tests that readers sort by position). */
  bool reverseFileOrder = false;
};

/** Write a 3D image as a DICOM series, one file per slice (index axis 2), with the tags of
 * docs/conventions.md: SOP Class UID (CT or MR Image Storage, so that GDCM keeps the
 * geometry), Modality, Study/Series/Frame-of-Reference UIDs, a SOP Instance UID per slice,
 * Image Position Patient per slice, Image Orientation Patient from the first two direction
 * columns, Slice Thickness, Spacing Between Slices, MONOCHROME2, and for CT Rescale
 * Intercept −1024 / Slope 1 on int16; and the other type 1 and 2 attributes of the CT or MR
 * Image IOD (dciodvfy and dcentvfy find nothing to report): one study and series date and time
 * for every slice, Study ID, Manufacturer, Patient Position HFS, Body Part Examined, Acquisition
 * Number, for MR the sequence attributes of a computed image ("RM", "NONE"), the unknown ones
 * empty. UIDs are kept as given (KeepOriginalUIDOn).
 * A new directory is written under a temporary name and renamed; into an existing
 * directory the files are written aside and moved in (an existing file name is an error).
 * \ingroup CurveFiducialRegistration */
void
WriteDicomSeries(const CurveFiducialImageType * image, const std::string & directory,
                 const DicomWriteOptions & options);

} // namespace itk

#endif
