/*=========================================================================
 *  CurveFiducialRegistration — Enhanced (multi-frame) CT and MR files, and study folders and
 *  DICOMDIRs as input: each frame a slice of its series, the pose that of the single-frame series
 *  of the same volume; stacks and series listed and chosen.
 *=========================================================================*/
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialImageFileRegistration.h"
#include "itkDicomEnhancedImage.h"
#include "itkDicomSeriesChoiceNeeded.h"
#include "itkDicomSeriesReference.h"
#include "itkDicomStudyFolder.h"
#include "itkDicomTestUtilities.h"
#include "itkSliceGeometry.h"

#include "gdcmDICOMDIRGenerator.h"
#include "gdcmDirectory.h"
#include "gdcmImageReader.h"
#include "gdcmSequenceOfItems.h"
#include "gdcmUIDGenerator.h"

#include <gtest/gtest.h>

namespace fs = std::filesystem;
using namespace itk::testing;

namespace
{
const char * const EnhancedCt = "1.2.840.10008.5.1.4.1.1.2.1";
const char * const EnhancedMr = "1.2.840.10008.5.1.4.1.1.4.1";
const char * const LegacyCt = "1.2.840.10008.5.1.4.1.1.2.2";

cfr::RigidTransform
TruePose()
{
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R = Eigen::AngleAxisd(0.4, cfr::Vector3(0.3, -0.2, 1).normalized()).toRotationMatrix();
  imageFromDevice.b = cfr::Vector3(1, -2, 3);
  return imageFromDevice;
}

/** A phantom series of the paper's frame, one file per slice, in `dir`. */
std::string
PhantomSeriesIn(const std::string & dir, const std::string & modality, const cfr::Matrix3 & direction,
                const std::string & seriesUID)
{
  fs::remove_all(dir);
  fs::create_directories(fs::path(dir).parent_path());
  auto phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetImageFromDevice(TruePose());
  phantom->SetSize({ 96, 96, 40 });
  phantom->SetSpacing(cfr::Vector3(0.8, 0.8, 1.8));
  phantom->SetDirection(direction);
  phantom->SetModality(modality == "CT" ? itk::CurveFiducialPhantomGenerator::Modality::CT
                                        : itk::CurveFiducialPhantomGenerator::Modality::MR);
  phantom->SetSeed(3);
  itk::DicomWriteOptions options;
  options.modality = modality;
  options.seriesInstanceUID = seriesUID;
  options.studyInstanceUID = "1.2.826.0.1.3680043.2.1143.21.1";
  options.frameOfReferenceUID = "1.2.826.0.1.3680043.2.1143.21.2";
  itk::WriteDicomSeries(phantom->Generate(), dir, options);
  return dir;
}

cfr::Matrix3
Oblique()
{
  return Eigen::AngleAxisd(0.35, cfr::Vector3(1, -1, 0.4).normalized()).toRotationMatrix();
}

/** An element holding a sequence of the given items. */
void
PutSequence(gdcm::DataSet & ds, std::uint16_t group, std::uint16_t element, const std::vector<gdcm::Item> & items)
{
  gdcm::SmartPointer<gdcm::SequenceOfItems> sq = new gdcm::SequenceOfItems;
  sq->SetLengthToUndefined();
  for (const gdcm::Item & item : items)
  {
    sq->AddItem(item);
  }
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(gdcm::VR::SQ);
  de.SetValue(*sq);
  de.SetVLToUndefined();
  ds.Replace(de);
}

/** An item of one functional group: a sequence of one item holding `values` (tag → text). */
void
PutGroup(gdcm::DataSet & ds, std::uint16_t group, std::uint16_t element,
         const std::vector<std::tuple<std::uint16_t, std::uint16_t, std::string, gdcm::VR>> & values)
{
  gdcm::Item inner;
  inner.SetVLToUndefined();
  for (const auto & [g, e, text, vr] : values)
  {
    SetText(inner.GetNestedDataSet(), g, e, text, vr);
  }
  PutSequence(ds, group, element, { inner });
}

/** One frame of an Enhanced file: a single-frame slice and the stack it goes in ("" for none). */
struct FrameSource
{
  std::string file, stack;
};

// The functional groups of one frame, from a single-frame slice's own attributes.
gdcm::Item
FrameItem(const gdcm::DataSet & slice, const std::string & stack, unsigned inStack)
{
  gdcm::Item item;
  item.SetVLToUndefined();
  gdcm::DataSet & ds = item.GetNestedDataSet();
  PutGroup(ds, 0x0020, 0x9113, { { 0x0020, 0x0032, ValueOf(slice, 0x0020, 0x0032), gdcm::VR::DS } });
  PutGroup(ds, 0x0020, 0x9116, { { 0x0020, 0x0037, ValueOf(slice, 0x0020, 0x0037), gdcm::VR::DS } });
  gdcm::Item content;
  content.SetVLToUndefined();
  if (!stack.empty())
  {
    SetText(content.GetNestedDataSet(), 0x0020, 0x9056, stack, gdcm::VR::SH);
  }
  const std::uint32_t index[2] = { stack.empty() ? 1u : static_cast<std::uint32_t>(std::stoul(stack)), inStack };
  gdcm::DataElement   dimension(gdcm::Tag(0x0020, 0x9157));
  dimension.SetVR(gdcm::VR::UL);
  dimension.SetByteValue(reinterpret_cast<const char *>(index), sizeof index);
  content.GetNestedDataSet().Replace(dimension);
  if (!stack.empty())
  {
    // In-Stack Position Number is UL: binary.
    const std::uint32_t position = inStack;
    gdcm::DataElement   de(gdcm::Tag(0x0020, 0x9057));
    de.SetVR(gdcm::VR::UL);
    de.SetByteValue(reinterpret_cast<const char *>(&position), 4);
    content.GetNestedDataSet().Replace(de);
  }
  PutSequence(ds, 0x0020, 0x9111, { content });
  return item;
}

/** The frames in one Enhanced (multi-frame) file of class `sopClass`: the first slice's data set
 * without its per-slice attributes, the shared Pixel Measures and Pixel Value Transformation, per
 * frame the Plane Position and Orientation and Frame Content, the pixel data one after the other. */
void
WriteEnhanced(const std::vector<FrameSource> & frames, const std::string & path, const std::string & sopClass)
{
  gdcm::Reader reader;
  reader.SetFileName(frames.front().file.c_str());
  ASSERT_TRUE(reader.Read());
  gdcm::File &    file = reader.GetFile();
  gdcm::DataSet & ds = file.GetDataSet();
  const bool      ct = ValueOf(ds, 0x0008, 0x0060).rfind("CT", 0) == 0;
  std::vector<std::tuple<std::uint16_t, std::uint16_t, std::string, gdcm::VR>> measures = {
    { 0x0028, 0x0030, ValueOf(ds, 0x0028, 0x0030), gdcm::VR::DS },
    { 0x0018, 0x0050, ValueOf(ds, 0x0018, 0x0050), gdcm::VR::DS },
  };
  gdcm::Item shared;
  shared.SetVLToUndefined();
  PutGroup(shared.GetNestedDataSet(), 0x0028, 0x9110, measures);
  if (ct)
  {
    PutGroup(shared.GetNestedDataSet(),
             0x0028,
             0x9145,
             { { 0x0028, 0x1052, ValueOf(ds, 0x0028, 0x1052), gdcm::VR::DS },
               { 0x0028, 0x1053, ValueOf(ds, 0x0028, 0x1053), gdcm::VR::DS },
               { 0x0028, 0x1054, "HU", gdcm::VR::LO } });
  }
  std::vector<gdcm::Item>         perFrame;
  std::string                     pixels;
  std::map<std::string, unsigned> inStack;
  for (const FrameSource & f : frames)
  {
    gdcm::Reader slice;
    slice.SetFileName(f.file.c_str());
    ASSERT_TRUE(slice.Read());
    perFrame.push_back(FrameItem(slice.GetFile().GetDataSet(), f.stack, ++inStack[f.stack]));
    pixels += ValueOf(slice.GetFile().GetDataSet(), 0x7FE0, 0x0010);
  }
  for (const auto & [g, e] : std::vector<std::pair<std::uint16_t, std::uint16_t>>{ { 0x0020, 0x0032 },
                                                                                   { 0x0020, 0x0037 },
                                                                                   { 0x0028, 0x0030 },
                                                                                   { 0x0018, 0x0050 },
                                                                                   { 0x0018, 0x0088 },
                                                                                   { 0x0028, 0x1052 },
                                                                                   { 0x0028, 0x1053 },
                                                                                   { 0x0028, 0x1054 },
                                                                                   { 0x0020, 0x0013 } })
  {
    Remove(ds, g, e);
  }
  gdcm::UIDGenerator uids;
  const std::string  instance = uids.Generate();
  SetText(ds, 0x0008, 0x0016, sopClass, gdcm::VR::UI);
  SetText(ds, 0x0008, 0x0018, instance, gdcm::VR::UI);
  SetText(ds, 0x0028, 0x0008, std::to_string(frames.size()), gdcm::VR::IS);
  PutSequence(ds, 0x5200, 0x9229, { shared });
  PutSequence(ds, 0x5200, 0x9230, perFrame);
  SetPixelData(ds, pixels);
  SetText(file.GetHeader(), 0x0002, 0x0002, sopClass, gdcm::VR::UI);
  SetText(file.GetHeader(), 0x0002, 0x0003, instance, gdcm::VR::UI);
  gdcm::Writer writer;
  writer.SetFile(file);
  writer.SetFileName(path.c_str());
  ASSERT_TRUE(writer.Write()) << path;
}

std::vector<FrameSource>
FramesOf(const std::string & dir, const std::string & stack = "")
{
  std::vector<FrameSource> frames;
  for (const std::string & f : FilesIn(dir))
  {
    frames.push_back({ f, stack });
  }
  return frames;
}

/** The registration of a path as the tool runs it. */
itk::CurveFiducialImageFileRegistration::Pointer
Register(const std::string & path, const std::string & uid = "")
{
  auto registration = itk::CurveFiducialImageFileRegistration::New();
  registration->SetFileName(path);
  registration->SetSeriesUID(uid);
  registration->SetPattern(cfr::FiducialPattern::Paper());
  registration->Update();
  EXPECT_TRUE(registration->GetResult().Succeeded()) << registration->GetResult().message;
  return registration;
}

// The largest distance between where two poses put the paper frame's corners (its 80 × 80 × 75 mm box).
double
CornerDistance(const cfr::RigidTransform & a, const cfr::RigidTransform & b)
{
  double worst = 0;
  for (double x : { -40.0, 40.0 })
  {
    for (double y : { -40.0, 40.0 })
    {
      for (double z : { 0.0, 75.0 })
      {
        worst = std::max(worst, (a(cfr::Vector3(x, y, z)) - b(cfr::Vector3(x, y, z))).norm());
      }
    }
  }
  return worst;
}

std::string
ChoiceListOf(const std::string & path, const std::string & uid = "")
{
  try
  {
    Register(path, uid);
  }
  catch (const itk::DicomSeriesChoiceNeeded & e)
  {
    return e.GetDescription();
  }
  return "no choice asked";
}

const std::string CtUID = "1.2.826.0.1.3680043.2.1143.21.10";
const std::string ObliqueUID = "1.2.826.0.1.3680043.2.1143.21.11";
const std::string MrUID = "1.2.826.0.1.3680043.2.1143.21.12";
} // namespace

