/*=========================================================================
 *  Tests of the DICOM spatial registration object: what it references, the matrix and its
 *  direction read back with GDCM, and dicom3tools' dciodvfy and dcentvfy on it, its series
 *  and the phantom's CT and MR series (no error and no warning from either: none is left).
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"
#include "itkDicomSeriesReference.h"
#include "itkSpatialRegistrationObjectWriter.h"

#include "itkAffineTransform.h"
#include "itkVersorRigid3DTransform.h"

#include "gdcmReader.h"
#include "gdcmSequenceOfItems.h"
#include "gdcmUIDGenerator.h"
#include "gdcmWriter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

namespace itk
{
namespace
{
using Writer = SpatialRegistrationObjectWriter;

/** A small DICOM series of a phantom, with known UIDs. */
struct Series
{
  std::string       directory;
  DicomWriteOptions options;
};

Series
WriteSeries(const std::string & name, const std::string & seriesUID = "")
{
  Series s;
  s.directory = testing::TempPath(name);
  std::filesystem::remove_all(s.directory);
  auto generator = CurveFiducialPhantomGenerator::New();
  generator->SetPattern(cfr::FiducialPattern::Paper());
  generator->SetSize({ { 16, 16, 4 } });
  generator->SetSpacing(cfr::Vector3(6, 6, 6));
  gdcm::UIDGenerator uids;
  s.options.studyInstanceUID = uids.Generate();
  s.options.seriesInstanceUID = seriesUID.empty() ? std::string(uids.Generate()) : seriesUID;
  s.options.frameOfReferenceUID = uids.Generate();
  s.options.patientName = "Doe^Jane";
  s.options.patientID = "CFR-0042";
  WriteDicomSeries(generator->Generate(), s.directory, s.options);
  return s;
}

VersorRigid3DTransform<double>::Pointer
ImageFromRobot()
{
  auto                                       t = VersorRigid3DTransform<double>::New();
  VersorRigid3DTransform<double>::VersorType v;
  VersorRigid3DTransform<double>::AxisType   axis;
  axis[0] = -0.2;
  axis[1] = 0.9;
  axis[2] = 0.4;
  v.Set(axis, 2.1);
  t->SetRotation(v);
  VersorRigid3DTransform<double>::OutputVectorType translation;
  translation[0] = -35.125;
  translation[1] = 80.5;
  translation[2] = -1204.75;
  t->SetTranslation(translation);
  return t;
}

/** A registration object written for a new series `name` into `file`. */
Writer::Pointer
WriteObject(const std::string & name, const std::string & file, const Writer::TransformType * imageFromRobot,
            const std::string & robotFrame = "")
{
  const Series s = WriteSeries(name);
  auto         writer = Writer::New();
  writer->SetFileName(testing::TempPath(file));
  writer->SetTransform(imageFromRobot);
  writer->SetSeries(ReadDicomSeriesReference(s.directory, ""));
  writer->SetRobotFrameOfReferenceUID(robotFrame);
  writer->Write();
  return writer;
}

std::string
Text(const gdcm::DataSet & ds, uint16_t group, uint16_t element)
{
  const gdcm::Tag tag(group, element);
  if (!ds.FindDataElement(tag) || ds.GetDataElement(tag).IsEmpty())
  {
    return std::string();
  }
  const gdcm::ByteValue * bv = ds.GetDataElement(tag).GetByteValue();
  std::string             s(bv->GetPointer(), bv->GetLength());
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0'))
  {
    s.pop_back();
  }
  return s;
}

std::vector<gdcm::DataSet>
Items(const gdcm::DataSet & ds, uint16_t group, uint16_t element)
{
  std::vector<gdcm::DataSet> items;
  const gdcm::Tag            tag(group, element);
  if (!ds.FindDataElement(tag))
  {
    return items;
  }
  gdcm::SmartPointer<gdcm::SequenceOfItems> sq = ds.GetDataElement(tag).GetValueAsSQ();
  for (gdcm::SequenceOfItems::SizeType i = 1; sq && i <= sq->GetNumberOfItems(); ++i)
  {
    items.push_back(sq->GetItem(i).GetNestedDataSet());
  }
  return items;
}

