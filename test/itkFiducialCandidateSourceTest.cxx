/*=========================================================================
 *  CurveFiducialRegistration — the detection stage is any FiducialCandidateSource: a second
 *  source (itkListedCandidateSource.h, the one file it takes) plugged into the composite
 *  registration filter gives the pose the detector's candidates give, as a whole image and
 *  slice by slice; a second detector (itkThresholdCandidateSource.h, one file too) registers;
 *  the filter's detection settings reach whichever source it runs.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"
#include "itkListedCandidateSource.h"
#include "itkThresholdCandidateSource.h"

#include "itkCurveFiducialImageRegistrationFilter.h"
#include "itkCurveFiducialRegistrationFilter.h"
#include "itkExpectedCentroidNoise.h"
#include "itkMultiThreaderBase.h"

#include <gtest/gtest.h>

namespace
{
using ImageType = itk::CurveFiducialImageType;
using RegistrationType = itk::CurveFiducialImageRegistrationFilter<ImageType>;
using ListedSource = itk::testing::ListedCandidateSource<ImageType>;

/** The paper's frame in a small CT at a known pose. */
ImageType::Pointer
PhantomImage()
{
  static const ImageType::Pointer image = [] {
    cfr::RigidTransform imageFromDevice;
    imageFromDevice.R = itk::testing::TiltRoll(0.15, 0.8, 2.0);
    imageFromDevice.b = cfr::Vector3(4, -3, 2);
    auto phantom = itk::CurveFiducialPhantomGenerator::New();
    phantom->SetImageFromDevice(imageFromDevice);
    phantom->SetSize({ 96, 96, 44 });
    phantom->SetSpacing(cfr::Vector3(0.8, 0.8, 2.0));
    phantom->SetSupersampling(2);
    phantom->SetSeed(9);
    return phantom->Generate();
  }();
  return image;
}

/** The composite filter with its default source, the detector, run on the phantom. */
RegistrationType::Pointer
Detected()
{
  auto registration = RegistrationType::New();
  registration->SetInput(PhantomImage());
  registration->SetPattern(cfr::FiducialPattern::Paper());
  registration->Update();
  return registration;
}

/** The phantom's grid without its pixels, as StreamDicomSeriesPixels gives it. */
ImageType::Pointer
GridOnly(const ImageType * image)
{
  auto grid = ImageType::New();
  grid->CopyInformation(image);
  grid->SetRegions(image->GetLargestPossibleRegion());
  return grid;
}

void
ExpectSameCandidates(const itk::FiducialCandidateSet & a, const itk::FiducialCandidateSet & b)
{
  ASSERT_EQ(a.GetSlices().size(), b.GetSlices().size());
  for (std::size_t s = 0; s < a.GetSlices().size(); ++s)
  {
    const itk::FiducialCandidateSlice &x = a.GetSlices()[s], &y = b.GetSlices()[s];
    EXPECT_EQ(x.sliceIndex, y.sliceIndex);
    EXPECT_EQ(x.plane.origin, y.plane.origin);
    EXPECT_EQ(x.plane.u, y.plane.u);
    EXPECT_EQ(x.plane.v, y.plane.v);
    ASSERT_EQ(x.candidates.size(), y.candidates.size()) << "slice " << x.sliceIndex;
    for (std::size_t i = 0; i < x.candidates.size(); ++i)
    {
      EXPECT_EQ(x.candidates[i].position, y.candidates[i].position);
      EXPECT_EQ(x.candidates[i].area, y.candidates[i].area);
      EXPECT_EQ(x.candidates[i].meanIntensity, y.candidates[i].meanIntensity);
      EXPECT_EQ(x.candidates[i].roundness, y.candidates[i].roundness);
    }
  }
}

void
ExpectSamePose(const cfr::RigidTransform & a, const cfr::RigidTransform & b)
{
  EXPECT_EQ(a.R, b.R);
  EXPECT_EQ(a.b, b.b);
}

/** Counts the StartEvents of a process object: how many times it ran. */
struct RunCounter
{
  explicit RunCounter(itk::Object * object)
  {
    object->AddObserver(itk::StartEvent(), [this](const itk::EventObject &) { ++runs; });
  }
  int runs = 0;
};
} // namespace

TEST(FiducialCandidateSource, TheDetectorIsTheCompositeFiltersDefaultSource)
{
  auto registration = RegistrationType::New();
  EXPECT_NE(dynamic_cast<RegistrationType::DetectorType *>(registration->GetCandidateSource()), nullptr);
  EXPECT_THROW(registration->SetCandidateSource(nullptr), itk::ExceptionObject);
}

