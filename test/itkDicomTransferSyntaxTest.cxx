/*=========================================================================
 *  CurveFiducialRegistration — tests of the transfer syntaxes: a phantom series converted by
 *  GDCM's gdcmconv and dcmtk's tools into every syntax GDCM decodes registers as the uncompressed
 *  one (lossless: the same pose within 1e-9; lossy: within the predicted TRE, warned), and
 *  damaged JPEG, JPEG-LS and JPEG 2000 frames are left out naming the file while the series goes on.
 *=========================================================================*/
#include "itkCurveFiducialImageFileRegistration.h"
#include "itkCurveFiducialImageFile.h"
#include "itkDicomCodestreamCheck.h"
#include "itkDicomFileStructure.h"
#include "itkDicomHeaderCheck.h"
#include "itkDicomTestUtilities.h"
#include "itkDicomTransferSyntax.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <random>

namespace
{
namespace fs = std::filesystem;
using itk::testing::TempPath;
using Registration = itk::CurveFiducialImageFileRegistration;

constexpr unsigned Slices = 16;

// Targets in the device frame, at the frame and 30 mm off it along each axis.
const std::vector<cfr::Vector3> Targets = { cfr::Vector3(0, 0, 0),
                                            cfr::Vector3(30, 0, 0),
                                            cfr::Vector3(0, 30, 0),
                                            cfr::Vector3(0, 0, 30),
                                            cfr::Vector3(0, 0, -30) };

/** The phantom series (implicit VR, as the phantom writes it), once per test process. */
const std::string &
Phantom()
{
  static const std::string dir = [] {
    const std::string root = TempPath("transfer-syntax-" + std::to_string(::getpid()));
    fs::remove_all(root);
    fs::create_directories(root);
    auto generator = itk::CurveFiducialPhantomGenerator::New();
    generator->SetPattern(cfr::FiducialPattern::Paper());
    cfr::RigidTransform pose;
    pose.R = (Eigen::AngleAxisd(0.35, cfr::Vector3::UnitZ()) * Eigen::AngleAxisd(0.17, cfr::Vector3::UnitX()))
               .toRotationMatrix();
    pose.b = cfr::Vector3(3.0, -2.0, 16.0);
    generator->SetImageFromDevice(pose);
    generator->SetModality(itk::CurveFiducialPhantomGenerator::Modality::CT);
    generator->SetSize({ { 96, 96, Slices } });
    generator->SetSpacing(cfr::Vector3(0.8, 0.8, 2.0));
    generator->SetSeed(7);
    itk::WriteDicomSeries(generator->Generate(), root + "/raw", {});
    std::atexit([] { fs::remove_all(TempPath("transfer-syntax-" + std::to_string(::getpid()))); });
    return root + "/raw";
  }();
  return dir;
}

/** `program` on the PATH, or the test fails saying which package holds it (scripts/setup.sh). */
std::string
Tool(const std::string & program)
{
  for (const char * dir : { "/usr/bin", "/usr/local/bin", "/bin" })
  {
    if (fs::exists(fs::path(dir) / program))
    {
      return (fs::path(dir) / program).string();
    }
  }
  ADD_FAILURE() << program << " is not installed (Debian: libgdcm-tools for gdcmconv, dcmtk for dcm*; "
                << "scripts/setup.sh installs both)";
  return program;
}

/** Every file of the phantom converted by `command` (its arguments before the input and output
 * files) into the directory `name`. */
std::string
Converted(const std::string & name, const std::string & program, const std::string & options)
{
  const std::string & from = Phantom(); // first: it makes the directory `to` is in
  const std::string   to = TempPath("transfer-syntax-" + std::to_string(::getpid()) + "/" + name);
  fs::remove_all(to);
  fs::create_directories(to);
  const std::string tool = Tool(program);
  for (const std::string & file : itk::testing::FilesIn(from))
  {
    const std::string out = to + "/" + fs::path(file).filename().string();
    const std::string command = tool + " " + options + " '" + file + "' '" + out + "' > /dev/null 2>&1";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
  }
  return to;
}

struct Registered
{
  cfr::RigidTransform      imageFromRobot;
  cfr::PoseResult          result;
  std::vector<std::string> warnings;
  std::size_t              slices = 0;
};

Registered
Register(const std::string & dir)
{
  SCOPED_TRACE(dir);
  auto registration = Registration::New();
  registration->SetFileName(dir);
  registration->SetPattern(cfr::FiducialPattern::Paper());
  cfr::SolverOptions options;
  options.targets = Targets;
  registration->SetSolverOptions(options);
  Registered r;
  try
  {
    registration->Update();
  }
  catch (const itk::ExceptionObject & e)
  {
    ADD_FAILURE() << dir << ": " << e.GetDescription() << "\n" << registration->GetReadWarnings().size() << " warnings";
    r.result.message = e.GetDescription();
    return r;
  }
  r.imageFromRobot = registration->GetImageFromRobot();
  r.result = registration->GetResult();
  r.warnings = registration->GetReadWarnings();
  r.slices = registration->GetSliceFiles().size();
  return r;
}

const Registered &
Reference()
{
  static const Registered reference = Register(Phantom());
  return reference;
}

// The largest distance between where the two poses put a target (mm).
double
LargestTargetShift(const cfr::RigidTransform & a, const cfr::RigidTransform & b)
{
  double largest = 0;
  for (const cfr::Vector3 & t : Targets)
  {
    largest = std::max(largest, (a.R * t + a.b - (b.R * t + b.b)).norm());
  }
  return largest;
}

std::string
Joined(const std::vector<std::string> & lines)
{
  std::string all;
  for (const std::string & l : lines)
  {
    all += l + "\n";
  }
  return all;
}

std::string
FirstTransferSyntax(const std::string & dir)
{
  return itk::ReadDicomSliceHeader(itk::testing::FilesIn(dir).front()).transferSyntax;
}

struct Conversion
{
  const char * name;
  const char * program;
  const char * options;
  const char * syntax;
};
} // namespace

