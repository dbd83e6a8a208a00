/*=========================================================================
 *  CurveFiducialRegistration — tests of the DICOM header check and the series scan: each kind of
 *  damaged file and series, what the check says (file and field) and what the scan does with it.
 *=========================================================================*/
#include "itkDicomFileStructure.h"
#include "itkDicomHeaderCheck.h"
#include "itkDicomSeriesScan.h"
#include "itkDicomTestUtilities.h"

#include "itkGDCMImageIO.h"
#include "itkImageFileReader.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace fs = std::filesystem;
using namespace itk::testing;
using Effect = itk::DicomFault::Effect;

namespace
{
// The first fault of a file, which must exist and name `field`.
void
ExpectFault(const itk::DicomSliceHeader & h, Effect effect, const std::string & field, const std::string & words)
{
  ASSERT_FALSE(h.faults.empty()) << h.file << " passed";
  const itk::DicomFault & f = h.faults.front();
  EXPECT_EQ(f.effect, effect) << f.Message();
  EXPECT_EQ(f.file, h.file);
  EXPECT_NE(f.field.find(field), std::string::npos) << f.Message();
  EXPECT_NE(f.Message().find(words), std::string::npos) << f.Message();
  EXPECT_EQ(f.Message().rfind(h.file, 0), 0u) << "the message starts with the file: " << f.Message();
}

// One file of the phantom, copied and edited.
itk::DicomSliceHeader
Damaged(const std::string & name, const std::function<void(gdcm::DataSet &)> & edit)
{
  const std::string dir = TempPath("dicom-files");
  fs::create_directories(dir);
  const std::string file = dir + "/" + name + ".dcm";
  fs::copy_file(FilesIn(PhantomSeries())[3], file, fs::copy_options::overwrite_existing);
  EditDicom(file, edit);
  return itk::ReadDicomSliceHeader(file);
}

std::string
MessageOf(const std::function<void()> & run)
{
  try
  {
    run();
  }
  catch (const itk::DicomInputRefused & e)
  {
    return e.GetDescription();
  }
  return "accepted";
}

// A scan of a damaged copy of the phantom series, and the check of its one series.
itk::DicomSeriesSlices
SeriesOf(const std::string & dir, const itk::DicomReadLimits & limits = {})
{
  const itk::DicomDirectoryScan scan = itk::ScanDicomDirectory(dir);
  const auto                    series = scan.Series();
  EXPECT_EQ(series.size(), 1u);
  return itk::SelectDicomSeries(scan, series.at(0).uid, limits);
}

std::string
RefusalOf(const std::string & dir)
{
  return MessageOf([&] { SeriesOf(dir); });
}

bool
Warned(const itk::DicomSeriesSlices & s, const std::string & file, const std::string & words)
{
  for (const itk::DicomFault & w : s.warnings)
  {
    if (w.file == file && w.Message().find(words) != std::string::npos)
    {
      EXPECT_EQ(w.effect, Effect::Warning);
      return true;
    }
  }
  return false;
}

std::string
AllWarnings(const itk::DicomSeriesSlices & s)
{
  std::string all;
  for (const itk::DicomFault & w : s.warnings)
  {
    all += w.Message() + "\n";
  }
  return all;
}
} // namespace

TEST(DicomHeaderCheck, AGoodSliceGivesItsOwnGeometry)
{
  const std::vector<std::string> files = FilesIn(PhantomSeries());
  const itk::DicomSliceHeader    h = itk::ReadDicomSliceHeader(files[2]);
  ASSERT_TRUE(h.Usable()) << h.FirstFault();
  EXPECT_TRUE(h.isDicom && h.isImage);
  EXPECT_EQ(h.rows, 36u);
  EXPECT_EQ(h.columns, 40u);
  EXPECT_EQ(h.bitsAllocated, 16u);
  EXPECT_NEAR(h.rowSpacing, 0.8, 1e-9);
  EXPECT_NEAR(h.columnSpacing, 0.9, 1e-9);
  EXPECT_EQ(h.pixelDataLength, 40u * 36u * 2u);
  // The geometry the phantom was written with: rotation columns, slice 2 at 2 × 2.5 mm.
  const cfr::Matrix3 d = PhantomDirection();
  EXPECT_LT((h.rowDirection - d.col(0)).norm(), 1e-5);
  EXPECT_LT((h.columnDirection - d.col(1)).norm(), 1e-5);
  const itk::DicomSliceHeader first = itk::ReadDicomSliceHeader(files[0]);
  EXPECT_NEAR((h.position - first.position).dot(d.col(2)), 5.0, 1e-4);
}