std::vector<double>
Numbers(const std::string & backslashSeparated)
{
  std::vector<double> values;
  std::stringstream   in(backslashSeparated);
  std::string         item;
  while (std::getline(in, item, '\\'))
  {
    values.push_back(std::stod(item));
  }
  return values;
}

std::string
RunCommand(const std::string & command)
{
  std::string output;
  FILE *      pipe = popen((command + " 2>&1").c_str(), "r");
  char        buffer[512];
  while (pipe && fgets(buffer, sizeof buffer, pipe))
  {
    output += buffer;
  }
  if (pipe)
  {
    pclose(pipe);
  }
  return output;
}

/** The lines of a dicom3tools report that are errors or warnings. */
std::vector<std::string>
Complaints(const std::string & report)
{
  std::vector<std::string> complaints;
  std::istringstream       lines(report);
  std::string              line;
  while (std::getline(lines, line))
  {
    if (line.rfind("Error", 0) == 0 || line.rfind("Warning", 0) == 0)
    {
      complaints.push_back(line);
    }
  }
  return complaints;
}

/** dcentvfy is dicom3tools' too, installed beside dciodvfy; empty when it is not there. */
std::string
Dcentvfy()
{
  const std::filesystem::path dciodvfy(CFR_DCIODVFY);
  const std::filesystem::path dcentvfy = dciodvfy.parent_path() / "dcentvfy";
  return !dciodvfy.empty() && std::filesystem::exists(dcentvfy) ? dcentvfy.string() : std::string();
}

