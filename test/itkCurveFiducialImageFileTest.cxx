/*=========================================================================
 *  CurveFiducialRegistration — tests of image files: DICOM round trips (oblique, reversed
 *  file order, several series, one file), volume files, clear errors.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialPhantomGenerator.h"
#include "itkSlicePlane.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace fs = std::filesystem;

namespace
{
using ImageType = itk::CurveFiducialImageType;

/** A small oblique CT phantom: a few slices of the paper's frame in tissue. */
ImageType::Pointer
SmallPhantom(const cfr::Matrix3 & direction, unsigned slices, itk::CurveFiducialPhantomGenerator::Modality modality)
{
  auto phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetModality(modality);
  phantom->SetSize({ 96, 80, slices });
  phantom->SetSpacing(cfr::Vector3(0.8, 0.7, 2.5));
  phantom->SetDirection(direction);
  phantom->SetTissue(true);
  phantom->SetSupersampling(2);
  return phantom->Generate();
}

cfr::Matrix3
Oblique()
{
  return (Eigen::AngleAxisd(0.4, cfr::Vector3(1, 2, 0.5).normalized())).toRotationMatrix();
}

void
ExpectSameGeometry(const ImageType * a, const ImageType * b, double tolerance)
{
  ASSERT_EQ(a->GetLargestPossibleRegion().GetSize(), b->GetLargestPossibleRegion().GetSize());
  for (unsigned i = 0; i < 3; ++i)
  {
    EXPECT_NEAR(a->GetOrigin()[i], b->GetOrigin()[i], tolerance) << "origin " << i;
    EXPECT_NEAR(a->GetSpacing()[i], b->GetSpacing()[i], tolerance) << "spacing " << i;
    for (unsigned j = 0; j < 3; ++j)
    {
      EXPECT_NEAR(a->GetDirection()[i][j], b->GetDirection()[i][j], tolerance) << "direction " << i << "," << j;
    }
  }
}

/** The largest difference of intensities. */
double
MaxDifference(const ImageType * a, const ImageType * b)
{
  const std::size_t n = a->GetLargestPossibleRegion().GetNumberOfPixels();
  double            m = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    m = std::max(m, double(std::abs(a->GetBufferPointer()[i] - b->GetBufferPointer()[i])));
  }
  return m;
}

std::string
FreshDirectory(const std::string & name)
{
  const std::string dir = itk::testing::TempPath(name);
  fs::remove_all(dir);
  return dir;
}
} // namespace

TEST(CurveFiducialImageFile, ObliqueCTSeriesReadsBackWithItsGeometryAndHounsfieldUnits)
{
  ImageType::Pointer image = SmallPhantom(Oblique(), 6, itk::CurveFiducialPhantomGenerator::Modality::CT);
  const std::string  dir = FreshDirectory("dicom-oblique");
  itk::WriteDicomSeries(image, dir, {});
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 6);
  ImageType::Pointer back = itk::ReadCurveFiducialImage(dir);
  ExpectSameGeometry(image, back, 1e-4);
  EXPECT_LE(MaxDifference(image, back), 0.5 + 1e-3) << "HU stored with intercept −1024 must read back as HU";
  // The files store HU + 1024 (intercept −1024): equal values mean the rescale was applied.
  std::string intercept;
  ASSERT_TRUE(itk::ExposeMetaData<std::string>(back->GetMetaDataDictionary(), "0028|1052", intercept));
  EXPECT_EQ(std::stod(intercept), -1024.0);
}

TEST(CurveFiducialImageFile, ReversedFileOrderIsSortedByPosition)
{
  ImageType::Pointer     image = SmallPhantom(Oblique(), 5, itk::CurveFiducialPhantomGenerator::Modality::MR);
  const std::string      dir = FreshDirectory("dicom-reversed");
  itk::DicomWriteOptions options;
  options.modality = "MR";
  options.reverseFileOrder = true;
  itk::WriteDicomSeries(image, dir, options);
  ImageType::Pointer back = itk::ReadCurveFiducialImage(dir);
  ExpectSameGeometry(image, back, 1e-4);
  EXPECT_LE(MaxDifference(image, back), 0.5 + 1e-3);
}