TEST(DicomHeaderCheck, ObjectsThatAreNoImagesAreLeftOut)
{
  // An RT Dose object aborted the process inside GDCMImageIO::CanReadFile.
  ExpectFault(
    Damaged("rtdose",
            [](gdcm::DataSet & ds) { SetText(ds, 0x0008, 0x0016, "1.2.840.10008.5.1.4.1.1.481.2", gdcm::VR::UI); }),
    Effect::LeaveOut,
    "SOP Class UID (0008,0016)",
    "RT Dose Storage) is not a CT, MR or PET image");
  ExpectFault(Damaged("nosop", [](gdcm::DataSet & ds) { Remove(ds, 0x0008, 0x0016); }),
              Effect::LeaveOut,
              "SOP Class UID",
              "missing");
  ExpectFault(
    Damaged("enhanced",
            [](gdcm::DataSet & ds) { SetText(ds, 0x0008, 0x0016, "1.2.840.10008.5.1.4.1.1.2.1", gdcm::VR::UI); }),
    Effect::LeaveOut,
    "Number of Frames (0028,0008)",
    "an Enhanced image needs 1 to 65535 frames");
}

TEST(DicomHeaderCheck, PixelModuleFaultsLeaveTheFileOut)
{
  // BitsAllocated 32 with 16 bits stored aborted inside GDCM's DoOverlayCleanup.
  ExpectFault(Damaged("bits32-16",
                      [](gdcm::DataSet & ds) {
                        SetUS(ds, 0x0028, 0x0100, 32);
                        SetPixelData(ds, std::string(40 * 36 * 4, '\0'));
                      }),
              Effect::LeaveOut,
              "Bits Stored (0028,0101)",
              "32-bit pixels must store 32 bits");
  ExpectFault(Damaged("bits32-short",
                      [](gdcm::DataSet & ds) {
                        SetUS(ds, 0x0028, 0x0100, 32);
                        SetUS(ds, 0x0028, 0x0101, 32);
                        SetUS(ds, 0x0028, 0x0102, 31);
                      }),
              Effect::LeaveOut,
              "Pixel Data (7FE0,0010)",
              "holds 2880 bytes, but Rows × Columns × Bits Allocated / 8 = 36 × 40 × 4 declare 5760");
  // 65535 × 65535 declared (8 GiB): refused from the header, nothing allocated.
  ExpectFault(Damaged("huge",
                      [](gdcm::DataSet & ds) {
                        SetUS(ds, 0x0028, 0x0010, 65535);
                        SetUS(ds, 0x0028, 0x0011, 65535);
                      }),
              Effect::LeaveOut,
              "Pixel Data (7FE0,0010)",
              "declare 8589672450");
  ExpectFault(Damaged("rows0", [](gdcm::DataSet & ds) { SetUS(ds, 0x0028, 0x0010, 0); }),
              Effect::LeaveOut,
              "Rows (0028,0010)",
              "0: no pixels");
  ExpectFault(Damaged("bits12", [](gdcm::DataSet & ds) { SetUS(ds, 0x0028, 0x0100, 12); }),
              Effect::LeaveOut,
              "Bits Allocated",
              "8, 16 or 32");
  ExpectFault(Damaged("highbit", [](gdcm::DataSet & ds) { SetUS(ds, 0x0028, 0x0102, 16); }),
              Effect::LeaveOut,
              "High Bit (0028,0102)",
              "Bits Stored − 1");
  ExpectFault(Damaged("rgb", [](gdcm::DataSet & ds) { SetUS(ds, 0x0028, 0x0002, 3); }),
              Effect::LeaveOut,
              "Samples per Pixel",
              "colour");
  ExpectFault(Damaged("frames", [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x0008, "2", gdcm::VR::IS); }),
              Effect::LeaveOut,
              "Number of Frames (0028,0008)",
              "single-frame");
  ExpectFault(Damaged("nopixels", [](gdcm::DataSet & ds) { Remove(ds, 0x7FE0, 0x0010); }),
              Effect::LeaveOut,
              "Pixel Data",
              "missing");
  ExpectFault(Damaged("slope", [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x1053, "0"); }),
              Effect::LeaveOut,
              "Rescale Slope (0028,1053)",
              "not 0");
  ExpectFault(Damaged("photometric", [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x0004, "RGB", gdcm::VR::CS); }),
              Effect::LeaveOut,
              "Photometric Interpretation",
              "MONOCHROME");
  ExpectFault(Damaged("noseries", [](gdcm::DataSet & ds) { Remove(ds, 0x0020, 0x000E); }),
              Effect::LeaveOut,
              "Series Instance UID",
              "missing");
}

// An overlay plane in the Overlay Data element (60xx,3000), as scanners write them.
void
AddOverlay(gdcm::DataSet & ds, const std::string & compression)
{
  SetUS(ds, 0x6000, 0x0010, 36);
  SetUS(ds, 0x6000, 0x0011, 40);
  SetText(ds, 0x6000, 0x0040, "G", gdcm::VR::CS);
  SetUS(ds, 0x6000, 0x0100, 1);
  SetUS(ds, 0x6000, 0x0102, 0);
  if (!compression.empty())
  {
    SetText(ds, 0x6000, 0x0060, compression, gdcm::VR::CS); // retired: GDCM asserts it is NONE
  }
  gdcm::DataElement data(gdcm::Tag(0x6000, 0x3000));
  data.SetVR(gdcm::VR::OW);
  const std::string bits(36 * 40 / 8, '\x55');
  data.SetByteValue(bits.data(), static_cast<std::uint32_t>(bits.size()));
  ds.Replace(data);
}