TEST(DicomEnhancedImage, AnEnhancedCtOfTwoStacksGivesEachStacksSingleFramePose)
{
  const std::string axial = PhantomSeriesIn(TempPath("enh-ct-axial"), "CT", cfr::Matrix3::Identity(), CtUID);
  const std::string oblique = PhantomSeriesIn(TempPath("enh-ct-oblique"), "CT", Oblique(), ObliqueUID);
  const std::string folder = TempPath("enh-ct-file");
  fs::remove_all(folder);
  fs::create_directories(folder);
  const std::string        path = folder + "/enhanced-ct.dcm";
  std::vector<FrameSource> frames = FramesOf(axial, "1"), second = FramesOf(oblique, "2");
  frames.insert(frames.end(), second.rbegin(), second.rend()); // frames out of order: sorted along the normal
  WriteEnhanced(frames, path, EnhancedCt);

  // Never mixed: without a choice the list of both stacks, as for several series.
  const std::string list = ChoiceListOf(path);
  EXPECT_NE(list.find(CtUID + "#1  (CT, 1 file, 40 frames"), std::string::npos) << list;
  EXPECT_NE(list.find(CtUID + "#2  (CT, 1 file, 40 frames"), std::string::npos) << list;
  EXPECT_NE(ChoiceListOf(path, CtUID).find("holds 2 stacks, never mixed; choose one as UID#stack"), std::string::npos);
  for (const auto & [stack, single] : { std::pair<std::string, std::string>{ "#1", axial }, { "#2", oblique } })
  {
    const auto enhanced = Register(path, CtUID + stack);
    const auto reference = Register(single);
    ASSERT_EQ(itk::AttachedSlicePlanes(enhanced->GetImage()).size(), 40u);
    EXPECT_LT(
      (enhanced->GetImage()->GetDirection().GetVnlMatrix() - reference->GetImage()->GetDirection().GetVnlMatrix())
        .absolute_value_max(),
      1e-9);
    const double d = CornerDistance(enhanced->GetImageFromRobot(), reference->GetImageFromRobot());
    std::cout << "Enhanced CT stack " << stack << ": " << d
              << " mm from the single-frame pose at the frame's corners\n";
    EXPECT_LE(d, 1e-6);
    EXPECT_LT(CornerDistance(enhanced->GetImageFromRobot(), TruePose()), 0.2);
    EXPECT_TRUE(enhanced->GetStreaming()) << "the frames stream as slices do";
    // A registration object refers to the file once: its frames are one instance.
    EXPECT_EQ(itk::ReadDicomSeriesReference(itk::SliceFiles(enhanced->GetImage())).instances.size(), 1u);
  }
}

