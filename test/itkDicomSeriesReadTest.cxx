/*=========================================================================
 *  CurveFiducialRegistration — reading damaged and odd DICOM input end to end: each slice placed
 *  by its own Image Position Patient (a tilted gantry, gaps), the registration exact; what cannot
 *  be read safely refused before any image IO or allocation.
 *=========================================================================*/
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialImageRegistrationFilter.h"
#include "itkCurveFiducialPixelTypes.h"
#include "itkDicomTestUtilities.h"
#include "itkSliceGeometry.h"

#include <gtest/gtest.h>

namespace fs = std::filesystem;
using namespace itk::testing;
using ImageType = itk::CurveFiducialImageType;

namespace
{
const cfr::Vector3 Spacing(0.7, 0.7, 1.5);
const unsigned     Slices = 48;

cfr::RigidTransform
TruePose()
{
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R = Eigen::AngleAxisd(0.5, cfr::Vector3(0.2, -0.3, 1).normalized()).toRotationMatrix();
  imageFromDevice.b = cfr::Vector3(2, -3, 4);
  return imageFromDevice;
}

itk::CurveFiducialPhantomGenerator::Pointer
Phantom()
{
  auto phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetImageFromDevice(TruePose());
  phantom->SetSize({ 112, 112, Slices });
  phantom->SetSpacing(Spacing);
  phantom->SetSeed(5);
  return phantom;
}

/** A CT series of the paper's frame whose slice k starts `shear` × k mm along the row direction
 * further than the grid would put it: a tilted gantry's sheared stack, each slice rendered where
 * its Image Position Patient says. */
std::string
ShearedSeries(const std::string & name, double shear)
{
  const std::string dir = TempPath(name);
  fs::remove_all(dir);
  auto                   reference = Phantom();
  const cfr::Vector3     origin = reference->GetOrigin();
  itk::DicomWriteOptions options;
  options.seriesInstanceUID = "1.2.826.0.1.3680043.2.1143.11.1";
  options.studyInstanceUID = "1.2.826.0.1.3680043.2.1143.11.2";
  options.frameOfReferenceUID = "1.2.826.0.1.3680043.2.1143.11.3";
  for (unsigned k = 0; k < Slices; ++k)
  {
    auto slice = Phantom();
    slice->SetSize({ 112, 112, 1 });
    slice->SetOrigin(origin + k * Spacing.z() * cfr::Vector3::UnitZ() + k * shear * cfr::Vector3::UnitX());
    options.fileNamePrefix = "S" + std::to_string(100 + k);
    itk::WriteDicomSeries(slice->Generate(), dir, options);
  }
  return dir;
}

// The largest displacement between the true and the found pose over the frame's extent.
template <typename TRegistration>
double
LargestError(const TRegistration * registration)
{
  const cfr::RigidTransform truth = TruePose(), found = registration->GetImageFromDevice();
  double                    worst = 0;
  for (double x : { -40.0, 40.0 })
  {
    for (double y : { -40.0, 40.0 })
    {
      for (double z : { 0.0, 75.0 })
      {
        worst = std::max(worst, (truth(cfr::Vector3(x, y, z)) - found(cfr::Vector3(x, y, z))).norm());
      }
    }
  }
  return worst;
}

// Registered as the tool does; a large error when it fails.
double
RegistrationError(const ImageType * image)
{
  auto registration = itk::CurveFiducialImageRegistrationFilter<ImageType>::New();
  registration->SetInput(image);
  registration->SetPattern(cfr::FiducialPattern::Paper());
  try
  {
    registration->Update();
  }
  catch (const itk::ExceptionObject & e)
  {
    std::cout << "no pose: " << e.GetDescription() << "\n";
    return 1e9;
  }
  std::cout << cfr::ToString(registration->GetResult().status) << ": " << registration->GetResult().message << "\n";
  return registration->GetResult().Succeeded() ? LargestError(registration.GetPointer()) : 1e9;
}

std::string
RefusalOf(const std::string & path)
{
  try
  {
    itk::ReadCurveFiducialImage(path);
  }
  catch (const itk::ExceptionObject & e)
  {
    return e.GetDescription();
  }
  return "read";
}

/** Each slice of a series fed, as it is decoded, to a composite filter of the grid's type. */
class StreamedRegistration : public itk::DicomSeriesSliceConsumer
{
public:
  template <typename TPixel>
  using Filter = itk::CurveFiducialImageRegistrationFilter<itk::Image<TPixel, 3>>;

