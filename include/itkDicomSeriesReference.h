/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomSeriesReference_h
#define itkDicomSeriesReference_h

#include <string>
#include <vector>

namespace itk
{
/** \class DicomSeriesReference
 * \brief What a DICOM object that refers to an image series needs of it: its frame of
 * reference, study and series, every instance, and the patient and study attributes to file
 * the new object beside it (same patient, same study).
 * \ingroup CurveFiducialRegistration
 */
struct DicomSeriesReference
{
  struct Instance
  {
    std::string sopClassUID, sopInstanceUID;
  };
  std::string           frameOfReferenceUID; ///< (0020,0052)
  std::string           studyInstanceUID;    ///< (0020,000D)
  std::string           seriesInstanceUID;   ///< (0020,000E)
  std::vector<Instance> instances;           ///< one per file of the series, in file order

  // Copied as they are (type 2 in the new object: empty when the series has none).
  std::string specificCharacterSet; ///< (0008,0005)
  std::string patientName, patientID, patientBirthDate, patientSex;
  std::string studyDate, studyTime, studyID, accessionNumber, referringPhysicianName;
  std::string laterality;       ///< (0020,0060), the series' own: empty when absent or unknown
  std::string bodyPartExamined; ///< (0018,0015), the series' own: empty when absent

  /** \brief A type 3 attribute of the Patient or Study entity the series' files carry. */
  struct Attribute
  {
    unsigned short group, element;
    std::string    vr, value;
  };
  /** The Patient and General Study modules' optional attributes the first file has (Patient
   * Age, Study Description, ...), copied so that the new object's patient and study are the
   * series' in every attribute (what dcentvfy compares). */
  std::vector<Attribute> patientAndStudyAttributes;
};

/** The reference of the series the given files hold, read with gdcm::Scanner (headers only).
 * Throws itk::ExceptionObject naming the file when one is not DICOM, lacks a SOP or series
 * UID, or when the files are of more than one series, study or frame of reference. */
DicomSeriesReference
ReadDicomSeriesReference(const std::vector<std::string> & fileNames);

/** The same for the DICOM files of `directory` (not its subdirectories) whose Series Instance
 * UID is `seriesUID`; with an empty `seriesUID` the directory must hold exactly one series.
 * The directory is scanned with ScanDicomDirectory first: files that are not DICOM images, and
 * slices its header check leaves out, are skipped (gdcm::Scanner aborts on some of those). */
DicomSeriesReference
ReadDicomSeriesReference(const std::string & directory, const std::string & seriesUID);

} // namespace itk

#endif