TEST(DicomEnhancedImage, AnObliqueEnhancedMrAndALegacyConvertedCtGiveTheSingleFramePose)
{
  const std::string mr = PhantomSeriesIn(TempPath("enh-mr-single"), "MR", Oblique(), MrUID);
  const std::string folder = TempPath("enh-mr-file");
  fs::remove_all(folder);
  fs::create_directories(folder);
  WriteEnhanced(FramesOf(mr), folder + "/mr.dcm", EnhancedMr);
  const auto   reference = Register(mr);
  const auto   enhanced = Register(folder); // a folder holding one Enhanced file: its one series
  const double d = CornerDistance(enhanced->GetImageFromRobot(), reference->GetImageFromRobot());
  std::cout << "Enhanced MR (oblique): " << d << " mm from the single-frame pose at the frame's corners\n";
  EXPECT_LE(d, 1e-6);
  EXPECT_EQ(itk::SliceFiles(enhanced->GetImage()).size(), 40u);

  const std::string ct = PhantomSeriesIn(TempPath("enh-legacy-single"), "CT", Oblique(), CtUID);
  WriteEnhanced(FramesOf(ct), TempPath("legacy-ct.dcm"), LegacyCt);
  const double legacy =
    CornerDistance(Register(TempPath("legacy-ct.dcm"))->GetImageFromRobot(), Register(ct)->GetImageFromRobot());
  std::cout << "Legacy Converted Enhanced CT: " << legacy << " mm from the single-frame pose\n";
  EXPECT_LE(legacy, 1e-6);
}