TEST(DicomTransferSyntax, EveryLosslessSyntaxRegistersAsTheUncompressedSeries)
{
  ASSERT_TRUE(Reference().result.Succeeded()) << Reference().result.message;
  ASSERT_EQ(Reference().slices, Slices);
  const Conversion conversions[] = {
    { "gdcm-jpeg", "gdcmconv", "--jpeg", "1.2.840.10008.1.2.4.70" },
    { "gdcm-jpegls", "gdcmconv", "--jpegls", "1.2.840.10008.1.2.4.80" },
    { "gdcm-j2k", "gdcmconv", "--j2k", "1.2.840.10008.1.2.4.90" },
    { "gdcm-rle", "gdcmconv", "--rle", "1.2.840.10008.1.2.5" },
    { "gdcm-raw", "gdcmconv", "--raw --explicit", "1.2.840.10008.1.2.1" },
    { "gdcm-deflated", "gdcmconv", "--deflated", "1.2.840.10008.1.2.1.99" },
    { "dcmtk-jpeg-sv1", "dcmcjpeg", "+e1", "1.2.840.10008.1.2.4.70" },
    { "dcmtk-jpeg-14", "dcmcjpeg", "+el", "1.2.840.10008.1.2.4.57" },
    { "dcmtk-jpegls", "dcmcjpls", "", "1.2.840.10008.1.2.4.80" },
    { "dcmtk-rle", "dcmcrle", "", "1.2.840.10008.1.2.5" },
    { "dcmtk-big-endian", "dcmconv", "+tb", "1.2.840.10008.1.2.2" },
    { "dcmtk-deflated", "dcmconv", "+td", "1.2.840.10008.1.2.1.99" },
  };
  for (const Conversion & c : conversions)
  {
    SCOPED_TRACE(c.name);
    const std::string dir = Converted(c.name, c.program, c.options);
    ASSERT_EQ(FirstTransferSyntax(dir), c.syntax);
    const Registered r = Register(dir);
    ASSERT_TRUE(r.result.Succeeded()) << r.result.message << "\n" << Joined(r.warnings);
    EXPECT_EQ(r.slices, Slices) << Joined(r.warnings);
    EXPECT_EQ(Joined(r.warnings).find("lossy"), std::string::npos) << Joined(r.warnings);
    EXPECT_LT((r.imageFromRobot.R - Reference().imageFromRobot.R).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((r.imageFromRobot.b - Reference().imageFromRobot.b).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(DicomTransferSyntax, ALossySeriesRegistersWithinThePredictedTREAndIsWarned)
{
  ASSERT_TRUE(Reference().result.Succeeded()) << Reference().result.message;
  const Conversion conversions[] = {
    { "dcmtk-jpeg-baseline", "dcmcjpeg", "+eb", "1.2.840.10008.1.2.4.50" },
    { "dcmtk-jpeg-extended", "dcmcjpeg", "+ee", "1.2.840.10008.1.2.4.51" },
    { "gdcm-jpegls-near-lossless", "gdcmconv", "--jpegls --lossy -e 2", "1.2.840.10008.1.2.4.81" },
    { "gdcm-j2k-lossy", "gdcmconv", "--j2k --lossy -r 10", "1.2.840.10008.1.2.4.91" },
  };
  for (const Conversion & c : conversions)
  {
    SCOPED_TRACE(c.name);
    const std::string dir = Converted(c.name, c.program, c.options);
    ASSERT_EQ(FirstTransferSyntax(dir), c.syntax);
    const std::string name = itk::FindDicomTransferSyntax(c.syntax)->name;
    const Registered  r = Register(dir);
    ASSERT_TRUE(r.result.Succeeded()) << r.result.message << "\n" << Joined(r.warnings);
    EXPECT_EQ(r.slices, Slices) << Joined(r.warnings);
    EXPECT_NE(Joined(r.warnings).find("lossy compression: " + name + " (" + std::to_string(Slices) + " of "),
              std::string::npos)
      << Joined(r.warnings);
    ASSERT_EQ(r.result.predictedTRE.size(), Targets.size());
    const double predicted = *std::max_element(r.result.predictedTRE.begin(), r.result.predictedTRE.end());
    EXPECT_LT(LargestTargetShift(r.imageFromRobot, Reference().imageFromRobot), predicted);
  }
  // Pixels a lossy compression went through before, now uncompressed: (0028,2110) says so.
  const std::string dir = itk::testing::CopyOf(Phantom(), "transfer-syntax-lossy-flag");
  for (const std::string & file : itk::testing::FilesIn(dir))
  {
    itk::testing::EditDicom(file, [](gdcm::DataSet & ds) {
      itk::testing::SetText(ds, 0x0028, 0x2110, "01", gdcm::VR::CS);
      itk::testing::SetText(ds, 0x0028, 0x2114, "ISO_10918_1", gdcm::VR::CS);
    });
  }
  const Registered r = Register(dir);
  EXPECT_NE(Joined(r.warnings).find("lossy compression: Lossy Image Compression (0028,2110) 01 (ISO_10918_1)"),
            std::string::npos)
    << Joined(r.warnings);
  fs::remove_all(dir);
}

namespace
{
std::string
LittleEndian32(std::uint32_t v)
{
  return std::string{ char(v & 0xFF), char((v >> 8) & 0xFF), char((v >> 16) & 0xFF), char(v >> 24) };
}

itk::DicomFileStructure
Structure(const std::string & bytes)
{
  return itk::WalkDicomFile(reinterpret_cast<const unsigned char *>(bytes.data()), bytes.size(), bytes.size());
}

// The file's one compressed frame (every fragment after the offset table).
std::string
FrameOf(const std::string & path)
{
  const std::string             bytes = itk::testing::ReadBytes(path);
  const itk::DicomFileStructure s = Structure(bytes);
  EXPECT_TRUE(s.WellFormed() && s.fragments.size() >= 2) << path << ": " << s.fault;
  std::string frame;
  for (std::size_t i = 1; i < s.fragments.size(); ++i)
  {
    frame += bytes.substr(s.fragments[i].first, s.fragments[i].second);
  }
  return frame;
}

// The file with its fragments after the offset table replaced by one fragment of `frame`, whose
// item declares `frame`'s length plus `lengthError`.
void
ReplaceFrame(const std::string & path, std::string frame, int lengthError = 0)
{
  const std::string             bytes = itk::testing::ReadBytes(path);
  const itk::DicomFileStructure s = Structure(bytes);
  ASSERT_TRUE(s.WellFormed() && s.fragments.size() >= 2) << path << ": " << s.fault;
  if (frame.size() % 2)
  {
    frame += '\0';
  }
  const std::uint64_t first = s.fragments[1].first - 8, end = s.fragments.back().first + s.fragments.back().second;
  const std::string   item =
    std::string("\xFE\xFF\x00\xE0", 4) + LittleEndian32(std::uint32_t(frame.size() + lengthError));
  itk::testing::WriteBytes(path, bytes.substr(0, first) + item + frame + bytes.substr(end));
}

// Where the entropy-coded data begin: after the first SOS segment (JPEG, JPEG-LS) or SOD (J2K).
std::size_t
EntropyStart(const std::string & frame)
{
  for (const char * marker : { "\xFF\xDA", "\xFF\x93" })
  {
    const std::size_t at = frame.find(marker, 2, 2);
    if (at != std::string::npos)
    {
      const std::size_t length =
        marker[1] == '\xDA' ? (std::uint8_t(frame[at + 2]) << 8 | std::uint8_t(frame[at + 3])) : 0;
      return at + 2 + length;
    }
  }
  return std::string::npos;
}

std::string
Named(const std::vector<std::string> & warnings, const std::string & file)
{
  for (const std::string & w : warnings)
  {
    if (w.find(file) != std::string::npos && w.find("left out") != std::string::npos)
    {
      return w;
    }
  }
  return "";
}
} // namespace

// Heavily lossy JPEG 2000 at falling quality: the blobs shift, the tubes break up, then vanish
// and the compression's ringing leaves blobs of its own. At every quality the tool registers
// near the truth or refuses; a pose off the truth must not pass the verdict.
TEST(DicomTransferSyntax, AHeavilyLossySeriesRegistersNearTheTruthOrIsRefused)
{
  const std::string root = TempPath("transfer-syntax-" + std::to_string(::getpid()) + "/heavy");
  fs::remove_all(root);
  fs::create_directories(root);
  auto generator = itk::CurveFiducialPhantomGenerator::New();
  generator->SetPattern(cfr::FiducialPattern::Paper());
  cfr::RigidTransform truth; // image_from_device, which image_from_robot is without a calibration
  truth.R = (Eigen::AngleAxisd(20.05 * M_PI / 180, cfr::Vector3::UnitZ()) *
             Eigen::AngleAxisd(9.74 * M_PI / 180, cfr::Vector3::UnitX()))
              .toRotationMatrix();
  truth.b = cfr::Vector3(3.0, -2.0, 16.0);
  generator->SetImageFromDevice(truth);
  generator->SetModality(itk::CurveFiducialPhantomGenerator::Modality::CT);
  generator->SetSize({ { 96, 96, 24 } });
  generator->SetSpacing(cfr::Vector3(1.0, 1.0, 2.0));
  generator->SetSeed(7);
  itk::WriteDicomSeries(generator->Generate(), root + "/raw", {});
  const std::string tool = Tool("gdcmconv");
  int               registered = 0, refused = 0;
  for (const int quality : { 70, 60, 55, 52, 50, 45 })
  {
    SCOPED_TRACE("gdcmconv --j2k --lossy -q " + std::to_string(quality));
    const std::string dir = root + "/q" + std::to_string(quality);
    fs::create_directories(dir);
    for (const std::string & file : itk::testing::FilesIn(root + "/raw"))
    {
      const std::string command = tool + " --j2k --lossy -q " + std::to_string(quality) + " '" + file + "' '" + dir +
                                  "/" + fs::path(file).filename().string() + "' > /dev/null 2>&1";
      ASSERT_EQ(std::system(command.c_str()), 0) << command;
    }
    auto registration = Registration::New();
    registration->SetFileName(dir);
    registration->SetPattern(cfr::FiducialPattern::Paper());
    cfr::SolverOptions options;
    options.targets = Targets;
    registration->SetSolverOptions(options);
    try
    {
      registration->Update();
    }
    catch (const itk::ExceptionObject & e)
    {
      // A refusal: does not fit (the tool's exit 5), no frame or no fiducial candidates (exit 4).
      const std::string message = e.GetDescription();
      ++refused;
      EXPECT_TRUE(message.find("(does-not-fit)") != std::string::npos ||
                  message.find("(no-frame)") != std::string::npos ||
                  message.find("no fiducial candidates") != std::string::npos)
        << message;
      continue;
    }
    const cfr::PoseResult & result = registration->GetResult();
    if (!result.Succeeded())
    {
      ++refused; // refused without an exception: a status other than converged, which the tool does not exit 0 on
      EXPECT_FALSE(result.message.empty());
      continue;
    }
    ++registered;
    ASSERT_EQ(result.predictedTRE.size(), Targets.size());
    // The predicted TRE is an RMS figure: a right pose is within three of it, a wrong one tens of mm off.
    const double predicted = *std::max_element(result.predictedTRE.begin(), result.predictedTRE.end());
    const double off = LargestTargetShift(registration->GetImageFromRobot(), truth);
    EXPECT_LT(off, 3 * predicted) << "converged " << off << " mm off the truth, predicted TRE " << predicted << " mm";
    if (std::getenv("CFR_TEST_VERBOSE"))
    {
      std::cout << "-q " << quality << ": " << off << " mm off, predicted TRE " << predicted << " mm\n";
    }
  }
  // The mild qualities register, the heaviest leave nothing to register.
  EXPECT_GE(registered, 2);
  EXPECT_GE(refused, 2);
  fs::remove_all(root);
}

TEST(DicomTransferSyntax, DamagedCompressedFramesAreLeftOutNamingTheFileAndTheSeriesGoesOn)
{
  ASSERT_TRUE(Reference().result.Succeeded()) << Reference().result.message;
  // A codestream of another frame size: the same phantom at 64 × 64.
  const std::string small = TempPath("transfer-syntax-" + std::to_string(::getpid()) + "/small");
  {
    auto generator = itk::CurveFiducialPhantomGenerator::New();
    generator->SetSize({ { 64, 64, 1 } });
    itk::WriteDicomSeries(generator->Generate(), small, {});
  }
  const Conversion codecs[] = { { "damaged-jpeg", "gdcmconv", "--jpeg", "JPEG" },
                                { "damaged-jpegls", "gdcmconv", "--jpegls", "JPEG-LS" },
                                { "damaged-j2k", "gdcmconv", "--j2k", "JPEG 2000" },
                                { "damaged-jpeg-baseline", "dcmcjpeg", "+eb", "JPEG" } };
  for (const Conversion & c : codecs)
  {
    SCOPED_TRACE(c.name);
    const std::string              dir = Converted(c.name, c.program, c.options);
    const std::vector<std::string> files = itk::testing::FilesIn(dir);
    const std::string              frame = FrameOf(files[2]);
    const std::string              smallFile = dir + "/small.dcm";
    ASSERT_EQ(std::system((Tool(c.program) + " " + c.options + " '" + itk::testing::FilesIn(small).front() + "' '" +
                           smallFile + "' > /dev/null 2>&1")
                            .c_str()),
              0);
    const std::string smallFrame = FrameOf(smallFile);
    fs::remove(smallFile);
    std::mt19937 random(5);
    std::string  garbage(frame.size(), '\0');
    for (char & g : garbage)
    {
      g = char(random());
    }
    std::string       scrambled = frame; // valid markers, the entropy-coded data replaced by noise
    const std::size_t end = frame.rfind(std::string("\xFF\xD9", 2));
    for (std::size_t i = EntropyStart(frame); i < end; ++i)
    {
      scrambled[i] = char(random() & 0x7F);
    }
    // Each damage and what the warning must say of it.
    const std::vector<std::pair<std::string, std::string>> expected = {
      { files[2], "truncated?" }, { files[4], "" }, { files[6], "the header 96 × 96" }, { files[8], "" }
    };
    ReplaceFrame(files[2], frame.substr(0, frame.size() / 2));
    ReplaceFrame(files[4], frame, 2);
    ReplaceFrame(files[6], smallFrame);
    ReplaceFrame(files[8], garbage);
    ReplaceFrame(files[10], scrambled); // GDCM may decode noise: then it is read, and this process lives
    const Registered r = Register(dir);
    if (std::getenv("CFR_TEST_VERBOSE"))
    {
      std::cout << Joined(r.warnings);
    }
    ASSERT_TRUE(r.result.Succeeded()) << r.result.message << "\n" << Joined(r.warnings);
    for (const auto & [file, what] : expected)
    {
      const std::string warning = Named(r.warnings, file);
      EXPECT_NE(warning, "") << file << " is not left out:\n" << Joined(r.warnings);
      EXPECT_NE(warning.find(what), std::string::npos) << warning;
    }
    EXPECT_NE(Named(r.warnings, files[8]).find(std::string(c.syntax) == "JPEG 2000" ? "SOC" : "SOI"), std::string::npos)
      << Joined(r.warnings);
    EXPECT_LE(r.slices, Slices - expected.size());
    EXPECT_GE(r.slices, Slices - expected.size() - 1);
  }
}

TEST(DicomTransferSyntax, ADeflatedDataSetThatDoesNotInflateIsLeftOut)
{
  const std::string              dir = Converted("damaged-deflated", "dcmconv", "+td");
  const std::vector<std::string> files = itk::testing::FilesIn(dir);
  std::string                    bytes = itk::testing::ReadBytes(files[3]);
  const itk::DicomFileStructure  good = Structure(bytes);
  ASSERT_TRUE(good.WellFormed()) << good.fault;
  EXPECT_TRUE(good.deflated);
  itk::testing::WriteBytes(files[3], bytes.substr(0, bytes.size() - bytes.size() / 3)); // the stream cut short
  itk::testing::WriteBytes(files[5], bytes.substr(0, bytes.size() - 200) + std::string(200, '\x55'));
  const itk::DicomSliceHeader cut = itk::ReadDicomSliceHeader(files[3]);
  EXPECT_NE(cut.FirstFault().find("the deflated data set does not inflate"), std::string::npos) << cut.FirstFault();
  const itk::DicomSliceHeader damaged = itk::ReadDicomSliceHeader(files[5]);
  EXPECT_FALSE(damaged.Usable());
  const Registered r = Register(dir);
  ASSERT_TRUE(r.result.Succeeded()) << r.result.message;
  EXPECT_EQ(r.slices, Slices - 2) << Joined(r.warnings);
}

TEST(DicomTransferSyntax, ASyntaxGdcmDoesNotDecodeIsLeftOutWithTheAdviceToConvert)
{
  // A file meta group naming JPEG XL (PS3.5, 2024), which GDCM 3.0.21 does not decode, then one element.
  const std::string uid("1.2.840.10008.1.2.4.110\0", 24);
  const std::string bytes = std::string(128, '\0') + "DICM" + std::string("\x02\x00\x10\x00UI\x18\x00", 8) + uid +
                            std::string("\x08\x00\x60\x00\x02\x00\x00\x00", 8) + "CT";
  const itk::DicomFileStructure s = Structure(bytes);
  EXPECT_TRUE(s.unsupported);
  EXPECT_NE(s.fault.find("dcmconv +te"), std::string::npos) << s.fault;
  const std::string file = TempPath("transfer-syntax-jpeg-xl-" + std::to_string(::getpid()) + ".dcm");
  itk::testing::WriteBytes(file, bytes);
  const itk::DicomSliceHeader h = itk::ReadDicomSliceHeader(file);
  EXPECT_TRUE(h.LeftOut());
  EXPECT_NE(h.FirstFault().find("1.2.840.10008.1.2.4.110 is not one GDCM"), std::string::npos) << h.FirstFault();
  fs::remove(file);
  EXPECT_EQ(itk::FindDicomTransferSyntax("1.2.840.10008.1.2.4.110"), nullptr);
  ASSERT_NE(itk::FindDicomTransferSyntax("1.2.840.10008.1.2.2"), nullptr);
  EXPECT_TRUE(itk::FindDicomTransferSyntax("1.2.840.10008.1.2.2")->bigEndian);
  EXPECT_TRUE(itk::FindDicomTransferSyntax("1.2.840.10008.1.2.4.81")->lossy);
  EXPECT_FALSE(itk::FindDicomTransferSyntax("1.2.840.10008.1.2.4.80")->lossy);
}

TEST(DicomTransferSyntax, ACompressedSliceGdcmAbortsOnDiesInTheProbesChildNotHere)
{
  // A Recognition Code (0008,0010) that names no ACR-NEMA version makes GDCM's image reader
  // assert; in a JPEG file the child reads it whole, pixels and all, and dies there.
  const std::string dir = Converted("abort-jpeg", "gdcmconv", "--jpeg");
  const std::string file = itk::testing::FilesIn(dir).front();
  itk::testing::EditDicom(
    file, [](gdcm::DataSet & ds) { itk::testing::SetText(ds, 0x0008, 0x0010, "NOT-ACR", gdcm::VR::SH); });
  const itk::DicomSliceHeader h = itk::ReadDicomSliceHeader(file);
  EXPECT_TRUE(h.LeftOut());
  EXPECT_NE(h.FirstFault().find("GDCM dies decoding its pixel data (signal 6"), std::string::npos) << h.FirstFault();
  const itk::DicomSliceHeader next = itk::ReadDicomSliceHeader(itk::testing::FilesIn(dir)[1]);
  EXPECT_TRUE(next.Usable()) << next.FirstFault(); // a new child serves the next file
}

TEST(DicomTransferSyntax, TheMarkerCheckNamesWhatIsWrongWithACodestream)
{
  using Codec = itk::DicomTransferSyntax::Codec;
  const auto fault = [](Codec codec, const std::string & frame) {
    return itk::CompressedFrameFault(
      codec, reinterpret_cast<const unsigned char *>(frame.data()), frame.size(), { 96, 96, 16 });
  };
  const std::string jpeg = FrameOf(itk::testing::FilesIn(Converted("markers-jpeg", "gdcmconv", "--jpeg"))[0]);
  const std::string j2k = FrameOf(itk::testing::FilesIn(Converted("markers-j2k", "gdcmconv", "--j2k"))[0]);
  EXPECT_EQ(fault(Codec::Jpeg, jpeg), "");
  EXPECT_EQ(fault(Codec::Jpeg2000, j2k), "");
  EXPECT_NE(fault(Codec::JpegLs, jpeg).find("is not of the transfer syntax's JPEG-LS"), std::string::npos);
  std::string       colour = jpeg; // three components in the frame header
  const std::size_t sof = colour.find(std::string("\xFF\xC3", 2));
  ASSERT_NE(sof, std::string::npos);
  colour[sof + 9] = 3;
  EXPECT_NE(fault(Codec::Jpeg, colour).find("declares 3 components"), std::string::npos) << fault(Codec::Jpeg, colour);
  std::string deep = jpeg; // a precision beyond Bits Allocated
  deep[sof + 4] = 17;
  EXPECT_NE(fault(Codec::Jpeg, deep).find("precision of 17 bits"), std::string::npos) << fault(Codec::Jpeg, deep);
  std::string cut = jpeg; // a marker segment longer than the frame
  cut[sof + 2] = '\x7F';
  EXPECT_NE(fault(Codec::Jpeg, cut).find("runs past the codestream's end"), std::string::npos)
    << fault(Codec::Jpeg, cut);
  std::string       tile = j2k; // a tile-part length past the EOC
  const std::size_t sot = tile.find(std::string("\xFF\x90\x00\x0A", 4));
  ASSERT_NE(sot, std::string::npos);
  tile[sot + 6] = '\x7F';
  EXPECT_NE(fault(Codec::Jpeg2000, tile).find("tile-part at byte"), std::string::npos) << fault(Codec::Jpeg2000, tile);
  EXPECT_NE(fault(Codec::Jpeg2000, "\xFF\x4F\xFF\x51"), "");
  EXPECT_NE(fault(Codec::Jpeg, std::string("\xFF\xD8\xFF\xD9", 4)).find("has no scan (SOS)"), std::string::npos)
    << fault(Codec::Jpeg, std::string("\xFF\xD8\xFF\xD9", 4));
}
