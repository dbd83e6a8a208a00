/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialImageFile_h
#define itkCurveFiducialImageFile_h

#include "itkCommand.h"
#include "itkImage.h"

#include <string>
#include <vector>

namespace itk
{
/** The image type of the whole pipeline: intensities as float (CT in HU after rescale). */
using CurveFiducialImageType = Image<float, 3>;

/** \class DicomSeriesInfo
 * \brief One DICOM series found in a directory.
 * \ingroup CurveFiducialRegistration
 */
struct DicomSeriesInfo
{
  std::string uid;         ///< Series Instance UID (0020|000e)
  std::string description; ///< Series Description (0008|103e)
  std::string modality;    ///< Modality (0008|0060)
  std::size_t numberOfFiles = 0;
};

/** The DICOM series in `directory` (not recursive). Throws itk::ExceptionObject if the
 * directory does not exist. An empty vector if it holds no DICOM file.
 * \ingroup CurveFiducialRegistration */
std::vector<DicomSeriesInfo>
ListDicomSeries(const std::string & directory);

/** A human-readable list of the series in a directory (one per line), for messages. */
std::string
DescribeDicomSeries(const std::vector<DicomSeriesInfo> & series);

/** Read an image for fiducial detection.
 *
 * - A directory: a DICOM series, read with GDCMSeriesFileNames (plain Series Instance UIDs,
 *   no series details), ImageSeriesReader and GDCMImageIO. Slices are sorted by their
 *   position along the slice normal (Image Position Patient projected on the normal from
 *   Image Orientation Patient), whatever the file names or their order; the slice spacing is
 *   the distance between the first and last slice divided by the number of gaps. With
 *   several series, `seriesUID` chooses one; without it the call throws, listing every series
 *   with its description, modality and number of files.
 * - A single DICOM file (one slice, the interventional-MRI case): its plane from Image
 *   Position/Orientation Patient; the third spacing is whatever GDCM reports (slice
 *   thickness or 1), and the detector reads Slice Thickness (0018|0050) from the image's
 *   meta-data dictionary, which is kept.
 * - NRRD, NIfTI or MetaImage files through ITK's image IO (space directions → LPS).
 *
 * Geometry is kept exactly: origin, spacing and (oblique) direction cosines in LPS.
 * Rescale Slope/Intercept are applied by GDCMImageIO, so CT comes out in Hounsfield units.
 * `progress`, if given, observes the reader's ProgressEvent.
 * \ingroup CurveFiducialRegistration */
CurveFiducialImageType::Pointer
ReadCurveFiducialImage(const std::string & path, const std::string & seriesUID = "", Command * progress = nullptr);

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
  int         seriesNumber = 1;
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
 * Intercept −1024 / Slope 1 on int16. UIDs are kept as given (KeepOriginalUIDOn).
 * A new directory is written under a temporary name and renamed; into an existing
 * directory the files are written aside and moved in (an existing file name is an error).
 * \ingroup CurveFiducialRegistration */
void
WriteDicomSeries(const CurveFiducialImageType * image, const std::string & directory, const DicomWriteOptions & options);

} // namespace itk

#endif