TEST(DicomHeaderCheck, HeadersGdcmAbortsOnAreLeftOutAndThisProcessGoesOn)
{
  // Each aborted the whole process inside GDCM's PixmapReader (the fuzzer found them): GDCM now
  // reads every header first in a child process, and the slice is left out naming the assertion.
  ExpectFault(
    Damaged("recognition-code", [](gdcm::DataSet & ds) { SetText(ds, 0x0008, 0x0010, "NOT-ACR", gdcm::VR::SH); }),
    Effect::LeaveOut,
    "",
    "GDCM dies reading its header (signal 6");
  const itk::DicomSliceHeader compressed =
    Damaged("overlay-compressed", [](gdcm::DataSet & ds) { AddOverlay(ds, "LZW"); });
  ExpectFault(compressed, Effect::LeaveOut, "", "GDCM dies reading its header");
  EXPECT_NE(compressed.FirstFault().find("gdcmOverlay.cxx"), std::string::npos) << compressed.FirstFault();
  EXPECT_NE(compressed.FirstFault().find("Assertion"), std::string::npos) << compressed.FirstFault();
  ExpectFault(Damaged("overlay-unknown-element",
                      [](gdcm::DataSet & ds) {
                        AddOverlay(ds, "");
                        SetUS(ds, 0x6000, 0x0099, 1); // no element GDCM's Overlay knows
                      }),
              Effect::LeaveOut,
              "",
              "GDCM dies reading its header");
  // What GDCM reads survives the probe: an overlay as scanners write it, and Recognition Codes
  // of the ACR-NEMA files GDCM names.
  const itk::DicomSliceHeader overlay = Damaged("overlay", [](gdcm::DataSet & ds) { AddOverlay(ds, "NONE"); });
  EXPECT_TRUE(overlay.Usable()) << overlay.FirstFault();
  const itk::DicomSliceHeader acrNema =
    Damaged("acr-nema", [](gdcm::DataSet & ds) { SetText(ds, 0x0008, 0x0010, "ACR-NEMA 2.0", gdcm::VR::SH); });
  EXPECT_TRUE(acrNema.Usable()) << acrNema.FirstFault();
  auto io = itk::GDCMImageIO::New();
  io->SetFileName(overlay.file);
  EXPECT_NO_THROW(io->ReadImageInformation());
}

TEST(DicomHeaderCheck, AScanProbesItsHeadersTogetherAndGoesOnAfterEachDeath)
{
  // A series' headers go to GDCM's child in one exchange: each death costs its own slice only,
  // and the child started again reads the slices after it, the last one of the series included.
  const std::string              dir = CopyOf(PhantomSeries(), "series-probe-deaths");
  const std::vector<std::string> files = FilesIn(dir);
  ASSERT_GE(files.size(), 8u);
  const std::vector<std::size_t> deadly = { 0, 3, 4, files.size() - 1 }; // first, two in a row, last
  for (std::size_t i : deadly)
  {
    EditDicom(files[i], [](gdcm::DataSet & ds) { AddOverlay(ds, "LZW"); });
  }
  const itk::DicomDirectoryScan scan = itk::ScanDicomDirectory(dir);
  ASSERT_EQ(scan.files.size(), files.size());
  for (std::size_t i = 0; i < files.size(); ++i)
  {
    const itk::DicomSliceHeader & h = scan.files[i];
    EXPECT_EQ(h.file, files[i]);
    if (std::find(deadly.begin(), deadly.end(), i) != deadly.end())
    {
      ExpectFault(h, Effect::LeaveOut, "", "GDCM dies reading its header (signal 6");
      EXPECT_NE(h.FirstFault().find("gdcmOverlay.cxx"), std::string::npos) << h.FirstFault();
    }
    else
    {
      EXPECT_TRUE(h.Usable()) << h.FirstFault();
    }
  }
  // The same files one at a time give the same verdicts.
  for (std::size_t i = 0; i < files.size(); ++i)
  {
    EXPECT_EQ(itk::ReadDicomSliceHeader(files[i]).FirstFault(), scan.files[i].FirstFault()) << files[i];
  }
}

TEST(DicomHeaderCheck, AConsistent32BitSliceIsUsableAndGdcmReadsIt)
{
  const itk::DicomSliceHeader h = Damaged("bits32-32", [](gdcm::DataSet & ds) {
    const std::string pixels = ValueOf(ds, 0x7FE0, 0x0010);
    std::string       wide;
    for (std::size_t i = 0; i + 1 < pixels.size(); i += 2)
    {
      const std::int32_t v = static_cast<std::int16_t>(static_cast<unsigned char>(pixels[i]) |
                                                       (static_cast<unsigned char>(pixels[i + 1]) << 8));
      wide.append(reinterpret_cast<const char *>(&v), 4);
    }
    SetPixelData(ds, wide);
    SetUS(ds, 0x0028, 0x0100, 32);
    SetUS(ds, 0x0028, 0x0101, 32);
    SetUS(ds, 0x0028, 0x0102, 31);
  });
  ASSERT_TRUE(h.Usable()) << h.FirstFault();
  auto reader = itk::ImageFileReader<itk::Image<float, 3>>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  reader->SetFileName(h.file);
  reader->Update();
  auto original = itk::ImageFileReader<itk::Image<float, 3>>::New();
  original->SetImageIO(itk::GDCMImageIO::New());
  original->SetFileName(FilesIn(PhantomSeries())[3]);
  original->Update();
  const std::size_t n = 40 * 36;
  for (std::size_t i = 0; i < n; ++i)
  {
    ASSERT_EQ(reader->GetOutput()->GetBufferPointer()[i], original->GetOutput()->GetBufferPointer()[i])
      << "pixel " << i;
  }
}

