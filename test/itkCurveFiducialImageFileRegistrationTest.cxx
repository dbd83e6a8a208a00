/*=========================================================================
 *  CurveFiducialRegistration — tests of CurveFiducialImageFileRegistration: a DICOM series
 *  registered slice by slice as the stored read registers it, the kept volume, a volume file,
 *  the typed exceptions, and the one decision of what an input is.
 *=========================================================================*/
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialImageFileRegistration.h"
#include "itkCurveFiducialImageRegistrationFilter.h"
#include "itkCurveFiducialInputKind.h"
#include "itkCurveFiducialPixelTypes.h"
#include "itkCurveFiducialTestUtilities.h"
#include "itkDicomSeriesChoiceNeeded.h"
#include "itkDicomTestUtilities.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

namespace
{
namespace fs = std::filesystem;
using itk::testing::TempPath;
using Registration = itk::CurveFiducialImageFileRegistration;

/** A CT phantom of the paper's frame at a tilted pose, as a DICOM series and as a NRRD volume,
 * written once per test process. */
struct PhantomFiles
{
  std::string         dicom, volume;
  cfr::RigidTransform imageFromDevice;
};

const PhantomFiles &
Phantom()
{
  static const PhantomFiles files = [] {
    PhantomFiles      f;
    const std::string dir = TempPath("file-registration-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    f.imageFromDevice.R =
      (Eigen::AngleAxisd(0.6, cfr::Vector3::UnitZ()) * Eigen::AngleAxisd(0.2, cfr::Vector3::UnitX()))
        .toRotationMatrix();
    f.imageFromDevice.b = cfr::Vector3(12.0, -8.0, 40.0);
    auto generator = itk::CurveFiducialPhantomGenerator::New();
    generator->SetPattern(cfr::FiducialPattern::Paper());
    generator->SetImageFromDevice(f.imageFromDevice);
    generator->SetModality(itk::CurveFiducialPhantomGenerator::Modality::CT);
    generator->SetSize({ { 112, 112, 48 } });
    generator->SetSpacing(cfr::Vector3(0.7, 0.7, 1.5));
    generator->SetSeed(2026);
    const itk::CurveFiducialImageType::Pointer image = generator->Generate();
    f.dicom = dir + "/dicom";
    itk::WriteDicomSeries(image, f.dicom, {});
    f.volume = dir + "/phantom.nrrd";
    itk::WriteCurveFiducialImage(image, f.volume);
    std::atexit([] { fs::remove_all(TempPath("file-registration-" + std::to_string(::getpid()))); });
    return f;
  }();
  return files;
}

Registration::Pointer
MakeRegistration(const std::string & path)
{
  auto registration = Registration::New();
  registration->SetFileName(path);
  registration->SetPattern(cfr::FiducialPattern::Paper());
  return registration;
}

/** The stored read registered whole: the image in its stored type, the composite filter on it. */
struct StoredRegistration
{
  itk::ImageBase<3>::Pointer image;
  cfr::PoseResult            result;
  std::size_t                candidates = 0;
};

StoredRegistration
RegisterStoredRead(const std::string & path)
{
  StoredRegistration stored;
  stored.image = itk::ReadCurveFiducialImageInStoredType(path);
  itk::VisitCurveFiducialImage(stored.image, [&](const auto * image) {
    using ImageType = std::remove_cv_t<std::remove_pointer_t<decltype(image)>>;
    auto filter = itk::CurveFiducialImageRegistrationFilter<ImageType>::New();
    filter->SetInput(image);
    filter->SetPattern(cfr::FiducialPattern::Paper());
    filter->Update();
    stored.result = filter->GetResult();
    stored.candidates = filter->GetCandidates()->GetNumberOfCandidates();
  });
  return stored;
}

bool
SameBits(const cfr::RigidTransform & a, const cfr::RigidTransform & b)
{
  return std::memcmp(a.R.data(), b.R.data(), 9 * sizeof(double)) == 0 &&
         std::memcmp(a.b.data(), b.b.data(), 3 * sizeof(double)) == 0;
}

std::size_t
VoxelBytes(const itk::ImageBase<3> * image)
{
  std::size_t bytes = 0;
  itk::VisitCurveFiducialImage(image, [&](const auto * typed) {
    bytes = typed->GetPixelContainer()->Size() * sizeof(*typed->GetBufferPointer());
  });
  return bytes;
}

const void *
Voxels(const itk::ImageBase<3> * image)
{
  const void * voxels = nullptr;
  itk::VisitCurveFiducialImage(image, [&](const auto * typed) { voxels = typed->GetBufferPointer(); });
  return voxels;
}
} // namespace

TEST(CurveFiducialImageFileRegistration, ADicomSeriesStreamedGivesTheStoredReadsPoseBitForBit)
{
  const StoredRegistration stored = RegisterStoredRead(Phantom().dicom);
  ASSERT_TRUE(stored.result.Succeeded()) << stored.result.message;

  Registration::Pointer                                 registration = MakeRegistration(Phantom().dicom);
  std::vector<std::pair<Registration::StageEnum, bool>> started;
  registration->AddObserver(itk::StartEvent(), [&](const itk::EventObject &) {
    started.emplace_back(registration->GetStage(), registration->GetStreaming());
  });
  registration->Update();
  EXPECT_EQ(registration->GetInputKind(), itk::CurveFiducialInputKindEnum::DicomDirectory);
  EXPECT_TRUE(registration->GetStreaming());
  const std::vector<std::pair<Registration::StageEnum, bool>> expected = {
    { Registration::StageEnum::Reading, true }, { Registration::StageEnum::Registering, true }
  };
  EXPECT_EQ(started, expected);
  EXPECT_EQ(registration->GetResult().status, stored.result.status);
  EXPECT_TRUE(SameBits(registration->GetResult().deviceFromImage, stored.result.deviceFromImage));
  EXPECT_EQ(registration->GetResult().rmsResidual, stored.result.rmsResidual);
  EXPECT_EQ(registration->GetCandidates()->GetNumberOfCandidates(), stored.candidates);
  EXPECT_TRUE(SameBits(registration->GetImageFromRobot(), stored.result.deviceFromImage.Inverse()));
  ASSERT_NE(registration->GetTransformOutput(), nullptr);
  EXPECT_NE(registration->GetTransformOutput()->Get(), nullptr);
  // Each candidate slice named by its file; without KeepVolume the grid has no pixels.
  EXPECT_EQ(registration->GetSliceFiles().size(), 48u);
  EXPECT_EQ(registration->GetSliceIds().size(), registration->GetCandidates()->GetSlices().size());
  EXPECT_EQ(registration->GetSliceIndices().size(), registration->GetCandidates()->GetSlices().size());
  ASSERT_NE(registration->GetImage(), nullptr);
  EXPECT_EQ(registration->GetImage()->GetLargestPossibleRegion(), stored.image->GetLargestPossibleRegion());
  EXPECT_EQ(Voxels(registration->GetImage()), nullptr);
}

TEST(CurveFiducialImageFileRegistration, TheKeptVolumeIsTheStoredRead)
{
  const StoredRegistration stored = RegisterStoredRead(Phantom().dicom);
  Registration::Pointer    registration = MakeRegistration(Phantom().dicom);
  registration->KeepVolumeOn();
  registration->Update();
  const itk::ImageBase<3> * kept = registration->GetImage();
  ASSERT_NE(kept, nullptr);
  EXPECT_EQ(typeid(*kept), typeid(*stored.image));
  EXPECT_EQ(kept->GetLargestPossibleRegion(), stored.image->GetLargestPossibleRegion());
  EXPECT_EQ(kept->GetOrigin(), stored.image->GetOrigin());
  EXPECT_EQ(kept->GetSpacing(), stored.image->GetSpacing());
  EXPECT_EQ(kept->GetDirection(), stored.image->GetDirection());
  ASSERT_EQ(VoxelBytes(kept), VoxelBytes(stored.image));
  EXPECT_EQ(std::memcmp(Voxels(kept), Voxels(stored.image), VoxelBytes(kept)), 0);
  EXPECT_TRUE(SameBits(registration->GetResult().deviceFromImage, stored.result.deviceFromImage));
}

TEST(CurveFiducialImageFileRegistration, AVolumeFileIsReadWholeThenRegistered)
{
  const StoredRegistration stored = RegisterStoredRead(Phantom().volume);
  Registration::Pointer    registration = MakeRegistration(Phantom().volume);
  int                      checked = 0;
  registration->SetGridCheck([&](const itk::ImageBase<3> * grid) {
    ++checked;
    EXPECT_NE(Voxels(grid), nullptr) << "a volume file's grid comes with its pixels";
  });
  registration->Update();
  EXPECT_EQ(checked, 1);
  EXPECT_EQ(registration->GetInputKind(), itk::CurveFiducialInputKindEnum::Volume);
  EXPECT_FALSE(registration->GetStreaming());
  EXPECT_TRUE(registration->GetResult().Succeeded());
  EXPECT_TRUE(SameBits(registration->GetResult().deviceFromImage, stored.result.deviceFromImage));
  EXPECT_TRUE(registration->GetSliceFiles().empty());
  EXPECT_TRUE(registration->GetSliceIds().empty());
  ASSERT_NE(registration->GetImage(), nullptr);
  EXPECT_EQ(std::memcmp(Voxels(registration->GetImage()), Voxels(stored.image), VoxelBytes(stored.image)), 0);
}

TEST(CurveFiducialImageFileRegistration, TheGridCheckRefusesBeforeAnySliceIsDecoded)
{
  struct Refused
  {};
  Registration::Pointer registration = MakeRegistration(Phantom().dicom);
  registration->KeepVolumeOn();
  registration->SetGridCheck([](const itk::ImageBase<3> * grid) {
    EXPECT_EQ(grid->GetLargestPossibleRegion().GetSize(2), 48u);
    throw Refused{};
  });
  EXPECT_THROW(registration->Update(), Refused);
  EXPECT_EQ(registration->GetStage(), Registration::StageEnum::Reading);
  EXPECT_EQ(registration->GetCandidates(), nullptr);
}

TEST(CurveFiducialImageFileRegistration, SeveralSeriesWithoutAChoiceThrowDicomSeriesChoiceNeeded)
{
  const std::string dir = TempPath("file-registration-two-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  for (const std::string & from : { itk::testing::PhantomSeries(), Phantom().dicom })
  {
    fs::create_directories(dir);
    for (const auto & entry : fs::directory_iterator(from))
    {
      fs::copy_file(entry.path(),
                    dir + "/" + fs::path(from).parent_path().filename().string() + "-" +
                      entry.path().filename().string());
    }
  }
  Registration::Pointer registration = MakeRegistration(dir);
  try
  {
    registration->Update();
    ADD_FAILURE() << "two series and no UID must throw";
  }
  catch (const itk::DicomSeriesChoiceNeeded & e)
  {
    const std::string message = e.GetDescription();
    EXPECT_NE(message.find("holds 2 DICOM series; choose one by its Series Instance UID:\n"), std::string::npos)
      << message;
    EXPECT_EQ(registration->GetStage(), Registration::StageEnum::Reading);
  }
  EXPECT_THROW(itk::ReadCurveFiducialImageInStoredType(dir), itk::ExceptionObject) << "caught as before";
  // With the UID chosen, the series registers.
  registration->SetSeriesUID(itk::ListDicomSeries(Phantom().dicom).front().uid);
  registration->Update();
  EXPECT_TRUE(registration->GetResult().Succeeded());
  fs::remove_all(dir);
}

TEST(CurveFiducialImageFileRegistration, ARefusedDicomFileThrowsDicomInputRefused)
{
  const std::string dir = TempPath("file-registration-refused-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = dir + "/slice.dcm";
  fs::copy_file(itk::testing::FilesIn(itk::testing::PhantomSeries())[3], file, fs::copy_options::overwrite_existing);
  itk::testing::EditDicom(file, [](gdcm::DataSet & ds) { itk::testing::SetText(ds, 0x0028, 0x0030, "-1\\-1"); });
  Registration::Pointer registration = MakeRegistration(file);
  EXPECT_EQ(itk::CurveFiducialInputKindOf(file), itk::CurveFiducialInputKindEnum::DicomFile);
  try
  {
    registration->Update();
    ADD_FAILURE() << "a negative pixel spacing must be refused";
  }
  catch (const itk::DicomInputRefused & e)
  {
    EXPECT_NE(std::string(e.GetDescription()).find("Pixel Spacing (0028,0030)"), std::string::npos)
      << e.GetDescription();
  }
  fs::remove_all(dir);
}

TEST(CurveFiducialInputKind, OneDecisionOfWhatAnInputIsWithTheReportsNames)
{
  EXPECT_EQ(itk::CurveFiducialInputKindOf(Phantom().dicom), itk::CurveFiducialInputKindEnum::DicomDirectory);
  EXPECT_EQ(itk::CurveFiducialInputKindOf(itk::testing::FilesIn(Phantom().dicom).front()),
            itk::CurveFiducialInputKindEnum::DicomFile);
  EXPECT_EQ(itk::CurveFiducialInputKindOf(Phantom().volume), itk::CurveFiducialInputKindEnum::Volume);
  EXPECT_EQ(itk::CurveFiducialInputKindOf(Phantom().volume + ".missing"), itk::CurveFiducialInputKindEnum::Missing);
  EXPECT_EQ(itk::CurveFiducialInputKindOf(""), itk::CurveFiducialInputKindEnum::Missing);
  EXPECT_EQ(itk::ToString(itk::CurveFiducialInputKindEnum::DicomDirectory), "dicom-directory");
  EXPECT_EQ(itk::ToString(itk::CurveFiducialInputKindEnum::DicomFile), "dicom-file");
  EXPECT_EQ(itk::ToString(itk::CurveFiducialInputKindEnum::Volume), "volume");
  EXPECT_EQ(itk::ToString(itk::CurveFiducialInputKindEnum::Missing), "missing");
  EXPECT_TRUE(itk::IsDicomInput(itk::CurveFiducialInputKindEnum::DicomFile));
  EXPECT_FALSE(itk::IsDicomInput(itk::CurveFiducialInputKindEnum::Volume));
}

TEST(CurveFiducialImageFileRegistration, PrintSelfNamesTheInputAndTheSettings)
{
  Registration::Pointer registration = MakeRegistration("/nowhere");
  std::ostringstream    os;
  registration->Print(os);
  EXPECT_NE(os.str().find("FileName: /nowhere"), std::string::npos) << os.str();
  EXPECT_NE(os.str().find("Pattern: paper"), std::string::npos) << os.str();
  EXPECT_THROW(registration->Update(), itk::ExceptionObject);
}