TEST(FiducialCandidateSource, AListedSourceInTheCompositeFilterGivesTheDetectorsPose)
{
  const RegistrationType::Pointer detected = Detected();
  ASSERT_TRUE(detected->GetResult().Succeeded()) << detected->GetResult().message;
  ASSERT_GT(detected->GetCandidates()->GetNumberOfCandidates(), 100u);

  auto source = ListedSource::New();
  source->SetList(detected->GetCandidates()->GetSlices());
  auto registration = RegistrationType::New();
  registration->SetCandidateSource(source);
  registration->SetInput(PhantomImage());
  registration->SetPattern(cfr::FiducialPattern::Paper());
  registration->Update();
  EXPECT_EQ(registration->GetCandidateSource(), source.GetPointer());
  ASSERT_TRUE(registration->GetResult().Succeeded()) << registration->GetResult().message;
  ExpectSameCandidates(*registration->GetCandidates(), *detected->GetCandidates());
  ExpectSamePose(registration->GetDeviceFromImage(), detected->GetDeviceFromImage());

  // The same candidates another way: given to the registration filter directly (those of the
  // composite filter's second solve, after its crossing-bias step).
  auto                              candidates = itk::FiducialCandidateSet::New();
  const itk::FiducialCandidateSet * solved = registration->GetCorrectedCandidates();
  candidates->SetSlices((solved ? solved : detected->GetCandidates())->GetSlices());
  auto direct = itk::CurveFiducialRegistrationFilter::New();
  direct->SetCandidates(candidates);
  direct->SetPattern(cfr::FiducialPattern::Paper());
  direct->SetExpectedNoiseSigma(itk::ExpectedCentroidNoise(PhantomImage().GetPointer(), 0.0));
  direct->Update();
  ExpectSamePose(direct->GetDeviceFromImage(), registration->GetDeviceFromImage());
}

TEST(FiducialCandidateSource, AListedSourceStreamsItsSlicesThroughTheCompositeFilter)
{
  const RegistrationType::Pointer detected = Detected();
  ASSERT_TRUE(detected->GetResult().Succeeded()) << detected->GetResult().message;

  auto source = ListedSource::New();
  source->SetList(detected->GetCandidates()->GetSlices());
  auto registration = RegistrationType::New();
  registration->SetCandidateSource(source);
  registration->SetInput(GridOnly(PhantomImage()));
  registration->SetPattern(cfr::FiducialPattern::Paper());
  registration->BeginSlices();
  const auto region = PhantomImage()->GetBufferedRegion();
  for (itk::IndexValueType k = region.GetIndex()[2] + itk::IndexValueType(region.GetSize()[2]);
       k-- > region.GetIndex()[2];)
  {
    registration->AddSlice(k, nullptr); // in any order; this source reads no pixels
  }
  registration->Update();
  ASSERT_TRUE(registration->GetResult().Succeeded()) << registration->GetResult().message;
  ExpectSameCandidates(*registration->GetCandidates(), *detected->GetCandidates());
  ExpectSamePose(registration->GetDeviceFromImage(), detected->GetDeviceFromImage());
  EXPECT_THROW(source->AddSlice(0, nullptr), itk::ExceptionObject) << "slices added after EndSlices";
}

TEST(FiducialCandidateSource, TheCompositeFiltersDetectionSettingsReachTheSourceItIsGiven)
{
  const cfr::OrientedBox box = cfr::OrientedBox::FromCorners(cfr::Vector3(-40, -40, 0), cfr::Vector3(40, 0, 90));
  auto                   registration = RegistrationType::New();
  registration->SetPattern(cfr::FiducialPattern::Paper());
  registration->SetRegionOfInterest(box);
  registration->SetSliceThickness(2.5);
  registration->SetMaximumTilt(45);

  // Settings made before the source is given...
  auto source = ListedSource::New();
  registration->SetCandidateSource(source);
  EXPECT_EQ(source->GetTubeDiameter(), cfr::FiducialPattern::Paper().GetTubeDiameter());
  EXPECT_TRUE(source->GetUseRegionOfInterest());
  EXPECT_EQ(source->GetRegionOfInterest().center, box.center);
  EXPECT_EQ(source->GetRegionOfInterest().radius, box.radius);
  EXPECT_EQ(source->GetSliceThickness(), 2.5);
  EXPECT_EQ(source->GetMaximumTilt(), 45);
  // ... and after.
  registration->SetMaximumTilt(30);
  registration->SetSliceThickness(0);
  EXPECT_EQ(source->GetMaximumTilt(), 30);
  EXPECT_EQ(registration->GetMaximumTilt(), 30);
  EXPECT_EQ(source->GetSliceThickness(), 0);

  // The region of interest applies to the listed candidates as to the detected ones.
  const RegistrationType::Pointer detected = Detected();
  source->SetList(detected->GetCandidates()->GetSlices());
  registration->SetInput(PhantomImage());
  try
  {
    registration->Update();
  }
  catch (const itk::CurveFiducialRegistrationException &)
  {
    // The listed fields are the whole slice's, so the pose may be refused: the candidates are what counts here.
  }
  const std::size_t inside = registration->GetCandidates()->GetNumberOfCandidates();
  EXPECT_GT(inside, 0u);
  EXPECT_LT(inside, detected->GetCandidates()->GetNumberOfCandidates());
  for (const itk::FiducialCandidateSlice & s : registration->GetCandidates()->GetSlices())
  {
    for (const itk::FiducialCandidate & c : s.candidates)
    {
      EXPECT_TRUE(box.Contains(c.position)) << c.position.transpose();
    }
  }
  registration->ClearRegionOfInterest();
  EXPECT_FALSE(source->GetUseRegionOfInterest());
}