TEST(DicomHeaderCheck, RescaleSlopeAndInterceptAreKeptAsGdcmAppliesThem)
{
  // Kept in the header so that the pixel read does not parse them again: the values GDCM applies.
  const itk::DicomSliceHeader h = Damaged("rescaled", [](gdcm::DataSet & ds) {
    SetText(ds, 0x0028, 0x1053, "2.5");
    SetText(ds, 0x0028, 0x1052, "-1024");
  });
  ASSERT_TRUE(h.Usable()) << h.FirstFault();
  EXPECT_EQ(h.rescaleSlope, 2.5);
  EXPECT_EQ(h.rescaleIntercept, -1024.0);
  auto io = itk::GDCMImageIO::New();
  io->SetFileName(h.file);
  io->ReadImageInformation();
  EXPECT_EQ(io->GetRescaleSlope(), h.rescaleSlope);
  EXPECT_EQ(io->GetRescaleIntercept(), h.rescaleIntercept);
  // Absent: the identity.
  const itk::DicomSliceHeader plain = Damaged("unscaled", [](gdcm::DataSet & ds) {
    Remove(ds, 0x0028, 0x1053);
    Remove(ds, 0x0028, 0x1052);
  });
  ASSERT_TRUE(plain.Usable()) << plain.FirstFault();
  EXPECT_EQ(plain.rescaleSlope, 1.0);
  EXPECT_EQ(plain.rescaleIntercept, 0.0);
  // Refused values are not kept: the file is left out, its fields stay the identity.
  const itk::DicomSliceHeader bad =
    Damaged("intercept", [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x1052, "1e300"); });
  ExpectFault(bad, Effect::LeaveOut, "Rescale Intercept (0028,1052)", "within ±1e6");
  EXPECT_EQ(bad.rescaleIntercept, 0.0);
}

TEST(DicomHeaderCheck, GeometryFaultsRefuseTheSeries)
{
  ExpectFault(Damaged("spacing0", [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x0030, "0\\0"); }),
              Effect::RefuseSeries,
              "Pixel Spacing (0028,0030)",
              "\"0\\0\": the spacings must be positive");
  ExpectFault(Damaged("spacing1", [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x0030, "0.8"); }),
              Effect::RefuseSeries,
              "Pixel Spacing (0028,0030)",
              "not 2 numbers");
  ExpectFault(Damaged("noipp", [](gdcm::DataSet & ds) { Remove(ds, 0x0020, 0x0032); }),
              Effect::RefuseSeries,
              "Image Position Patient (0020,0032)",
              "missing: the slice's place is unknown");
  ExpectFault(Damaged("ippnan", [](gdcm::DataSet & ds) { SetText(ds, 0x0020, 0x0032, "1\\nan\\3"); }),
              Effect::RefuseSeries,
              "Image Position Patient (0020,0032)",
              "not 3 numbers");
  ExpectFault(Damaged("iopskew", [](gdcm::DataSet & ds) { SetText(ds, 0x0020, 0x0037, "1\\0\\0\\0.1\\1\\0"); }),
              Effect::RefuseSeries,
              "Image Orientation Patient (0020,0037)",
              "not two unit vectors at right angles");
  ExpectFault(Damaged("noiop", [](gdcm::DataSet & ds) { Remove(ds, 0x0020, 0x0037); }),
              Effect::RefuseSeries,
              "Image Orientation Patient (0020,0037)",
              "missing");
}