TEST(DicomEnhancedImage, AFrameOfImpossibleGeometryRefusesTheSeriesNamingTheFrame)
{
  const std::string ct = PhantomSeriesIn(TempPath("enh-bad-single"), "CT", cfr::Matrix3::Identity(), CtUID);
  const std::string path = TempPath("enh-bad.dcm");
  WriteEnhanced(FramesOf(ct), path, EnhancedCt);
  EditDicom(path, [](gdcm::DataSet & ds) {
    auto frames = ds.GetDataElement(gdcm::Tag(0x5200, 0x9230)).GetValueAsSQ();
    PutGroup(
      frames->GetItem(7).GetNestedDataSet(), 0x0020, 0x9116, { { 0x0020, 0x0037, "1\\0\\0\\1\\0\\0", gdcm::VR::DS } });
    gdcm::DataElement de = ds.GetDataElement(gdcm::Tag(0x5200, 0x9230));
    de.SetValue(*frames);
    ds.Replace(de);
  });
  try
  {
    Register(path);
    ADD_FAILURE() << "read";
  }
  catch (const itk::DicomInputRefused & e)
  {
    EXPECT_NE(std::string(e.GetDescription())
                .find(path + ": frame 7: Plane Orientation Sequence (0020,9116) > Image Orientation Patient "
                             "(0020,0037): not two unit vectors at right angles; the series is refused"),
              std::string::npos)
      << e.GetDescription();
  }
  // A frame count the functional groups do not match: the file is no usable image.
  EditDicom(path, [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x0008, "41", gdcm::VR::IS); });
  const itk::DicomSliceHeader h = itk::ReadDicomSliceHeader(path);
  EXPECT_TRUE(h.LeftOut()) << h.FirstFault();
  EXPECT_EQ(h.FirstFault().find("Pixel Data (7FE0,0010)") != std::string::npos ||
              h.FirstFault().find("Per-frame Functional Groups Sequence") != std::string::npos,
            true)
    << h.FirstFault();
}

