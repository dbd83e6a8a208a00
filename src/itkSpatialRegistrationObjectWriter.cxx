/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkSpatialRegistrationObjectWriter.h"

#include "cfrFileUtilities.h"

#include "gdcmFile.h"
#include "gdcmSequenceOfItems.h"
#include "gdcmUIDGenerator.h"
#include "gdcmWriter.h"
#include "vnl/vnl_det.h"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>

namespace itk
{
namespace
{
const char * const SpatialRegistrationStorage = "1.2.840.10008.5.1.4.1.1.66.1";

// Padded to an even length as DICOM requires: UIDs with a NUL, other text with a space.
void
Put(gdcm::DataSet & ds, uint16_t group, uint16_t element, gdcm::VR vr, std::string value)
{
  if (value.size() % 2)
  {
    value += vr == gdcm::VR::UI ? '\0' : ' ';
  }
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(vr);
  de.SetByteValue(value.data(), uint32_t(value.size()));
  ds.Replace(de);
}

void
PutSequence(gdcm::DataSet & ds, uint16_t group, uint16_t element, const std::vector<gdcm::DataSet> & items)
{
  gdcm::SmartPointer<gdcm::SequenceOfItems> sequence = new gdcm::SequenceOfItems;
  sequence->SetLengthToUndefined();
  for (const gdcm::DataSet & nested : items)
  {
    gdcm::Item item;
    item.SetVLToUndefined();
    item.SetNestedDataSet(nested);
    sequence->AddItem(item);
  }
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(gdcm::VR::SQ);
  de.SetValue(*sequence);
  de.SetVLToUndefined();
  ds.Replace(de);
}

// A Decimal String value: at most 16 characters, as many significant digits as fit.
std::string
DecimalString(double v)
{
  char text[64];
  for (int digits = 16; digits > 1; --digits)
  {
    std::snprintf(text, sizeof text, "%.*g", digits, v);
    if (std::string(text).size() <= 16)
    {
      break;
    }
  }
  return text;
}

std::string
NewUID()
{
  gdcm::UIDGenerator generator;
  return generator.Generate();
}

std::string
Now(const char * format)
{
  const std::time_t now = std::time(nullptr);
  std::tm           local{};
  localtime_r(&now, &local);
  char text[32];
  std::strftime(text, sizeof text, format, &local);
  return text;
}

gdcm::DataSet
InstanceReference(const DicomSeriesReference::Instance & instance)
{
  gdcm::DataSet item;
  Put(item, 0x0008, 0x1150, gdcm::VR::UI, instance.sopClassUID);
  Put(item, 0x0008, 0x1155, gdcm::VR::UI, instance.sopInstanceUID);
  return item;
}

[[noreturn]] void
Fail(const std::string & message)
{
  throw ExceptionObject(__FILE__, __LINE__, message, ITK_LOCATION);
}
/** The identity of the object written: its UIDs, the robot's frame and when it was made. */
struct ObjectIdentity
{
  std::string robotFrame, sopInstanceUID, seriesInstanceUID, date, time;
  int         seriesNumber = 0;
};

/** A RIGID registration matrix must be finite, a rotation (no reflection) and a translation. */
void
CheckRigid(const SpatialRegistrationObjectWriter::TransformType & transform, const std::string & where)
{
  const auto &       m = transform.GetMatrix();
  vnl_matrix<double> rotation = m.GetVnlMatrix().as_matrix();
  bool               finite = true;
  for (unsigned int r = 0; r < 3; ++r)
  {
    finite = finite && std::isfinite(transform.GetOffset()[r]);
    for (unsigned int c = 0; c < 3; ++c)
    {
      finite = finite && std::isfinite(m(r, c));
    }
  }
  const double deviation =
    (rotation.transpose() * rotation - vnl_matrix<double>(3, 3).set_identity()).absolute_value_max();
  if (!finite || !(deviation <= 1e-6) || vnl_det(m.GetVnlMatrix()) < 0)
  {
    Fail(where + ": the transform is not a rigid motion (a RIGID matrix must be a rotation and a translation)");
  }
}

/** The registered series must be given with valid UIDs, and the robot's frame (if set) be a
 * valid UID other than the image's own frame. */
void
CheckSeries(const DicomSeriesReference & s, const std::string & robotFrame, const std::string & where)
{
  if (s.seriesInstanceUID.empty() || s.studyInstanceUID.empty() || s.instances.empty())
  {
    Fail(where + ": the registered series is not given (its study and series UIDs and instances)");
  }
  for (const std::string & uid : { s.seriesInstanceUID, s.studyInstanceUID })
  {
    if (!gdcm::UIDGenerator::IsValid(uid.c_str()))
    {
      Fail(where + ": \"" + uid + "\" of the registered series is not a valid UID");
    }
  }
  if (!robotFrame.empty() && !gdcm::UIDGenerator::IsValid(robotFrame.c_str()))
  {
    Fail(where + ": \"" + robotFrame + "\" is not a valid UID (digits and dots, at most 64 characters)");
  }
  if (!robotFrame.empty() && robotFrame == s.frameOfReferenceUID)
  {
    Fail(where + ": the robot's frame of reference cannot be the image's own (" + s.frameOfReferenceUID + ")");
  }
}

/** The SOP Common module. */
void
PutSopCommon(gdcm::DataSet & ds, const DicomSeriesReference & s, const ObjectIdentity & id)
{
  if (!s.specificCharacterSet.empty())
  {
    Put(ds, 0x0008, 0x0005, gdcm::VR::CS, s.specificCharacterSet);
  }
  Put(ds, 0x0008, 0x0012, gdcm::VR::DA, id.date);
  Put(ds, 0x0008, 0x0013, gdcm::VR::TM, id.time);
  Put(ds, 0x0008, 0x0016, gdcm::VR::UI, SpatialRegistrationStorage);
  Put(ds, 0x0008, 0x0018, gdcm::VR::UI, id.sopInstanceUID);
}

/** The Patient and General Study modules: the registered series' own. */
void
PutPatientAndStudy(gdcm::DataSet & ds, const DicomSeriesReference & s)
{
  Put(ds, 0x0010, 0x0010, gdcm::VR::PN, s.patientName);
  Put(ds, 0x0010, 0x0020, gdcm::VR::LO, s.patientID);
  Put(ds, 0x0010, 0x0030, gdcm::VR::DA, s.patientBirthDate);
  Put(ds, 0x0010, 0x0040, gdcm::VR::CS, s.patientSex);
  Put(ds, 0x0020, 0x000d, gdcm::VR::UI, s.studyInstanceUID);
  Put(ds, 0x0008, 0x0020, gdcm::VR::DA, s.studyDate);
  Put(ds, 0x0008, 0x0030, gdcm::VR::TM, s.studyTime);
  Put(ds, 0x0008, 0x0090, gdcm::VR::PN, s.referringPhysicianName);
  Put(ds, 0x0020, 0x0010, gdcm::VR::SH, s.studyID);
  Put(ds, 0x0008, 0x0050, gdcm::VR::SH, s.accessionNumber);
  for (const DicomSeriesReference::Attribute & a : s.patientAndStudyAttributes)
  {
    Put(ds, a.group, a.element, gdcm::VR::GetVRType(a.vr.c_str()), a.value);
  }
}

/** The General Series and Spatial Registration Series modules. */
void
PutSeries(gdcm::DataSet & ds, const DicomSeriesReference & s, const ObjectIdentity & id,
          const std::string & description)
{
  Put(ds, 0x0008, 0x0060, gdcm::VR::CS, "REG");
  Put(ds, 0x0020, 0x000e, gdcm::VR::UI, id.seriesInstanceUID);
  Put(ds, 0x0020, 0x0011, gdcm::VR::IS, std::to_string(id.seriesNumber));
  // Laterality (type 2C) and the body part it depends on: the series' own, absent when it has none.
  if (!s.laterality.empty())
  {
    Put(ds, 0x0020, 0x0060, gdcm::VR::CS, s.laterality);
  }
  if (!s.bodyPartExamined.empty())
  {
    Put(ds, 0x0018, 0x0015, gdcm::VR::CS, s.bodyPartExamined);
  }
  Put(ds, 0x0008, 0x103e, gdcm::VR::LO, description);
}

/** The Frame of Reference module (the robot's, the Registered RCS) and General Equipment. */
void
PutFrameOfReferenceAndEquipment(gdcm::DataSet & ds, const ObjectIdentity & id, const std::string & softwareVersions)
{
  Put(ds, 0x0020, 0x0052, gdcm::VR::UI, id.robotFrame);
  Put(ds, 0x0020, 0x1040, gdcm::VR::LO, "");
  Put(ds, 0x0008, 0x0070, gdcm::VR::LO, "CurveFiducialRegistration");
  if (!softwareVersions.empty())
  {
    Put(ds, 0x0018, 0x1020, gdcm::VR::LO, softwareVersions);
  }
}

/** The Referenced Image Sequence's items: every instance of the registered series. */
std::vector<gdcm::DataSet>
ReferencedImages(const DicomSeriesReference & s)
{
  std::vector<gdcm::DataSet> images;
  for (const DicomSeriesReference::Instance & instance : s.instances)
  {
    images.push_back(InstanceReference(instance));
  }
  return images;
}

/** A Matrix Registration Sequence item: robot_from_image as a RIGID matrix, by fiducial alignment. */
gdcm::DataSet
MatrixRegistration(const SpatialRegistrationObjectWriter::MatrixType & robotFromImage)
{
  gdcm::DataSet matrix;
  std::string   values;
  for (unsigned int r = 0; r < 4; ++r)
  {
    for (unsigned int c = 0; c < 4; ++c)
    {
      values += (values.empty() ? "" : "\\") + DecimalString(robotFromImage(r, c));
    }
  }
  Put(matrix, 0x3006, 0x00c6, gdcm::VR::DS, values);
  Put(matrix, 0x0070, 0x030c, gdcm::VR::CS, "RIGID");
  gdcm::DataSet method;
  Put(method, 0x0008, 0x0100, gdcm::VR::SH, "125022");
  Put(method, 0x0008, 0x0102, gdcm::VR::SH, "DCM");
  Put(method, 0x0008, 0x0104, gdcm::VR::LO, "Fiducial Alignment");
  gdcm::DataSet registration;
  Put(registration, 0x3006, 0x00c8, gdcm::VR::LO, "robot_from_image: patient LPS mm to robot mm");
  PutSequence(registration, 0x0070, 0x030d, { method });
  PutSequence(registration, 0x0070, 0x030a, { matrix });
  return registration;
}

/** The Spatial Registration module, with the Content Identification macro: one registration of
 * the series' images (in their frame of reference) to the robot's. */
void
PutSpatialRegistration(gdcm::DataSet & ds, const DicomSeriesReference & s, const ObjectIdentity & id,
                       const SpatialRegistrationObjectWriter::MatrixType & robotFromImage,
                       const std::vector<gdcm::DataSet> &                  images)
{
  Put(ds, 0x0008, 0x0023, gdcm::VR::DA, id.date);
  Put(ds, 0x0008, 0x0033, gdcm::VR::TM, id.time);
  Put(ds, 0x0020, 0x0013, gdcm::VR::IS, "1");
  Put(ds, 0x0070, 0x0080, gdcm::VR::CS, "ROBOT_REG");
  Put(ds, 0x0070, 0x0081, gdcm::VR::LO, "Image series registered to the robot through its fiducial frame");
  Put(ds, 0x0070, 0x0084, gdcm::VR::PN, "");
  gdcm::DataSet item;
  if (!s.frameOfReferenceUID.empty())
  {
    Put(item, 0x0020, 0x0052, gdcm::VR::UI, s.frameOfReferenceUID);
  }
  PutSequence(item, 0x0008, 0x1140, images);
  PutSequence(item, 0x0070, 0x0309, { MatrixRegistration(robotFromImage) });
  PutSequence(ds, 0x0070, 0x0308, { item });
}

/** The Common Instance Reference module: the series the images are of (same study as this object). */
void
PutCommonInstanceReference(gdcm::DataSet & ds, const DicomSeriesReference & s,
                           const std::vector<gdcm::DataSet> & images)
{
  gdcm::DataSet series;
  Put(series, 0x0020, 0x000e, gdcm::VR::UI, s.seriesInstanceUID);
  PutSequence(series, 0x0008, 0x114a, images);
  PutSequence(ds, 0x0008, 0x1115, { series });
}

/** Writes the file through a temporary sibling, renamed into place once whole. */
void
WriteAtomically(gdcm::Writer & writer, const std::string & fileName, const std::string & where)
{
  // Through our own stream: GDCM's SetFileName asserts (aborts) when the file cannot be opened.
  const std::string temporary = cfr::TemporarySibling(fileName);
  std::ofstream     out(temporary, std::ios::binary);
  bool              written = false;
  if (out)
  {
    writer.SetStream(out);
    written = writer.Write();
    out.close();
    written = written && !out.fail();
  }
  if (!written)
  {
    std::remove(temporary.c_str());
    Fail("cannot write " + where + ": check that its directory exists and is writable");
  }
  try
  {
    cfr::CommitTemporary(temporary, fileName);
  }
  catch (const std::exception & e)
  {
    Fail(e.what());
  }
}
} // namespace

void
SpatialRegistrationObjectWriter::SetSeries(const DicomSeriesReference & series)
{
  m_Series = series;
  this->Modified();
}

bool
SpatialRegistrationObjectWriter::IsValidUID(const std::string & uid)
{
  return gdcm::UIDGenerator::IsValid(uid.c_str());
}

SpatialRegistrationObjectWriter::MatrixType
SpatialRegistrationObjectWriter::RobotFromImage(const TransformType * imageFromRobot)
{
  // x_robot = M^T (x_image - t) for x_image = M x_robot + t with M a rotation.
  const auto & m = imageFromRobot->GetMatrix();
  const auto & t = imageFromRobot->GetOffset();
  MatrixType   robotFromImage;
  robotFromImage.SetIdentity();
  for (unsigned int r = 0; r < 3; ++r)
  {
    robotFromImage(r, 3) = 0;
    for (unsigned int c = 0; c < 3; ++c)
    {
      robotFromImage(r, c) = m(c, r);
      robotFromImage(r, 3) -= m(c, r) * t[c];
    }
  }
  return robotFromImage;
}

void
SpatialRegistrationObjectWriter::Write()
{
  const std::string where = "the spatial registration object " + m_FileName;
  // Everything checked first: nothing is written for input that would make a wrong object.
  if (m_FileName.empty())
  {
    Fail("no file name for the spatial registration object");
  }
  if (!m_Transform)
  {
    Fail(where + ": no transform");
  }
  CheckRigid(*m_Transform, where);
  CheckSeries(m_Series, m_RobotFrameOfReferenceUID, where);
  ObjectIdentity id;
  id.robotFrame = m_RobotFrameOfReferenceUID.empty() ? NewUID() : m_RobotFrameOfReferenceUID;
  id.sopInstanceUID = NewUID();
  id.seriesInstanceUID = NewUID();
  id.date = Now("%Y%m%d");
  id.time = Now("%H%M%S");
  id.seriesNumber = m_SeriesNumber;

  gdcm::Writer writer; // owns the file it writes (it keeps a smart pointer to it)
  gdcm::File & file = writer.GetFile();
  file.GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  gdcm::DataSet &                  ds = file.GetDataSet();
  const std::vector<gdcm::DataSet> images = ReferencedImages(m_Series);
  PutSopCommon(ds, m_Series, id);
  PutPatientAndStudy(ds, m_Series);
  PutSeries(ds, m_Series, id, m_SeriesDescription);
  PutFrameOfReferenceAndEquipment(ds, id, m_SoftwareVersions);
  PutSpatialRegistration(ds, m_Series, id, RobotFromImage(m_Transform), images);
  PutCommonInstanceReference(ds, m_Series, images);
  WriteAtomically(writer, m_FileName, where);
  m_RobotFrameOfReferenceUID = id.robotFrame;
  m_SOPInstanceUID = id.sopInstanceUID;
  m_SeriesInstanceUID = id.seriesInstanceUID;
}

void
SpatialRegistrationObjectWriter::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << m_FileName << "\n"
     << indent << "Series: " << m_Series.seriesInstanceUID << " (" << m_Series.instances.size() << " instances)\n"
     << indent << "RobotFrameOfReferenceUID: " << m_RobotFrameOfReferenceUID << "\n";
}

} // namespace itk