  void
  Begin(itk::ImageBase<3> * grid) override
  {
    itk::VisitCurveFiducialImage(grid, [this](const auto * image) {
      using PixelType = typename std::remove_pointer_t<decltype(image)>::PixelType;
      auto registration = Filter<PixelType>::New();
      registration->SetInput(image);
      registration->SetPattern(cfr::FiducialPattern::Paper());
      registration->BeginSlices();
      this->Set(registration.GetPointer());
    });
  }
  void
  Slice(itk::IndexValueType k, const short * pixels) override
  {
    m_Short->AddSlice(k, pixels);
  }
  void
  Slice(itk::IndexValueType k, const unsigned short * pixels) override
  {
    ADD_FAILURE() << "the phantom is read as short";
    (void)k, (void)pixels;
  }
  void
  Slice(itk::IndexValueType k, const float * pixels) override
  {
    ADD_FAILURE() << "the phantom is read as short";
    (void)k, (void)pixels;
  }
  template <typename TFilter>
  void
  Set(TFilter * f)
  {
    if constexpr (std::is_same<TFilter, Filter<short>>::value)
    {
      m_Short = f;
    }
  }

  typename Filter<short>::Pointer m_Short;
};

/** Two detections that must be the same: every slice's plane, field and candidates, bit for bit. */
void
ExpectSameCandidates(const itk::FiducialCandidateSet & a, const itk::FiducialCandidateSet & b)
{
  ASSERT_EQ(a.GetSlices().size(), b.GetSlices().size());
  std::size_t total = 0;
  for (std::size_t k = 0; k < a.GetSlices().size(); ++k)
  {
    const itk::FiducialCandidateSlice &sa = a.GetSlices()[k], &sb = b.GetSlices()[k];
    EXPECT_EQ(sa.sliceIndex, sb.sliceIndex);
    EXPECT_EQ(sa.plane.origin, sb.plane.origin) << k;
    EXPECT_EQ(sa.plane.u, sb.plane.u) << k;
    EXPECT_EQ(sa.plane.v, sb.plane.v) << k;
    EXPECT_EQ(sa.fieldMin, sb.fieldMin) << k;
    EXPECT_EQ(sa.fieldMax, sb.fieldMax) << k;
    ASSERT_EQ(sa.candidates.size(), sb.candidates.size()) << k;
    for (std::size_t i = 0; i < sa.candidates.size(); ++i)
    {
      const itk::FiducialCandidate &ca = sa.candidates[i], &cb = sb.candidates[i];
      EXPECT_EQ(ca.position, cb.position) << k << " " << i;
      EXPECT_EQ(ca.area, cb.area);
      EXPECT_EQ(ca.meanIntensity, cb.meanIntensity);
      EXPECT_EQ(ca.roundness, cb.roundness);
    }
    total += sa.candidates.size();
  }
  EXPECT_GT(total, 0u) << "the phantom shows its fiducials";
}

bool
AnyContains(const std::vector<std::string> & lines, const std::string & words)
{
  return std::any_of(
    lines.begin(), lines.end(), [&](const std::string & l) { return l.find(words) != std::string::npos; });
}
} // namespace