std::vector<std::string>
FilesOf(const std::string & directory)
{
  std::vector<std::string> files;
  for (const auto & f : std::filesystem::directory_iterator(directory))
  {
    files.push_back(f.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string
Quoted(const std::vector<std::string> & files)
{
  std::string list;
  for (const std::string & f : files)
  {
    list += " '" + f + "'";
  }
  return list;
}

/** Adds the type 3 patient and study attributes a scanner writes (Study Description, Patient
 * Age, ...) to every file of the series, as GDCM rewrites them. */
void
AddPatientAndStudyDetails(const std::string & directory)
{
  for (const std::string & file : FilesOf(directory))
  {
    gdcm::Reader reader;
    reader.SetFileName(file.c_str());
    ASSERT_TRUE(reader.Read()) << file;
    gdcm::DataSet & ds = reader.GetFile().GetDataSet();
    const auto      put = [&ds](uint16_t g, uint16_t e, gdcm::VR vr, const std::string & v) {
      gdcm::DataElement de(gdcm::Tag(g, e));
      de.SetVR(vr);
      de.SetByteValue(v.data(), uint32_t(v.size()));
      ds.Replace(de);
    };
    put(0x0008, 0x1030, gdcm::VR::LO, "Robot planning CT");
    put(0x0010, 0x1010, gdcm::VR::AS, "042Y");
    put(0x0010, 0x1030, gdcm::VR::DS, "71.5");
    gdcm::Writer writer;
    writer.SetFile(reader.GetFile());
    writer.SetFileName(file.c_str());
    ASSERT_TRUE(writer.Write()) << file;
  }
}

TEST(DicomSeriesReference, ReadsTheSeriesUIDsAndPatientFromItsFiles)
{
  const Series               s = WriteSeries("sro-series");
  const DicomSeriesReference r = ReadDicomSeriesReference(s.directory, "");
  EXPECT_EQ(r.seriesInstanceUID, s.options.seriesInstanceUID);
  EXPECT_EQ(r.studyInstanceUID, s.options.studyInstanceUID);
  EXPECT_EQ(r.frameOfReferenceUID, s.options.frameOfReferenceUID);
  EXPECT_EQ(r.patientName, "Doe^Jane");
  EXPECT_EQ(r.patientID, "CFR-0042");
  ASSERT_EQ(r.instances.size(), 4u);
  for (const auto & instance : r.instances)
  {
    EXPECT_EQ(instance.sopClassUID, "1.2.840.10008.5.1.4.1.1.2"); // CT Image Storage
    EXPECT_TRUE(gdcm::UIDGenerator::IsValid(instance.sopInstanceUID.c_str()));
  }
  EXPECT_NE(r.instances[0].sopInstanceUID, r.instances[1].sopInstanceUID);
}

TEST(DicomSeriesReference, KeepsTheOptionalPatientAndStudyAttributesItsFilesCarry)
{
  const Series s = WriteSeries("sro-details");
  AddPatientAndStudyDetails(s.directory);
  const DicomSeriesReference          r = ReadDicomSeriesReference(s.directory, "");
  std::map<unsigned int, std::string> found; // by (group << 16) | element
  for (const DicomSeriesReference::Attribute & a : r.patientAndStudyAttributes)
  {
    found[(unsigned(a.group) << 16) | a.element] = a.vr + " " + a.value;
  }
  EXPECT_EQ(found[0x00081030], "LO Robot planning CT");
  EXPECT_EQ(found[0x00101010], "AS 042Y");
  EXPECT_EQ(found[0x00101030], "DS 71.5");
  EXPECT_EQ(found.size(), 3u) << "attributes the files do not carry are not made up";
  EXPECT_EQ(r.bodyPartExamined, "WHOLEBODY");
  EXPECT_EQ(r.laterality, "");
}

TEST(DicomSeriesReference, RefusesAmbiguousOrForeignFiles)
{
  const Series one = WriteSeries("sro-mixed");
  const Series two = WriteSeries("sro-mixed-b");
  // Move the second series' files in beside the first: two series in one directory.
  for (const auto & f : std::filesystem::directory_iterator(two.directory))
  {
    std::filesystem::rename(f.path(), std::filesystem::path(one.directory) / ("B" + f.path().filename().string()));
  }
  std::ofstream(one.directory + "/notes.txt") << "not DICOM";
  try
  {
    ReadDicomSeriesReference(one.directory, "");
    FAIL() << "chose one of two series";
  }
  catch (const ExceptionObject & e)
  {
    const std::string what = e.GetDescription();
    EXPECT_NE(what.find("several series"), std::string::npos) << what;
    EXPECT_NE(what.find(two.options.seriesInstanceUID), std::string::npos) << what;
  }
  // Named, each series is found whole; the text file is skipped.
  EXPECT_EQ(ReadDicomSeriesReference(one.directory, two.options.seriesInstanceUID).instances.size(), 4u);
  EXPECT_EQ(ReadDicomSeriesReference(one.directory, one.options.seriesInstanceUID).seriesInstanceUID,
            one.options.seriesInstanceUID);
  EXPECT_THROW(ReadDicomSeriesReference(one.directory, "1.2.3.4"), ExceptionObject);
  // A list of files must be of one series, and DICOM.
  std::vector<std::string> files;
  for (const auto & f : std::filesystem::directory_iterator(one.directory))
  {
    if (f.path().extension() != ".txt")
    {
      files.push_back(f.path().string());
    }
  }
  EXPECT_THROW(ReadDicomSeriesReference(files), ExceptionObject);
  EXPECT_THROW(ReadDicomSeriesReference({ one.directory + "/notes.txt" }), ExceptionObject);
  EXPECT_THROW(ReadDicomSeriesReference(std::vector<std::string>{}), ExceptionObject);
  EXPECT_THROW(ReadDicomSeriesReference(testing::TempPath("sro-no-such-dir"), ""), ExceptionObject);
}

TEST(DicomSeriesReference, ADirectoryWithAFileGdcmsScannerAbortsOnIsReadWithoutIt)
{
  // gdcm::Scanner asserts on this file (a file meta group, then the end of the file): the
  // directory's series is found from the header check's scan, which leaves the file out.
  const Series s = WriteSeries("sro-broken-file");
  std::filesystem::copy_file(std::string(CFR_SOURCE_DIR) +
                               "/test/fuzz/regressions/dicom/meta-group-then-end-of-file.dcm",
                             s.directory + "/broken.dcm");
  const DicomSeriesReference r = ReadDicomSeriesReference(s.directory, "");
  EXPECT_EQ(r.instances.size(), 4u);
  EXPECT_EQ(r.seriesInstanceUID, s.options.seriesInstanceUID);
}

TEST(SpatialRegistrationObject, HoldsRobotFromImageAndReferencesTheSeries)
{
  const Series               s = WriteSeries("sro-write");
  const DicomSeriesReference reference = ReadDicomSeriesReference(s.directory, "");
  const std::string          path = testing::TempPath("registration.dcm");
  std::remove(path.c_str());
  auto imageFromRobot = ImageFromRobot();
  auto writer = Writer::New();
  writer->SetFileName(path);
  writer->SetTransform(imageFromRobot);
  writer->SetSeries(reference);
  writer->SetSoftwareVersions("0.1.0");
  ASSERT_NO_THROW(writer->Write());
  const std::string robotFrame = writer->GetRobotFrameOfReferenceUID();
  EXPECT_TRUE(gdcm::UIDGenerator::IsValid(robotFrame.c_str())) << robotFrame;
  EXPECT_NE(robotFrame, reference.frameOfReferenceUID);

  gdcm::Reader reader;
  reader.SetFileName(path.c_str());
  ASSERT_TRUE(reader.Read());
  const gdcm::DataSet & ds = reader.GetFile().GetDataSet();
  EXPECT_EQ(Text(ds, 0x0008, 0x0016), "1.2.840.10008.5.1.4.1.1.66.1");
  EXPECT_EQ(Text(ds, 0x0008, 0x0018), std::string(writer->GetSOPInstanceUID()));
  EXPECT_EQ(Text(ds, 0x0008, 0x0060), "REG");
  EXPECT_EQ(Text(ds, 0x0020, 0x0052), robotFrame) << "the Registered RCS is the robot's";
  EXPECT_EQ(Text(ds, 0x0020, 0x000d), s.options.studyInstanceUID) << "filed in the images' study";
  EXPECT_NE(Text(ds, 0x0020, 0x000e), s.options.seriesInstanceUID) << "a series of its own";
  EXPECT_EQ(Text(ds, 0x0010, 0x0020), "CFR-0042");
  EXPECT_EQ(reader.GetFile().GetHeader().GetDataSetTransferSyntax(), gdcm::TransferSyntax::ExplicitVRLittleEndian);

  const auto registrations = Items(ds, 0x0070, 0x0308);
  ASSERT_EQ(registrations.size(), 1u);
  EXPECT_EQ(Text(registrations[0], 0x0020, 0x0052), s.options.frameOfReferenceUID) << "the Source RCS is the images'";
  const auto images = Items(registrations[0], 0x0008, 0x1140);
  ASSERT_EQ(images.size(), reference.instances.size());
  for (std::size_t k = 0; k < images.size(); ++k)
  {
    EXPECT_EQ(Text(images[k], 0x0008, 0x1150), reference.instances[k].sopClassUID);
    EXPECT_EQ(Text(images[k], 0x0008, 0x1155), reference.instances[k].sopInstanceUID);
  }
  const auto matrixRegistration = Items(registrations[0], 0x0070, 0x0309);
  ASSERT_EQ(matrixRegistration.size(), 1u);
  const auto method = Items(matrixRegistration[0], 0x0070, 0x030d);
  ASSERT_EQ(method.size(), 1u);
  EXPECT_EQ(Text(method[0], 0x0008, 0x0100), "125022");
  const auto matrices = Items(matrixRegistration[0], 0x0070, 0x030a);
  ASSERT_EQ(matrices.size(), 1u);
  EXPECT_EQ(Text(matrices[0], 0x0070, 0x030c), "RIGID");
  const std::vector<double> m = Numbers(Text(matrices[0], 0x3006, 0x00c6));
  ASSERT_EQ(m.size(), 16u);
  // The matrix equals robot_from_image, and takes image points to robot points.
  const Writer::MatrixType expected = Writer::RobotFromImage(imageFromRobot);
  for (unsigned int i = 0; i < 16; ++i)
  {
    EXPECT_NEAR(m[i], expected(i / 4, i % 4), 1e-6) << "element " << i;
  }
  for (const std::array<double, 3> & c : { std::array<double, 3>{ 0, 0, 0 }, { 40, -25, 130 }, { -300, 7, 12 } })
  {
    const Point<double, 3> robot(c.data());
    const Point<double, 3> image = imageFromRobot->TransformPoint(robot);
    for (int r = 0; r < 3; ++r)
    {
      const double back = m[4 * r] * image[0] + m[4 * r + 1] * image[1] + m[4 * r + 2] * image[2] + m[4 * r + 3];
      EXPECT_NEAR(back, robot[r], 1e-6);
    }
  }
  const auto referencedSeries = Items(ds, 0x0008, 0x1115);
  ASSERT_EQ(referencedSeries.size(), 1u);
  EXPECT_EQ(Text(referencedSeries[0], 0x0020, 0x000e), s.options.seriesInstanceUID);
  EXPECT_EQ(Items(referencedSeries[0], 0x0008, 0x114a).size(), reference.instances.size());
}

/** A registration object for a series whose files carry optional patient and study details. */
struct ObjectOfADetailedSeries
{
  Series      series;
  std::string object;
};

ObjectOfADetailedSeries
WriteObjectOfADetailedSeries(const std::string & name)
{
  ObjectOfADetailedSeries o;
  o.series = WriteSeries(name);
  AddPatientAndStudyDetails(o.series.directory);
  o.object = testing::TempPath(name + ".dcm");
  auto writer = Writer::New();
  writer->SetFileName(o.object);
  writer->SetTransform(ImageFromRobot());
  writer->SetSeries(ReadDicomSeriesReference(o.series.directory, ""));
  writer->Write();
  return o;
}

TEST(SpatialRegistrationObject, FiledWithTheSeriesPatientAndStudyInAnOwnNumberedSeries)
{
  const ObjectOfADetailedSeries o = WriteObjectOfADetailedSeries("sro-filed");
  gdcm::Reader                  reader;
  reader.SetFileName(o.object.c_str());
  ASSERT_TRUE(reader.Read());
  const gdcm::DataSet & ds = reader.GetFile().GetDataSet();
  EXPECT_EQ(Text(ds, 0x0008, 0x1030), "Robot planning CT");
  EXPECT_EQ(Text(ds, 0x0010, 0x1010), "042Y");
  EXPECT_EQ(Text(ds, 0x0010, 0x1030), "71.5");
  EXPECT_EQ(Text(ds, 0x0010, 0x0010), "Doe^Jane");
  EXPECT_EQ(Text(ds, 0x0020, 0x0011), "1000");
  EXPECT_EQ(Text(ds, 0x0018, 0x0015), "WHOLEBODY") << "the series' body part, on which Laterality depends";
  EXPECT_FALSE(ds.FindDataElement(gdcm::Tag(0x0020, 0x0060))) << "no Laterality for an unpaired body part";
}

TEST(SpatialRegistrationObject, DciodvfyAndDcentvfyFindNothingToReport)
{
  if (std::string(CFR_DCIODVFY).empty())
  {
    GTEST_SKIP() << "dciodvfy (dicom3tools) not found at configure time";
  }
  const ObjectOfADetailedSeries o = WriteObjectOfADetailedSeries("sro-verify");
  const std::string             report = RunCommand(std::string(CFR_DCIODVFY) + " '" + o.object + "'");
  EXPECT_NE(report.find("SpatialRegistration"), std::string::npos) << "dciodvfy did not recognise the IOD:\n" << report;
  EXPECT_EQ(Complaints(report), std::vector<std::string>()) << report;
  if (Dcentvfy().empty())
  {
    GTEST_SKIP() << "dcentvfy not found beside dciodvfy";
  }
  // The object's patient and study are the series' own, attribute by attribute.
  std::vector<std::string> files = FilesOf(o.series.directory);
  files.push_back(o.object);
  const std::string entities = RunCommand(Dcentvfy() + Quoted(files));
  EXPECT_EQ(Complaints(entities), std::vector<std::string>()) << entities;
}

TEST(PhantomDicomSeries, OneStudyDateAndTimeOnEverySlice)
{
  const Series          s = WriteSeries("phantom-study-time");
  std::set<std::string> times;
  for (const std::string & file : FilesOf(s.directory))
  {
    gdcm::Reader reader;
    reader.SetFileName(file.c_str());
    ASSERT_TRUE(reader.Read()) << file;
    const gdcm::DataSet & ds = reader.GetFile().GetDataSet();
    times.insert(Text(ds, 0x0008, 0x0020) + " " + Text(ds, 0x0008, 0x0030) + " " + Text(ds, 0x0008, 0x0021) + " " +
                 Text(ds, 0x0008, 0x0031));
  }
  ASSERT_EQ(times.size(), 1u) << "slices of one series with several study or series times";
  EXPECT_EQ(times.begin()->size(), 8u + 1 + 6 + 1 + 8 + 1 + 6) << *times.begin();
}

TEST(PhantomDicomSeries, CTAndMRPassDciodvfyAndDcentvfy)
{
  if (std::string(CFR_DCIODVFY).empty())
  {
    GTEST_SKIP() << "dciodvfy (dicom3tools) not found at configure time";
  }
  for (const std::string modality : { "CT", "MR" })
  {
    const std::string directory = testing::TempPath("phantom-verify-" + modality);
    std::filesystem::remove_all(directory);
    auto generator = CurveFiducialPhantomGenerator::New();
    generator->SetPattern(cfr::FiducialPattern::Paper());
    generator->SetSize({ { 16, 16, 4 } });
    generator->SetSpacing(cfr::Vector3(6, 6, 6));
    DicomWriteOptions options;
    options.modality = modality;
    WriteDicomSeries(generator->Generate(), directory, options);
    const std::vector<std::string> files = FilesOf(directory);
    ASSERT_EQ(files.size(), 4u);
    for (const std::string & file : files)
    {
      const std::string report = RunCommand(std::string(CFR_DCIODVFY) + " '" + file + "'");
      EXPECT_NE(report.find(modality + "Image"), std::string::npos) << report;
      EXPECT_EQ(Complaints(report), std::vector<std::string>()) << modality << " " << file << ":\n" << report;
    }
    if (!Dcentvfy().empty())
    {
      const std::string entities = RunCommand(Dcentvfy() + Quoted(files));
      EXPECT_EQ(Complaints(entities), std::vector<std::string>()) << modality << ":\n" << entities;
    }
  }
}

TEST(SpatialRegistrationObject, DcmtkReadsTheSameMatrix)
{
  if (std::string(CFR_DCMDUMP).empty())
  {
    GTEST_SKIP() << "dcmdump (dcmtk) not found at configure time";
  }
  // A second toolkit, so that the file is not only GDCM's idea of DICOM.
  auto              imageFromRobot = ImageFromRobot();
  auto              writer = WriteObject("sro-dcmtk", "dcmtk.dcm", imageFromRobot);
  const std::string path = writer->GetFileName();
  const std::string dump = RunCommand(std::string(CFR_DCMDUMP) + " +L +P 3006,00c6 +P 0020,0052 '" + path + "'");
  const auto        open = dump.find("DS ["), close = dump.find(']', open);
  ASSERT_NE(open, std::string::npos) << dump;
  const std::vector<double> m = Numbers(dump.substr(open + 4, close - open - 4));
  const Writer::MatrixType  expected = Writer::RobotFromImage(imageFromRobot);
  ASSERT_EQ(m.size(), 16u) << dump;
  for (unsigned int i = 0; i < 16; ++i)
  {
    EXPECT_NEAR(m[i], expected(i / 4, i % 4), 1e-6);
  }
  EXPECT_NE(dump.find(writer->GetRobotFrameOfReferenceUID()), std::string::npos) << dump;
}

TEST(SpatialRegistrationObject, AGivenRobotFrameIsKept)
{
  auto         writer = WriteObject("sro-given", "given.dcm", ImageFromRobot(), "1.2.826.0.1.3680043.9.7777.1.2");
  gdcm::Reader reader;
  reader.SetFileName(writer->GetFileName());
  ASSERT_TRUE(reader.Read());
  EXPECT_EQ(Text(reader.GetFile().GetDataSet(), 0x0020, 0x0052), "1.2.826.0.1.3680043.9.7777.1.2");
  EXPECT_EQ(std::string(writer->GetRobotFrameOfReferenceUID()), "1.2.826.0.1.3680043.9.7777.1.2");
}

TEST(SpatialRegistrationObject, WritesNothingForWhatWouldBeAWrongObject)
{
  const Series               s = WriteSeries("sro-refused");
  const DicomSeriesReference reference = ReadDicomSeriesReference(s.directory, "");
  const std::string          directory = testing::TempPath("sro-refused-out");
  std::filesystem::remove_all(directory);
  std::filesystem::create_directories(directory);
  const std::string path = directory + "/reg.dcm";
  const auto        refused = [&](const std::function<void(Writer *)> & spoil, const std::string & message) {
    auto writer = Writer::New();
    writer->SetFileName(path);
    writer->SetTransform(ImageFromRobot());
    writer->SetSeries(reference);
    spoil(writer);
    try
    {
      writer->Write();
      ADD_FAILURE() << "written: " << message;
    }
    catch (const ExceptionObject & e)
    {
      EXPECT_NE(std::string(e.GetDescription()).find(message), std::string::npos) << e.GetDescription();
    }
    EXPECT_TRUE(std::filesystem::is_empty(directory)) << message << ": something was left in " << directory;
  };
  refused([](Writer * w) { w->SetTransform(nullptr); }, "no transform");
  refused(
    [](Writer * w) {
      auto scaled = AffineTransform<double, 3>::New();
      scaled->Scale(1.001);
      w->SetTransform(scaled);
    },
    "not a rigid motion");
  refused(
    [](Writer * w) {
      auto                                   mirrored = AffineTransform<double, 3>::New();
      AffineTransform<double, 3>::MatrixType flip;
      flip.SetIdentity();
      flip(0, 0) = -1;
      mirrored->SetMatrix(flip);
      w->SetTransform(mirrored);
    },
    "not a rigid motion");
  refused([](Writer * w) { w->SetSeries(DicomSeriesReference()); }, "registered series is not given");
  refused(
    [&](Writer * w) {
      DicomSeriesReference bad = reference;
      bad.seriesInstanceUID = "1.2.abc";
      w->SetSeries(bad);
    },
    "not a valid UID");
  refused([](Writer * w) { w->SetRobotFrameOfReferenceUID("1.2.3.x"); }, "not a valid UID");
  refused([](Writer * w) { w->SetRobotFrameOfReferenceUID("1." + std::string(64, '2')); }, "not a valid UID");
  refused([&](Writer * w) { w->SetRobotFrameOfReferenceUID(reference.frameOfReferenceUID); },
          "cannot be the image's own");
  refused([&](Writer * w) { w->SetFileName(directory + "/no/such/dir/reg.dcm"); }, "cannot write");
}

} // namespace
} // namespace itk