TEST(CurveFiducialImageFile, SeveralSeriesInOneDirectoryAreServedByUID)
{
  ImageType::Pointer ct = SmallPhantom(cfr::Matrix3::Identity(), 4, itk::CurveFiducialPhantomGenerator::Modality::CT);
  ImageType::Pointer mr = SmallPhantom(Oblique(), 3, itk::CurveFiducialPhantomGenerator::Modality::MR);
  // In a directory of its own: the check for staging left behind looks at dir's parent, where
  // no other test (ctest runs them in parallel) writes.
  const std::string parent = FreshDirectory("several-series");
  fs::create_directories(parent);
  const std::string      dir = parent + "/dicom";
  itk::DicomWriteOptions a;
  a.seriesInstanceUID = "1.2.826.0.1.3680043.2.1125.1.1";
  a.seriesDescription = "first CT";
  a.seriesNumber = 1;
  itk::WriteDicomSeries(ct, dir, a);
  itk::DicomWriteOptions b;
  b.modality = "MR";
  b.seriesInstanceUID = "1.2.826.0.1.3680043.2.1125.1.2";
  b.seriesDescription = "second MR";
  b.seriesNumber = 2;
  itk::WriteDicomSeries(mr, dir, b); // into the existing directory
  EXPECT_THROW(itk::WriteDicomSeries(mr, dir, b), itk::ExceptionObject) << "must not overwrite files";
  // Neither the written series nor the refused one left its staging directory beside dir.
  for (const auto & entry : fs::directory_iterator(fs::path(dir).parent_path()))
  {
    EXPECT_NE(entry.path().filename().string().rfind(".cfr-tmp-", 0), 0u) << "staging left behind: " << entry.path();
  }

  const auto series = itk::ListDicomSeries(dir);
  ASSERT_EQ(series.size(), 2u);
  for (const auto & s : series)
  {
    if (s.uid == a.seriesInstanceUID)
    {
      EXPECT_EQ(s.numberOfFiles, 4u);
      EXPECT_EQ(s.description, "first CT");
      EXPECT_EQ(s.modality, "CT");
    }
    else
    {
      EXPECT_EQ(s.uid, b.seriesInstanceUID);
      EXPECT_EQ(s.numberOfFiles, 3u);
      EXPECT_EQ(s.modality, "MR");
    }
  }
  try
  {
    itk::ReadCurveFiducialImage(dir);
    FAIL() << "several series and no UID must throw";
  }
  catch (const itk::ExceptionObject & e)
  {
    const std::string message = e.GetDescription();
    EXPECT_NE(message.find(a.seriesInstanceUID), std::string::npos) << message;
    EXPECT_NE(message.find(b.seriesInstanceUID), std::string::npos) << message;
    EXPECT_NE(message.find("second MR"), std::string::npos) << message;
  }
  EXPECT_THROW(itk::ReadCurveFiducialImage(dir, "1.2.3.4"), itk::ExceptionObject);
  ImageType::Pointer backMR = itk::ReadCurveFiducialImage(dir, b.seriesInstanceUID);
  ExpectSameGeometry(mr, backMR, 1e-4);
  ImageType::Pointer backCT = itk::ReadCurveFiducialImage(dir, a.seriesInstanceUID);
  ExpectSameGeometry(ct, backCT, 1e-4);
  EXPECT_LE(MaxDifference(ct, backCT), 0.5 + 1e-3);
}