TEST(DicomSeriesRead, DetectionAsTheSlicesAreDecodedGivesTheVolumesCandidatesAndPose)
{
  // A tilted gantry: each slice's own plane comes with the grid too.
  const std::string dir = ShearedSeries("series-streamed", 0.3);
  using ShortImage = itk::Image<short, 3>;
  const itk::ImageBase<3>::Pointer stored = itk::ReadCurveFiducialImageInStoredType(dir);
  const auto *                     volume = dynamic_cast<const ShortImage *>(stored.GetPointer());
  ASSERT_NE(volume, nullptr) << "the CT phantom is read as short";
  auto whole = itk::CurveFiducialImageRegistrationFilter<ShortImage>::New();
  whole->SetInput(volume);
  whole->SetPattern(cfr::FiducialPattern::Paper());
  whole->Update();
  ASSERT_TRUE(whole->GetResult().Succeeded()) << whole->GetResult().message;

  StreamedRegistration             streamed;
  const itk::ImageBase<3>::Pointer grid = itk::StreamCurveFiducialImageSlices(dir, "", streamed);
  ASSERT_NE(grid, nullptr);
  ASSERT_NE(streamed.m_Short, nullptr);
  EXPECT_EQ(grid->GetBufferedRegion(), stored->GetBufferedRegion());
  EXPECT_EQ(itk::AttachedSlicePlanes(grid).size(), Slices);
  EXPECT_EQ(itk::SliceFiles(grid), itk::SliceFiles(stored));
  EXPECT_EQ(itk::ReadWarnings(grid), itk::ReadWarnings(stored));
  streamed.m_Short->Update();
  ExpectSameCandidates(*whole->GetCandidates(), *streamed.m_Short->GetCandidates());
  const cfr::PoseResult &a = whole->GetResult(), &b = streamed.m_Short->GetResult();
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(whole->GetImageFromRobot().R, streamed.m_Short->GetImageFromRobot().R);
  EXPECT_EQ(whole->GetImageFromRobot().b, streamed.m_Short->GetImageFromRobot().b);
  EXPECT_EQ(a.rmsResidual, b.rmsResidual);
  EXPECT_LT(LargestError(streamed.m_Short.GetPointer()), 0.1);
  // Changed afterwards, the filter would have to detect in the grid, which holds no pixels.
  streamed.m_Short->SetMaximumTilt(50);
  EXPECT_THROW(streamed.m_Short->Update(), itk::ExceptionObject);

  // A volume file is not streamed: nothing consumed, read it whole.
  StreamedRegistration unused;
  const std::string    nrrd = TempPath("series-streamed.nrrd");
  itk::WriteCurveFiducialImage(itk::ReadCurveFiducialImage(dir), nrrd);
  EXPECT_EQ(itk::StreamCurveFiducialImageSlices(nrrd, "", unused), nullptr);
  EXPECT_EQ(unused.m_Short, nullptr);
}

TEST(DicomSeriesRead, ATiltedGantryIsExactWithEachSlicesOwnPosition)
{
  const std::string  dir = ShearedSeries("series-gantry-tilt", 0.3); // 11.3°
  ImageType::Pointer image = itk::ReadCurveFiducialImage(dir);
  ASSERT_EQ(itk::AttachedSlicePlanes(image).size(), Slices);
  EXPECT_TRUE(AnyContains(itk::ReadWarnings(image), "gantry tilt 11.31°?")) << "the tilt is named";
  EXPECT_EQ(itk::SliceFiles(image).size(), Slices);
  const double placed = RegistrationError(image);
  EXPECT_LT(placed, 0.1) << "each slice at its own position";
  // The same pixels on the volume's even grid alone are 0.3 mm × k off: the registration moves.
  itk::AttachSlicePlanes(image, {});
  const double gridded = RegistrationError(image);
  std::cout << "largest error: " << placed << " mm with each slice's own plane, " << gridded
            << " mm on the even grid\n";
  EXPECT_GT(gridded, 1.0);
}