TEST(DicomEnhancedImage, AStudyFolderAndADicomDirListAndChooseTheirSeries)
{
  const std::string study = TempPath("study-folder");
  fs::remove_all(study);
  PhantomSeriesIn(study + "/CT/AXIAL", "CT", cfr::Matrix3::Identity(), CtUID);
  PhantomSeriesIn(study + "/MR", "MR", Oblique(), MrUID);
  // A link back up: followed once, not forever.
  fs::create_directory_symlink("..", study + "/MR/UP");
  const std::string list = ChoiceListOf(study);
  EXPECT_NE(list.find("holds 2 DICOM series"), std::string::npos) << list;
  EXPECT_NE(list.find(CtUID + "  (CT, 40 files"), std::string::npos) << list;
  EXPECT_NE(list.find(MrUID + "  (MR, 40 files"), std::string::npos) << list;
  const auto chosen = Register(study, MrUID);
  fs::remove(study + "/MR/UP");
  EXPECT_LE(CornerDistance(chosen->GetImageFromRobot(), Register(study + "/MR")->GetImageFromRobot()), 1e-9);
  // One series in a study folder registers without a choice.
  EXPECT_EQ(itk::ListDicomSeries(study + "/CT").size(), 1u);
  EXPECT_LT(CornerDistance(Register(study + "/CT")->GetImageFromRobot(), TruePose()), 0.2);

  // The study on media: file IDs as ISO 9660 wants them, and a DICOMDIR as GDCM's gdcmgendir writes one.
  const std::string media = TempPath("study-media");
  fs::remove_all(media);
  for (const std::string series : { "CT/AXIAL", "MR" })
  {
    fs::create_directories(media + "/" + series);
    int n = 0;
    for (const std::string & f : FilesIn(study + "/" + series))
    {
      const std::string copy = media + "/" + series + "/IM" + std::to_string(1000 + ++n);
      fs::copy_file(f, copy);
      MakeExplicit(copy); // GDCM's DICOMDIR generator takes explicit VR little endian files only
    }
  }
  gdcm::Directory directory;
  directory.Load(media, true);
  gdcm::DICOMDIRGenerator generator;
  generator.SetFilenames(directory.GetFilenames());
  generator.SetRootDirectory(media);
  generator.SetDescriptor("CFRTEST");
  ASSERT_TRUE(generator.Generate());
  gdcm::Writer writer;
  writer.SetFile(generator.GetFile());
  writer.SetFileName((media + "/DICOMDIR").c_str());
  ASSERT_TRUE(writer.Write());
  ASSERT_TRUE(itk::IsDicomDirFile(media + "/DICOMDIR"));
  EXPECT_EQ(itk::ReadDicomDirFiles(media + "/DICOMDIR").size(), 80u);
  EXPECT_EQ(itk::CurveFiducialInputKindOf(media + "/DICOMDIR"), itk::CurveFiducialInputKindEnum::DicomDirectory);
  const std::string dirList = ChoiceListOf(media + "/DICOMDIR");
  EXPECT_NE(dirList.find(CtUID + "  (CT, 40 files"), std::string::npos) << dirList;
  EXPECT_NE(dirList.find(MrUID + "  (MR, 40 files"), std::string::npos) << dirList;
  EXPECT_LE(CornerDistance(Register(media + "/DICOMDIR", CtUID)->GetImageFromRobot(),
                           Register(study + "/CT/AXIAL")->GetImageFromRobot()),
            1e-9);
  // The folder holding the DICOMDIR is read through it.
  EXPECT_EQ(itk::ListDicomSeries(media).size(), 2u);
}