TEST(FiducialCandidateSource, ASettingChangedOnTheSourceRunsTheCompositeFilterAgain)
{
  const RegistrationType::Pointer detected = Detected();
  auto                            source = ListedSource::New();
  source->SetList(detected->GetCandidates()->GetSlices());
  auto registration = RegistrationType::New();
  registration->SetCandidateSource(source);
  registration->SetInput(PhantomImage());
  registration->SetPattern(cfr::FiducialPattern::Paper());
  RunCounter runs(registration);
  registration->Update();
  registration->Update();
  EXPECT_EQ(runs.runs, 1) << "nothing changed: nothing may run again";

  // Half the slices listed: the source has changed, the filter runs again on its candidates.
  std::vector<itk::FiducialCandidateSlice> half = detected->GetCandidates()->GetSlices();
  half.resize(half.size() / 2);
  source->SetList(half);
  registration->Update();
  EXPECT_EQ(runs.runs, 2);
  EXPECT_TRUE(registration->GetResult().Succeeded()) << registration->GetResult().message;
  std::size_t listed = 0;
  for (const itk::FiducialCandidateSlice & s : half)
  {
    listed += s.candidates.size();
  }
  EXPECT_EQ(registration->GetCandidates()->GetNumberOfCandidates(), listed);
}

TEST(FiducialCandidateSource, ASecondDetectorInOneFileRegistersANoiselessPhantom)
{
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R = itk::testing::TiltRoll(0.2, 0.5, 1.0);
  imageFromDevice.b = cfr::Vector3(-3, 2, 1);
  auto phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetImageFromDevice(imageFromDevice);
  phantom->SetSize({ 96, 96, 44 });
  phantom->SetSpacing(cfr::Vector3(0.8, 0.8, 2.0));
  phantom->SetSupersampling(2);
  phantom->SetNoiseSigma(0);
  phantom->SetDeviceBodyKind(itk::CurveFiducialPhantomGenerator::DeviceBody::None);
  phantom->SetNumberOfBones(0);
  phantom->SetNumberOfCalcifications(0);
  phantom->SetNumberOfAirBubbles(0);
  const ImageType::Pointer image = phantom->Generate();

  using ThresholdSource = itk::testing::ThresholdCandidateSource<ImageType>;
  auto registration = RegistrationType::New();
  registration->SetCandidateSource(ThresholdSource::New());
  registration->SetInput(image);
  registration->SetPattern(cfr::FiducialPattern::Paper());
  registration->Update();
  ASSERT_TRUE(registration->GetResult().Succeeded()) << registration->GetResult().message;
  const cfr::RigidTransform found = registration->GetImageFromDevice();
  for (const cfr::Vector3 & x : { cfr::Vector3(0, 0, 0), cfr::Vector3(25, 0, 75), cfr::Vector3(0, -25, 40) })
  {
    EXPECT_LT((found(x) - imageFromDevice(x)).norm(), 0.3) << x.transpose();
  }

  // Its slices streamed from many threads, the pixels never a volume: the same candidates, the same pose.
  auto streamed = RegistrationType::New();
  streamed->SetCandidateSource(ThresholdSource::New());
  streamed->SetInput(GridOnly(image));
  streamed->SetPattern(cfr::FiducialPattern::Paper());
  streamed->BeginSlices();
  const auto        region = image->GetBufferedRegion();
  const std::size_t slicePixels = region.GetSize()[0] * region.GetSize()[1];
  itk::MultiThreaderBase::New()->ParallelizeArray(
    0,
    region.GetSize()[2],
    [&](itk::SizeValueType k) {
      streamed->AddSlice(region.GetIndex()[2] + itk::IndexValueType(k), image->GetBufferPointer() + k * slicePixels);
    },
    nullptr);
  streamed->Update();
  ExpectSameCandidates(*streamed->GetCandidates(), *registration->GetCandidates());
  ExpectSamePose(streamed->GetDeviceFromImage(), registration->GetDeviceFromImage());
}

TEST(FiducialCandidateSource, AnObjectFactoryMakesASecondDetectorTheDefault)
{
  using ThresholdSource = itk::testing::ThresholdCandidateSource<ImageType>;
  auto factory = itk::testing::ThresholdCandidateSourceFactory<ImageType>::New();
  itk::ObjectFactoryBase::RegisterFactory(factory);
  auto registration = RegistrationType::New();
  itk::ObjectFactoryBase::UnRegisterFactory(factory);
  EXPECT_NE(dynamic_cast<ThresholdSource *>(registration->GetCandidateSource()), nullptr);
  EXPECT_EQ(registration->GetCandidateSource()->GetTubeDiameter(), cfr::FiducialPattern::Paper().GetTubeDiameter());
  // Without it, the detector again.
  EXPECT_NE(dynamic_cast<RegistrationType::DetectorType *>(RegistrationType::New()->GetCandidateSource()), nullptr);
}