TEST(DicomSeriesRead, GapsAndUnevenStepsAreExact)
{
  const std::string dir = ShearedSeries("series-gaps", 0.0);
  const auto        files = FilesIn(dir);
  // Slices 5, 17, 18 and 30 missing: steps of 3 and 4.5 mm among 1.5 mm ones.
  for (int k : { 5, 17, 18, 30 })
  {
    fs::remove(files[k]);
  }
  ImageType::Pointer             image = itk::ReadCurveFiducialImage(dir);
  const std::vector<std::string> warnings = itk::ReadWarnings(image);
  EXPECT_TRUE(AnyContains(warnings, files[6] + ": Image Position Patient (0020,0032): a step of 3.000 mm"))
    << warnings.size();
  EXPECT_TRUE(AnyContains(warnings, files[19] + ": Image Position Patient (0020,0032): a step of 4.500 mm"));
  EXPECT_TRUE(AnyContains(warnings, "the volume's grid spaces the slices evenly"));
  const std::vector<cfr::ImagePlane> planes = itk::AttachedSlicePlanes(image);
  ASSERT_EQ(planes.size(), Slices - 4);
  EXPECT_NEAR((planes[5].origin - planes[4].origin).dot(planes[4].Normal()), 3.0, 1e-4)
    << "slice 6 follows slice 4 at its own position";
  EXPECT_LT(RegistrationError(image), 0.1);
}

TEST(DicomSeriesRead, ASingleFileIsCheckedAsASeriesOfOne)
{
  const std::string  dir = CopyOf(PhantomSeries(), "single-files");
  const auto         files = FilesIn(dir);
  ImageType::Pointer image = itk::ReadCurveFiducialImage(files[3]);
  ASSERT_EQ(itk::AttachedSlicePlanes(image).size(), 1u);
  EXPECT_EQ(itk::SliceFiles(image), std::vector<std::string>{ files[3] });
  // An RT Dose object aborted the process in GDCMImageIO::CanReadFile: now refused, named.
  EditDicom(files[2],
            [](gdcm::DataSet & ds) { SetText(ds, 0x0008, 0x0016, "1.2.840.10008.5.1.4.1.1.481.2", gdcm::VR::UI); });
  EXPECT_EQ(RefusalOf(files[2]).rfind(
              files[2] + ": SOP Class UID (0008,0016): 1.2.840.10008.5.1.4.1.1.481.2 (RT Dose Storage)", 0),
            0u)
    << RefusalOf(files[2]);
  EditDicom(files[4], [](gdcm::DataSet & ds) { SetText(ds, 0x0028, 0x0030, "0\\0"); });
  EXPECT_NE(RefusalOf(files[4]).find("Pixel Spacing (0028,0030)"), std::string::npos) << RefusalOf(files[4]);
}

TEST(DicomSeriesRead, VolumeFilesAreSizedBeforeAllocationAndReadByTheirExtension)
{
  const std::string dir = TempPath("volume-files");
  fs::create_directories(dir);
  // A header declaring 10^15 voxels over an empty data file: refused from the header.
  std::ofstream(dir + "/huge.raw").flush();
  std::ofstream(dir + "/huge.nhdr") << "NRRD0004\ntype: float\ndimension: 3\nsizes: 100000 100000 100000\n"
                                       "spacings: 1 1 1\nencoding: raw\nendian: little\ndata file: huge.raw\n";
  const std::string m = RefusalOf(dir + "/huge.nhdr");
  EXPECT_NE(m.find("huge.nhdr: 100000 × 100000 × 100000 voxels as float need"), std::string::npos) << m;
  std::ofstream(dir + "/notes.txt") << "not an image";
  EXPECT_NE(RefusalOf(dir + "/notes.txt").find("is neither a DICOM file nor a volume file named .nrrd"),
            std::string::npos);
  // A DICOM slice under a volume's name goes to the NRRD reader alone, which says no.
  fs::copy_file(FilesIn(PhantomSeries())[0], dir + "/slice.nrrd", fs::copy_options::overwrite_existing);
  EXPECT_EQ(RefusalOf(dir + "/slice.nrrd"), "read") << "a DICOM file is recognised by its DICM marker, not its name";
}
