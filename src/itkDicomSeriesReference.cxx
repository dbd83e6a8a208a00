/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomSeriesReference.h"

#include "itkDicomSeriesScan.h"

#include "itkMacro.h"

#include "gdcmScanner.h"

#include <algorithm>
#include <iterator>
#include <set>

namespace itk
{
namespace
{
const gdcm::Tag SOPClassUID(0x0008, 0x0016), SOPInstanceUID(0x0008, 0x0018), SeriesUID(0x0020, 0x000e),
  StudyUID(0x0020, 0x000d), FrameOfReferenceUID(0x0020, 0x0052), CharacterSet(0x0008, 0x0005),
  PatientName(0x0010, 0x0010), PatientID(0x0010, 0x0020), BirthDate(0x0010, 0x0030), Sex(0x0010, 0x0040),
  StudyDate(0x0008, 0x0020), StudyTime(0x0008, 0x0030), StudyID(0x0020, 0x0010), Accession(0x0008, 0x0050),
  Referring(0x0008, 0x0090), Laterality(0x0020, 0x0060), BodyPart(0x0018, 0x0015);

// The Patient and General Study modules' type 3 text attributes, and their VRs.
const struct
{
  gdcm::Tag    tag;
  const char * vr;
} OptionalPatientAndStudy[] = {
  { gdcm::Tag(0x0010, 0x0021), "LO" }, // Issuer of Patient ID
  { gdcm::Tag(0x0010, 0x0032), "TM" }, // Patient's Birth Time
  { gdcm::Tag(0x0010, 0x1000), "LO" }, // Other Patient IDs
  { gdcm::Tag(0x0010, 0x1001), "PN" }, // Other Patient Names
  { gdcm::Tag(0x0010, 0x2160), "SH" }, // Ethnic Group
  { gdcm::Tag(0x0010, 0x4000), "LT" }, // Patient Comments
  { gdcm::Tag(0x0010, 0x2201), "LO" }, // Patient Species Description
  { gdcm::Tag(0x0010, 0x0200), "CS" }, // Quality Control Subject
  { gdcm::Tag(0x0012, 0x0062), "CS" }, // Patient Identity Removed
  { gdcm::Tag(0x0008, 0x1030), "LO" }, // Study Description
  { gdcm::Tag(0x0008, 0x1048), "PN" }, // Physician(s) of Record
  { gdcm::Tag(0x0008, 0x1060), "PN" }, // Name of Physician(s) Reading Study
  { gdcm::Tag(0x0032, 0x1032), "PN" }, // Requesting Physician
  { gdcm::Tag(0x0008, 0x1080), "LO" }, // Admitting Diagnoses Description
  { gdcm::Tag(0x0010, 0x1010), "AS" }, // Patient's Age
  { gdcm::Tag(0x0010, 0x1020), "DS" }, // Patient's Size
  { gdcm::Tag(0x0010, 0x1030), "DS" }, // Patient's Weight
  { gdcm::Tag(0x0010, 0x2180), "SH" }, // Occupation
  { gdcm::Tag(0x0010, 0x21b0), "LT" }, // Additional Patient History
  { gdcm::Tag(0x0010, 0x2000), "LO" }, // Medical Alerts
  { gdcm::Tag(0x0010, 0x2110), "LO" }, // Allergies
};

[[noreturn]] void
Fail(const std::string & message)
{
  throw ExceptionObject(__FILE__, __LINE__, message, ITK_LOCATION);
}

// A value as the scanner found it, without DICOM's padding.
std::string
Value(const gdcm::Scanner & scanner, const std::string & file, const gdcm::Tag & tag)
{
  const char * v = scanner.GetValue(file.c_str(), tag);
  std::string  s = v ? v : "";
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0'))
  {
    s.pop_back();
  }
  return s;
}

void
Scan(gdcm::Scanner & scanner, const std::vector<std::string> & fileNames)
{
  for (const gdcm::Tag & t : { SOPClassUID,
                               SOPInstanceUID,
                               SeriesUID,
                               StudyUID,
                               FrameOfReferenceUID,
                               CharacterSet,
                               PatientName,
                               PatientID,
                               BirthDate,
                               Sex,
                               StudyDate,
                               StudyTime,
                               StudyID,
                               Accession,
                               Referring,
                               Laterality,
                               BodyPart })
  {
    scanner.AddTag(t);
  }
  for (const auto & a : OptionalPatientAndStudy)
  {
    scanner.AddTag(a.tag);
  }
  if (!scanner.Scan(fileNames))
  {
    Fail("cannot scan the DICOM files");
  }
}

DicomSeriesReference
FromScan(const gdcm::Scanner & scanner, const std::vector<std::string> & fileNames)
{
  if (fileNames.empty())
  {
    Fail("no DICOM files to refer to");
  }
  DicomSeriesReference  reference;
  std::set<std::string> seen;
  for (std::size_t k = 0; k < fileNames.size(); ++k)
  {
    const std::string & file = fileNames[k];
    if (!scanner.IsKey(file.c_str()))
    {
      Fail(file + " is not a DICOM file");
    }
    const DicomSeriesReference::Instance instance = { Value(scanner, file, SOPClassUID),
                                                      Value(scanner, file, SOPInstanceUID) };
    if (instance.sopClassUID.empty() || instance.sopInstanceUID.empty() || Value(scanner, file, SeriesUID).empty() ||
        Value(scanner, file, StudyUID).empty())
    {
      Fail(file + " lacks its SOP Class, SOP Instance, Series or Study Instance UID");
    }
    if (!seen.insert(instance.sopInstanceUID).second)
    {
      Fail(file + " repeats the SOP Instance UID " + instance.sopInstanceUID + " of another file");
    }
    reference.instances.push_back(instance);
    const std::pair<std::string *, const gdcm::Tag *> same[] = { { &reference.seriesInstanceUID, &SeriesUID },
                                                                 { &reference.studyInstanceUID, &StudyUID },
                                                                 { &reference.frameOfReferenceUID,
                                                                   &FrameOfReferenceUID } };
    for (const auto & s : same)
    {
      const std::string v = Value(scanner, file, *s.second);
      if (k > 0 && v != *s.first)
      {
        Fail(file + " is of another series, study or frame of reference than " + fileNames.front() + " (" + v +
             " against " + *s.first + "): refer to one series");
      }
      *s.first = v;
    }
  }
  const std::string & first = fileNames.front();
  reference.specificCharacterSet = Value(scanner, first, CharacterSet);
  reference.patientName = Value(scanner, first, PatientName);
  reference.patientID = Value(scanner, first, PatientID);
  reference.patientBirthDate = Value(scanner, first, BirthDate);
  reference.patientSex = Value(scanner, first, Sex);
  reference.studyDate = Value(scanner, first, StudyDate);
  reference.studyTime = Value(scanner, first, StudyTime);
  reference.studyID = Value(scanner, first, StudyID);
  reference.accessionNumber = Value(scanner, first, Accession);
  reference.referringPhysicianName = Value(scanner, first, Referring);
  reference.laterality = Value(scanner, first, Laterality);
  reference.bodyPartExamined = Value(scanner, first, BodyPart);
  for (const auto & a : OptionalPatientAndStudy)
  {
    const std::string v = Value(scanner, first, a.tag);
    if (!v.empty())
    {
      reference.patientAndStudyAttributes.push_back({ a.tag.GetGroup(), a.tag.GetElement(), a.vr, v });
    }
  }
  return reference;
}
} // namespace

DicomSeriesReference
ReadDicomSeriesReference(const std::vector<std::string> & sliceFiles)
{
  // The frames of a multi-frame file are one instance: the file once.
  std::vector<std::string> fileNames;
  std::set<std::string>    seen;
  std::copy_if(sliceFiles.begin(), sliceFiles.end(), std::back_inserter(fileNames), [&](const std::string & f) {
    return seen.insert(f).second;
  });
  gdcm::Scanner scanner;
  Scan(scanner, fileNames);
  return FromScan(scanner, fileNames);
}

DicomSeriesReference
ReadDicomSeriesReference(const std::string & directory, const std::string & seriesUID)
{
  // The header check first: gdcm::Scanner asserts on some broken files, as GDCMImageIO does.
  const DicomDirectoryScan scan = ScanDicomDirectory(directory);
  std::set<std::string>    series;
  std::vector<std::string> chosen;
  for (const DicomSliceHeader & h : scan.files)
  {
    if (!h.isImage || h.LeftOut())
    {
      continue; // not DICOM, not an image, or a slice the read leaves out too
    }
    series.insert(h.seriesInstanceUID);
    if (seriesUID.empty() || h.seriesInstanceUID == seriesUID)
    {
      chosen.push_back(h.file);
    }
  }
  if (seriesUID.empty() && series.size() > 1)
  {
    std::string list;
    for (const std::string & s : series)
    {
      list += (list.empty() ? "" : ", ") + s;
    }
    Fail(directory + " holds several series (" + list + "): say which one");
  }
  if (chosen.empty())
  {
    Fail(directory + " holds no usable DICOM image" +
         (seriesUID.empty() ? std::string() : " of the series " + seriesUID));
  }
  return ReadDicomSeriesReference(chosen);
}

} // namespace itk