TEST(CurveFiducialImageFile, OneFileSeriesKeepsItsPlaneAndThickness)
{
  ImageType::Pointer     image = SmallPhantom(Oblique(), 1, itk::CurveFiducialPhantomGenerator::Modality::MR);
  const std::string      dir = FreshDirectory("dicom-one");
  itk::DicomWriteOptions options;
  options.modality = "MR";
  options.sliceThickness = 3.5;
  itk::WriteDicomSeries(image, dir, options);
  const std::string file = fs::directory_iterator(dir)->path().string();
  for (const std::string & path : { file, dir })
  {
    ImageType::Pointer back = itk::ReadCurveFiducialImage(path);
    ASSERT_EQ(back->GetLargestPossibleRegion().GetSize()[2], 1u) << path;
    const cfr::ImagePlane p = itk::SlicePlane(image.GetPointer(), 0);
    const cfr::ImagePlane q = itk::SlicePlane(back.GetPointer(), 0);
    EXPECT_LT((p.origin - q.origin).norm(), 1e-4) << path;
    EXPECT_LT((p.u - q.u).norm(), 1e-5) << path;
    EXPECT_LT((p.v - q.v).norm(), 1e-5) << path;
    EXPECT_LE(MaxDifference(image, back), 0.5 + 1e-3) << path;
    std::string thickness;
    ASSERT_TRUE(itk::ExposeMetaData<std::string>(back->GetMetaDataDictionary(), "0018|0050", thickness)) << path;
    EXPECT_NEAR(std::stod(thickness), 3.5, 1e-6);
  }
}

TEST(CurveFiducialImageFile, VolumeFilesKeepTheirGeometry)
{
  ImageType::Pointer image = SmallPhantom(Oblique(), 3, itk::CurveFiducialPhantomGenerator::Modality::CT);
  // A directory of its own, so that the check for temporaries sees only this test's writes.
  const std::string dir = FreshDirectory("volume-files");
  fs::create_directories(dir);
  for (const std::string name : { "volume.nrrd", "volume.nii.gz", "volume.mha" })
  {
    const std::string path = dir + "/" + name;
    itk::WriteCurveFiducialImage(image, path);
    ImageType::Pointer back = itk::ReadCurveFiducialImage(path);
    ExpectSameGeometry(image, back, name == std::string("volume.nii.gz") ? 1e-4 : 1e-9);
    EXPECT_EQ(MaxDifference(image, back), 0.0) << name;
  }
  for (const auto & entry : fs::directory_iterator(dir))
  {
    EXPECT_NE(entry.path().filename().string().rfind(".cfr-tmp-", 0), 0u) << "temporary left behind: " << entry.path();
  }
}

TEST(CurveFiducialImageFile, ReadsTheRealZFrameNrrdWithItsGeometry)
{
  const std::string path = std::string(CFR_SHARED_DIR) + "/data/zframe/CoverTemplateMasked.nrrd";
  if (!fs::exists(path))
  {
    GTEST_SKIP() << "no " << path;
  }
  ImageType::Pointer image = itk::ReadCurveFiducialImage(path);
  EXPECT_EQ(image->GetLargestPossibleRegion().GetSize()[0], 256u);
  EXPECT_EQ(image->GetLargestPossibleRegion().GetSize()[2], 20u);
  EXPECT_NEAR(image->GetSpacing()[0], 0.703125, 1e-5); // the file holds float precision
  EXPECT_NEAR(image->GetSpacing()[2], 2.4, 1e-5);
  EXPECT_NEAR(image->GetOrigin()[0], -82.154, 1e-3);
  EXPECT_NEAR(image->GetOrigin()[1], -107.772, 1e-3);
  EXPECT_NEAR(image->GetOrigin()[2], -122.735, 1e-3);
}

TEST(CurveFiducialImageFile, ClearErrorsForMissingOrEmptyInputs)
{
  EXPECT_THROW(itk::ReadCurveFiducialImage(itk::testing::TempPath("no-such-file.nrrd")), itk::ExceptionObject);
  const std::string empty = FreshDirectory("empty-dir");
  fs::create_directories(empty);
  try
  {
    itk::ReadCurveFiducialImage(empty);
    FAIL();
  }
  catch (const itk::ExceptionObject & e)
  {
    EXPECT_NE(std::string(e.GetDescription()).find("no DICOM series"), std::string::npos);
  }
}