TEST(DicomHeaderCheck, FilesThatAreNoDicomAreNamed)
{
  const std::string dir = TempPath("dicom-files");
  fs::create_directories(dir);
  const std::string empty = dir + "/empty.dcm", text = dir + "/notes.txt", cut = dir + "/cut.dcm",
                    garbage = dir + "/garbage.dcm", dangling = dir + "/dangling.dcm";
  WriteBytes(empty, "");
  WriteBytes(text,
             "not a DICOM file at all, but long enough to have 132 bytes of preamble and more text after it: "
             "lorem ipsum dolor sit amet, consectetur adipiscing elit");
  const std::string slice = ReadBytes(FilesIn(PhantomSeries())[0]);
  WriteBytes(cut, slice.substr(0, slice.size() - 100));
  // This file meta element (VR UI, length 0xFFFF) aborted the process inside GDCM's parser.
  WriteBytes(garbage, std::string(128, '\0') + "DICM" + std::string("\x02\x00\x10\x00UI\xff\xff", 8));
  fs::remove(dangling);
  fs::create_symlink(dir + "/nowhere.dcm", dangling);
  ExpectFault(itk::ReadDicomSliceHeader(empty), Effect::LeaveOut, "", "is empty (0 bytes)");
  ExpectFault(itk::ReadDicomSliceHeader(text), Effect::LeaveOut, "", "no \"DICM\" at byte 128");
  ExpectFault(itk::ReadDicomSliceHeader(cut), Effect::LeaveOut, "Pixel Data (7FE0,0010)", "(truncated)");
  ExpectFault(itk::ReadDicomSliceHeader(garbage), Effect::LeaveOut, "", "the file ends inside the file meta group");
  ExpectFault(itk::ReadDicomSliceHeader(dangling), Effect::LeaveOut, "", "cannot be read: No such file or directory");
  ExpectFault(itk::ReadDicomSliceHeader(dir), Effect::LeaveOut, "", "not a regular file");
}

TEST(DicomHeaderCheck, ExplicitVRFilesReadTheSame)
{
  const std::string dir = TempPath("dicom-files");
  fs::create_directories(dir);
  const std::string file = dir + "/explicit.dcm";
  fs::copy_file(FilesIn(PhantomSeries())[2], file, fs::copy_options::overwrite_existing);
  MakeExplicit(file);
  const itk::DicomSliceHeader e = itk::ReadDicomSliceHeader(file),
                              i = itk::ReadDicomSliceHeader(FilesIn(PhantomSeries())[2]);
  ASSERT_TRUE(e.Usable()) << e.FirstFault();
  EXPECT_EQ(e.transferSyntax, "1.2.840.10008.1.2.1");
  EXPECT_EQ(e.rows, i.rows);
  EXPECT_EQ(e.position, i.position);
  EXPECT_EQ(e.rowSpacing, i.rowSpacing);
  EXPECT_EQ(e.pixelDataLength, i.pixelDataLength);
  // A US field of another VR is named (in explicit VR the VR is in the file).
  EditDicom(file, [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x0010, "36", gdcm::VR::IS); });
  ExpectFault(
    itk::ReadDicomSliceHeader(file), Effect::LeaveOut, "Rows (0028,0010)", "is not one unsigned 16-bit value (VR US)");
}

class DicomFileStructurePrefixes : public ::testing::TestWithParam<bool>
{};

TEST_P(DicomFileStructurePrefixes, TheWalkNeverReadsBeyondItsBuffer)
{
  std::string file = FilesIn(PhantomSeries())[0];
  if (GetParam())
  {
    file = TempPath("dicom-files") + "/explicit-walk.dcm";
    fs::create_directories(fs::path(file).parent_path());
    fs::copy_file(FilesIn(PhantomSeries())[0], file, fs::copy_options::overwrite_existing);
    MakeExplicit(file);
  }
  const std::string             slice = ReadBytes(file);
  const auto *                  bytes = reinterpret_cast<const unsigned char *>(slice.data());
  const itk::DicomFileStructure whole = itk::WalkDicomFile(bytes, slice.size(), slice.size());
  ASSERT_TRUE(whole.WellFormed()) << whole.fault;
  EXPECT_EQ(whole.pixelDataLength, 40u * 36u * 2u);
  EXPECT_EQ(whole.pixelDataOffset + whole.pixelDataLength, slice.size());
  // Every prefix of the file: either more is asked for, or the walk is done (the pixel data reached).
  for (std::size_t n = 0; n < slice.size(); n += 7)
  {
    const itk::DicomFileStructure part = itk::WalkDicomFile(bytes, n, slice.size());
    EXPECT_TRUE(part.needMore || (part.WellFormed() && n >= part.pixelDataOffset)) << n << ": " << part.fault;
    // As a whole (truncated) file: a fault, or the pixel data reached with fewer bytes than declared.
    const itk::DicomFileStructure cut = itk::WalkDicomFile(bytes, n, n);
    EXPECT_FALSE(cut.needMore);
    EXPECT_TRUE(!cut.WellFormed() || !cut.hasPixelData || cut.pixelDataAvailable < cut.pixelDataLength) << n;
  }
}

INSTANTIATE_TEST_SUITE_P(ImplicitAndExplicitVR, DicomFileStructurePrefixes, ::testing::Values(false, true));

TEST(DicomSeriesScan, ACleanSeriesIsSortedWithItsOwnPositions)
{
  const itk::DicomSeriesSlices s = SeriesOf(PhantomSeries());
  ASSERT_EQ(s.slices.size(), 8u);
  EXPECT_TRUE(s.warnings.empty()) << AllWarnings(s);
  for (std::size_t k = 1; k < s.positions.size(); ++k)
  {
    EXPECT_NEAR(s.positions[k] - s.positions[k - 1], 2.5, 1e-4);
  }
  EXPECT_EQ(s.floatBytes, 40u * 36u * 8u * 4u);
  EXPECT_EQ(s.Planes().size(), 8u);
}