TEST(DicomEnhancedImage, EachFileDecodesOnceAndStacksWithoutIdsAreTheirOrientations)
{
  const std::string        axial = PhantomSeriesIn(TempPath("enh-once-axial"), "CT", cfr::Matrix3::Identity(), CtUID);
  const std::string        oblique = PhantomSeriesIn(TempPath("enh-once-oblique"), "CT", Oblique(), ObliqueUID);
  std::vector<FrameSource> frames = FramesOf(axial), second = FramesOf(oblique);
  frames.insert(frames.end(), second.begin(), second.end());
  const std::string path = TempPath("enh-once.dcm");
  WriteEnhanced(frames, path, EnhancedCt);

  // No Stack ID: the two orientations are the stacks, numbered in the order of their first frame.
  const std::vector<itk::DicomSeriesSummary> series = itk::ScanDicomDirectory(path).Series();
  ASSERT_EQ(series.size(), 2u);
  EXPECT_EQ(series[0].uid, CtUID + "#1");
  EXPECT_EQ(series[1].uid, CtUID + "#2");
  EXPECT_EQ(series[1].numberOfFiles, 1u);
  EXPECT_EQ(series[1].numberOfFrames, 40u);

  const std::vector<itk::DicomSliceHeader> headers = itk::ReadDicomSliceHeaders({ path });
  ASSERT_EQ(headers.size(), 80u);
  EXPECT_EQ(headers[45].frameNumber, 46u);
  EXPECT_EQ(headers[45].stack, "2");
  itk::DicomMultiFrameDecoder decoder(headers);
  std::vector<char>           raw;
  gdcm::PixelFormat           format;
  gdcm::ImageReader           first;
  decoder.CopyFrame(headers[0], first, raw, format);
  EXPECT_FALSE(first.GetFile().GetDataSet().IsEmpty()) << "the first frame asked for decodes the file";
  gdcm::ImageReader unused;
  decoder.CopyFrame(headers[45], unused, raw, format);
  EXPECT_TRUE(unused.GetFile().GetDataSet().IsEmpty()) << "a later frame of the file is not decoded again";
  // Frame 46: the sixth slice of the oblique series, its stored values exactly.
  gdcm::ImageReader single;
  single.SetFileName(second[5].file.c_str());
  ASSERT_TRUE(single.Read());
  std::vector<char> expected(single.GetImage().GetBufferLength());
  ASSERT_TRUE(single.GetImage().GetBuffer(expected.data()));
  EXPECT_EQ(raw, expected);

  // The memory check counts the file decoded whole besides the float volume of a stack.
  std::vector<itk::DicomSliceHeader> stack;
  std::copy_if(headers.begin(), headers.end(), std::back_inserter(stack), [](const itk::DicomSliceHeader & h) {
    return h.stack == "1";
  });
  itk::DicomReadLimits limits;
  limits.availableMemory = 6u << 20; // half of it holds the stack as float (1.4 MiB), not the decode too (2.8 MiB)
  EXPECT_NO_THROW(itk::CheckDicomSeries(stack, CtUID + "#1", { 64u << 20 }));
  try
  {
    itk::CheckDicomSeries(stack, CtUID + "#1", limits);
    ADD_FAILURE() << "fits";
  }
  catch (const itk::DicomInputRefused & e)
  {
    EXPECT_NE(std::string(e.GetDescription()).find("40 slices as float (and the multi-frame file decoded whole) need"),
              std::string::npos)
      << e.GetDescription();
  }
}