TEST(DicomSeriesScan, MissingZeroByteUnreadableOrBrokenSlicesAreLeftOutAndTheGapNamed)
{
  const std::string              dir = CopyOf(PhantomSeries(), "series-missing");
  const std::vector<std::string> files = FilesIn(dir);
  const itk::DicomSeriesSlices   clean = SeriesOf(PhantomSeries());
  fs::remove(files[2]);
  WriteBytes(files[5], "");
  fs::remove(files[6]);
  fs::create_symlink(dir + "/gone.dcm", files[6]);
  const itk::DicomSeriesSlices s = SeriesOf(dir);
  ASSERT_EQ(s.slices.size(), 5u) << AllWarnings(s);
  EXPECT_TRUE(Warned(s, files[5], "is empty (0 bytes)")) << AllWarnings(s);
  EXPECT_TRUE(Warned(s, files[6], "cannot be read")) << AllWarnings(s);
  EXPECT_TRUE(Warned(s, files[3], "a gap (1 slice(s) missing?)")) << AllWarnings(s);
  EXPECT_TRUE(Warned(s, files[7], "a gap (2 slice(s) missing?)")) << AllWarnings(s);
  // Each slice keeps its own position: exactly where it was in the whole series.
  const std::vector<std::size_t> kept = { 0, 1, 3, 4, 7 };
  for (std::size_t k = 0; k < kept.size(); ++k)
  {
    EXPECT_EQ(s.slices[k].file, files[kept[k]]);
    EXPECT_DOUBLE_EQ(s.positions[k], clean.positions[kept[k]]);
  }
}

TEST(DicomSeriesScan, ACopiedSliceIsCollapsedTwoSlicesAtOnePlaceRefuse)
{
  const std::string dir = CopyOf(PhantomSeries(), "series-duplicate");
  const auto        files = FilesIn(dir);
  fs::copy_file(files[4], dir + "/copy-of-4.dcm");
  const itk::DicomSeriesSlices s = SeriesOf(dir);
  EXPECT_EQ(s.slices.size(), 8u);
  EXPECT_TRUE(Warned(s, files[4], "a copy of " + dir + "/copy-of-4.dcm") ||
              Warned(s, dir + "/copy-of-4.dcm", "a copy of " + files[4]))
    << AllWarnings(s);
  // Another instance at the position of slice 4: two echoes in one series?
  EditDicom(dir + "/copy-of-4.dcm",
            [](gdcm::DataSet & ds) { SetText(ds, 0x0008, 0x0018, "1.2.3.4.5.6.7", gdcm::VR::UI); });
  const std::string m = RefusalOf(dir);
  EXPECT_NE(m.find("Image Position Patient (0020,0032)"), std::string::npos) << m;
  EXPECT_NE(m.find("two slices at one position"), std::string::npos) << m;
  EXPECT_NE(m.find(files[4]), std::string::npos) << m;
  EXPECT_NE(m.find("copy-of-4.dcm"), std::string::npos) << m;
}

TEST(DicomSeriesScan, EverySliceAtOnePositionIsRefused)
{
  const std::string dir = CopyOf(PhantomSeries(), "series-one-position");
  const std::string ipp = [&] {
    gdcm::Reader r;
    r.SetFileName(FilesIn(dir)[0].c_str());
    r.Read();
    return ValueOf(r.GetFile().GetDataSet(), 0x0020, 0x0032);
  }();
  for (const std::string & f : FilesIn(dir))
  {
    EditDicom(f, [&](gdcm::DataSet & ds) { SetText(ds, 0x0020, 0x0032, ipp); });
  }
  EXPECT_NE(RefusalOf(dir).find("two slices at one position"), std::string::npos) << RefusalOf(dir);
}

TEST(DicomSeriesScan, ASliceOfAnotherOrientationSpacingOrSizeRefusesTheSeriesNamingIt)
{
  const std::string dir = CopyOf(PhantomSeries(), "series-odd-slice");
  const auto        files = FilesIn(dir);
  EditDicom(files[5], [](gdcm::DataSet & ds) { SetText(ds, 0x0020, 0x0037, "1\\0\\0\\0\\0.98480775\\0.17364818"); });
  std::string m = RefusalOf(dir);
  EXPECT_EQ(m.rfind(files[5] + ": Image Orientation Patient (0020,0037)", 0), 0u) << m;
  EXPECT_NE(m.find("where 7 of the 8 slices have"), std::string::npos) << m;

  fs::copy_file(
    PhantomSeries() + "/" + fs::path(files[5]).filename().string(), files[5], fs::copy_options::overwrite_existing);
  EditDicom(files[2], [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x0030, "0.7\\0.9"); });
  m = RefusalOf(dir);
  EXPECT_EQ(m.rfind(files[2] + ": Pixel Spacing (0028,0030): 0.7\\0.9", 0), 0u) << m;
}

TEST(DicomSeriesScan, ZeroPixelSpacingOrMissingPositionRefusesNamingTheFileAndField)
{
  for (const auto & [name, edit, field] :
       { std::make_tuple(
           "series-spacing0",
           std::function<void(gdcm::DataSet &)>([](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x0030, "0\\0"); }),
           "Pixel Spacing (0028,0030)"),
         std::make_tuple("series-noipp",
                         std::function<void(gdcm::DataSet &)>([](gdcm::DataSet & ds) { Remove(ds, 0x0020, 0x0032); }),
                         "Image Position Patient (0020,0032)") })
  {
    const std::string dir = CopyOf(PhantomSeries(), name);
    for (const std::string & f : FilesIn(dir))
    {
      EditDicom(f, edit);
    }
    const std::string m = RefusalOf(dir);
    EXPECT_EQ(m.rfind(FilesIn(dir)[0] + ": " + field, 0), 0u) << m;
    EXPECT_NE(m.find("the series is refused"), std::string::npos) << m;
  }
}

TEST(DicomSeriesScan, NoImageObjectsInTheDirectoryAreWarningsNotSeries)
{
  const std::string dir = CopyOf(PhantomSeries(), "series-with-rtdose");
  fs::copy_file(FilesIn(dir)[0], dir + "/rtdose.dcm");
  EditDicom(dir + "/rtdose.dcm", [](gdcm::DataSet & ds) {
    SetText(ds, 0x0008, 0x0016, "1.2.840.10008.5.1.4.1.1.481.2", gdcm::VR::UI);
    SetText(ds, 0x0020, 0x000E, "1.2.3.999", gdcm::VR::UI);
  });
  WriteBytes(dir + "/README.txt", "exported by the scanner");
  const itk::DicomSeriesSlices s = SeriesOf(dir);
  EXPECT_EQ(s.slices.size(), 8u);
  EXPECT_TRUE(Warned(s, dir + "/rtdose.dcm", "in no image series")) << AllWarnings(s);
  EXPECT_TRUE(Warned(
    s,
    dir + "/README.txt",
    "README.txt: left out, in no image series: is not a well-formed DICOM file: not a DICOM Part 10 file (23 bytes"))
    << AllWarnings(s);
}

TEST(DicomSeriesScan, EveryFileDeclaringAHugeImageIsRefusedBeforeAnyAllocation)
{
  const std::string dir = CopyOf(PhantomSeries(), "series-huge");
  for (const std::string & f : FilesIn(dir))
  {
    EditDicom(f, [](gdcm::DataSet & ds) {
      SetUS(ds, 0x0028, 0x0010, 65535);
      SetUS(ds, 0x0028, 0x0011, 65535);
    });
  }
  const std::string m = RefusalOf(dir);
  EXPECT_NE(m.find("no usable slice in the series"), std::string::npos) << m;
  EXPECT_NE(m.find(FilesIn(dir)[0] + ": Pixel Data (7FE0,0010): holds 2880 bytes"), std::string::npos) << m;
}

TEST(DicomSeriesScan, TheVolumeMustFitInMemory)
{
  itk::DicomReadLimits limits;
  limits.availableMemory = 40 * 36 * 8 * 4; // the volume would take all of it
  const std::string m = MessageOf([&] { SeriesOf(PhantomSeries(), limits); });
  EXPECT_NE(m.find("Rows (0028,0010) × Columns (0028,0011): 36 × 40 × 8 slices as float need 45 KiB, more than 50% of "
                   "the 45 KiB available"),
            std::string::npos)
    << m;
  limits.availableMemory = 2 * 40 * 36 * 8 * 4;
  EXPECT_EQ(SeriesOf(PhantomSeries(), limits).slices.size(), 8u);
  EXPECT_GT(itk::AvailableMemory(), 1u << 20);
}

TEST(DicomSeriesScan, UnevenStepsAndGantryTiltAreWarnedAndKeptExact)
{
  const std::string            dir = CopyOf(PhantomSeries(), "series-tilt");
  const auto                   files = FilesIn(dir);
  const itk::DicomSeriesSlices clean = SeriesOf(PhantomSeries());
  // Each origin moved 0.5 mm per slice along the row direction: a sheared (tilted) stack; slice 6 0.4 mm off.
  for (std::size_t k = 0; k < files.size(); ++k)
  {
    const cfr::Vector3 p =
      clean.slices[k].position + 0.5 * k * clean.slices[k].rowDirection + (k == 6 ? 0.4 : 0.0) * clean.normal;
    std::ostringstream text;
    text << std::setprecision(12) << p.x() << "\\" << p.y() << "\\" << p.z();
    EditDicom(files[k], [&](gdcm::DataSet & ds) { SetText(ds, 0x0020, 0x0032, text.str()); });
  }
  const itk::DicomSeriesSlices s = SeriesOf(dir);
  ASSERT_EQ(s.slices.size(), 8u);
  EXPECT_TRUE(Warned(s, files[0], "gantry tilt 11.31°?")) << AllWarnings(s);
  EXPECT_TRUE(Warned(s, files[6], "a step of 2.900 mm")) << AllWarnings(s);
  EXPECT_TRUE(Warned(s, files[7], "a step of 2.100 mm")) << AllWarnings(s);
  EXPECT_TRUE(Warned(s, files[7], "uneven spacing")) << AllWarnings(s);
  for (std::size_t k = 0; k < files.size(); ++k)
  {
    EXPECT_LT((s.Planes()[k].origin - (clean.slices[k].position + 0.5 * k * clean.slices[k].rowDirection +
                                       (k == 6 ? 0.4 : 0.0) * clean.normal))
                .norm(),
              1e-6);
  }
}

namespace
{
// One RLE frame: the 64-byte header (segment count, offsets), then the segments' bytes.
std::vector<unsigned char>
RleFrame(std::uint32_t declared, const std::vector<std::vector<unsigned char>> & segments)
{
  std::vector<unsigned char> frame(64, 0);
  const auto                 put = [&frame](std::size_t at, std::uint32_t v) {
    for (int b = 0; b < 4; ++b)
    {
      frame[at + b] = static_cast<unsigned char>(v >> (8 * b));
    }
  };
  put(0, declared);
  std::uint32_t offset = 64;
  for (std::size_t s = 0; s < segments.size() && s < 15; ++s)
  {
    put(4 + 4 * s, offset);
    offset += static_cast<std::uint32_t>(segments[s].size());
  }
  for (const auto & segment : segments)
  {
    frame.insert(frame.end(), segment.begin(), segment.end());
  }
  return frame;
}

std::string
RleFault(const std::vector<unsigned char> & frame, unsigned segments, std::uint64_t segmentBytes)
{
  return itk::RleFrameFault(frame.data(), frame.size(), segments, segmentBytes);
}
} // namespace

// GDCM divides by the header's segment count and asserts that each segment decodes to exactly
// Rows × Columns bytes: every way a frame breaks that is named, and a frame that keeps it passes.
TEST(DicomFileStructure, AnRleFrameIsDryRunBeforeGdcmDecodesIt)
{
  // 2 × 2 pixels of 16 bits: two segments of 4 bytes (a literal run of 4; a repeat of 4 after a no-op).
  const std::vector<unsigned char> literal4 = { 3, 10, 20, 30, 40 }, repeat4 = { 0x80, 0xFD, 7 };
  EXPECT_EQ(RleFault(RleFrame(2, { literal4, repeat4 }), 2, 4), "");
  EXPECT_EQ(RleFault(RleFrame(2, { { 1, 1, 2, 0xFF, 3 }, { 0, 9, 0xFE, 8 } }), 2, 4), ""); // runs of 2+2, 1+3

  EXPECT_NE(RleFault(RleFrame(0, {}), 2, 4).find("declares 0 segments"), std::string::npos);
  EXPECT_NE(RleFault(RleFrame(1, { literal4 }), 2, 4).find("the pixel format needs 2"), std::string::npos);
  EXPECT_NE(RleFault(RleFrame(16, { literal4, repeat4 }), 16, 4).find("declares 16"), std::string::npos);
  EXPECT_NE(RleFault(std::vector<unsigned char>(40, 0), 2, 4).find("shorter than the 64-byte"), std::string::npos);

  auto moved = RleFrame(2, { literal4, repeat4 });
  moved[4] = 60; // the first segment inside the header
  EXPECT_NE(RleFault(moved, 2, 4).find("not 64"), std::string::npos);
  auto beyond = RleFrame(2, { literal4, repeat4 });
  beyond[8] = 0xF0; // the second segment past the frame's end
  EXPECT_NE(RleFault(beyond, 2, 4).find("spans bytes"), std::string::npos);

  // A run that overshoots the segment's size (GDCM asserts), one that reads past the segment,
  // a segment that ends early (GDCM's stream fails, and it asserts on that too).
  EXPECT_NE(RleFault(RleFrame(2, { { 4, 1, 2, 3, 4, 5 }, repeat4 }), 2, 4).find("decodes to 5"), std::string::npos);
  EXPECT_NE(RleFault(RleFrame(2, { { 3, 1, 2 }, repeat4 }), 2, 4).find("a run past its end"), std::string::npos);
  EXPECT_NE(RleFault(RleFrame(2, { { 1, 1, 2 }, repeat4 }), 2, 4).find("ends after 2 of 4"), std::string::npos);
  EXPECT_NE(RleFault(RleFrame(2, { literal4, { 0x80, 0x80 } }), 2, 4).find("ends after 0 of 4"), std::string::npos);
}

// The file libFuzzer found (an RLE header of zero segments: GDCM's decoder divided by zero while
// ITK read the header) is left out by the header check, with the reason, before GDCM decodes it.
TEST(DicomHeaderCheck, AnRleSliceGdcmWouldDivideByZeroOnIsLeftOutNamingItsHeader)
{
  const std::string file =
    std::string(CFR_SOURCE_DIR) + "/test/fuzz/regressions/dicom/rle-zero-segments-divides-by-zero-in-gdcm.dcm";
  const itk::DicomSliceHeader header = itk::ReadDicomSliceHeader(file);
  EXPECT_FALSE(header.Usable());
  bool named = false;
  for (const auto & fault : header.faults)
  {
    named = named || fault.what.find("its RLE header declares 0 segments") != std::string::npos;
  }
  EXPECT_TRUE(named);
}
