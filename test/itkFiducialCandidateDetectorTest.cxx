/*=========================================================================
 *  CurveFiducialRegistration — tests of FiducialCandidateDetector on phantoms and on the
 *  real Z-frame MR image.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkCurveFiducialImageFile.h"
#include "itkFiducialCandidateDetector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

namespace
{
using ImageType = itk::CurveFiducialImageType;
using DetectorType = itk::FiducialCandidateDetector<ImageType>;

itk::FiducialCandidateSet::Pointer
Detect(const ImageType * image, const cfr::FiducialPattern & pattern)
{
  auto detector = DetectorType::New();
  detector->SetInput(image);
  detector->SetPattern(pattern);
  detector->Update();
  itk::FiducialCandidateSet::Pointer out = detector->GetOutput();
  return out;
}

struct Stats
{
  std::size_t found = 0, expected = 0, good = 0;
  double      rms = 0;
};

/** Counts the crossings that are well inside the volume and the candidates that match one. */
Stats
Evaluate(const itk::FiducialCandidateSet & set, const cfr::FiducialPattern & pattern, const cfr::RigidTransform & imageFromDevice,
         const ImageType * image, double tolerance)
{
  Stats       st;
  double      sum = 0;
  const auto  size = image->GetLargestPossibleRegion().GetSize();
  const auto  spacing = image->GetSpacing();
  for (const itk::FiducialCandidateSlice & s : set.GetSlices())
  {
    for (const cfr::Crossing & x : cfr::ComputeCrossings(pattern, imageFromDevice.Inverse(), s.plane))
    {
      const cfr::Vector2 q = s.plane.ToPlane(x.imagePoint);
      const double       margin = 3 * pattern.GetTubeDiameter();
      if (q.x() > margin && q.y() > margin && q.x() < size[0] * spacing[0] - margin && q.y() < size[1] * spacing[1] - margin)
      {
        ++st.expected;
      }
    }
    st.found += s.candidates.size();
  }
  for (double e : itk::testing::CandidateErrors(set, pattern, imageFromDevice))
  {
    if (e < tolerance)
    {
      ++st.good;
      sum += e * e;
    }
  }
  st.rms = st.good ? std::sqrt(sum / st.good) : 0;
  return st;
}
} // namespace

TEST(FiducialCandidateDetector, FindsEveryCrossingOfANoiselessPhantomToAFewHundredthsOfAMillimetre)
{
  // Thin and thick slices, square and tilted: the centroid is the crossing of the centre
  // line with the slice's mid-plane. With the device's plastic body in air the tubes touch a
  // bright edge: the partial pixels of the crevice between tube and body count as tube, a
  // bias of about 0.05 mm toward the axis (in tissue it shrinks by the contrast ratio, ~10×).
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  for (const bool body : { false, true })
  {
    for (const double thickness : { 0.6, 2.0 })
    {
      for (const double tilt : { 0.0, 0.3 })
      {
        auto phantom = itk::CurveFiducialPhantomGenerator::New();
        phantom->SetPattern(pattern);
        cfr::RigidTransform imageFromDevice;
        imageFromDevice.R = itk::testing::TiltRoll(tilt, 1.0, 0.3);
        phantom->SetImageFromDevice(imageFromDevice);
        phantom->SetSize({ 128, 128, 12 });
        phantom->SetSpacing(cfr::Vector3(0.6, 0.6, thickness));
        phantom->SetNoiseSigma(0);
        phantom->SetSupersampling(4);
        if (!body)
        {
          phantom->SetDeviceBodyKind(itk::CurveFiducialPhantomGenerator::DeviceBody::None);
        }
        ImageType::Pointer image = phantom->Generate();
        auto               set = Detect(image, pattern);
        ASSERT_EQ(set->GetSlices().size(), 12u);
        const Stats st = Evaluate(*set, pattern, imageFromDevice, image, 0.5);
        SCOPED_TRACE("body " + std::to_string(body) + " thickness " + std::to_string(thickness) + " tilt " +
                     std::to_string(tilt));
        EXPECT_GE(st.good, st.expected);
        EXPECT_EQ(st.found, st.good) << "a candidate that is no fiducial";
        EXPECT_LT(st.rms, body ? 0.08 : 0.02);
      }
    }
  }
}

TEST(FiducialCandidateDetector, FindsTheMarkersAmongCTDistractorsAndNoise)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  auto                       phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetPattern(pattern);
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R = itk::testing::TiltRoll(0.3, 2.0, 1.3);
  phantom->SetImageFromDevice(imageFromDevice);
  phantom->SetSize({ 180, 180, 20 });
  phantom->SetSpacing(cfr::Vector3(0.5, 0.5, 1.0));
  phantom->SetTissue(true);
  phantom->SetNumberOfCalcifications(0);
  phantom->SetSeed(7);
  ImageType::Pointer image = phantom->Generate();
  auto               set = Detect(image, pattern);
  const Stats        st = Evaluate(*set, pattern, imageFromDevice, image, 0.5);
  std::cout << "CT with tissue: expected " << st.expected << " found " << st.found << " matched " << st.good << " rms "
            << st.rms << " mm\n";
  EXPECT_GE(st.good, st.expected * 95 / 100);
  EXPECT_LE(st.found - st.good, st.found / 10) << "too many false candidates";
  EXPECT_LT(st.rms, 0.1);
}

TEST(FiducialCandidateDetector, FindsTheMarkersOfANoisyThickSliceMRPhantom)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  auto                       phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetPattern(pattern);
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R = itk::testing::TiltRoll(0.35, 4.0, 2.3);
  phantom->SetImageFromDevice(imageFromDevice);
  phantom->SetModality(itk::CurveFiducialPhantomGenerator::Modality::MR);
  phantom->SetSize({ 128, 128, 20 });
  phantom->SetSpacing(cfr::Vector3(0.7, 0.7, 2.4));
  phantom->SetTissue(true);
  phantom->SetNumberOfCalcifications(0);
  phantom->SetSeed(3);
  ImageType::Pointer image = phantom->Generate();
  auto               set = Detect(image, pattern);
  const Stats        st = Evaluate(*set, pattern, imageFromDevice, image, 0.7);
  std::cout << "MR: expected " << st.expected << " found " << st.found << " matched " << st.good << " rms " << st.rms
            << " mm\n";
  EXPECT_GE(st.good, st.expected * 95 / 100);
  EXPECT_LE(st.found - st.good, st.found / 10);
  EXPECT_LT(st.rms, 0.25);
}

TEST(FiducialCandidateDetector, RegionOfInterestAndMaskDropCandidates)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  auto                       phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetPattern(pattern);
  phantom->SetSize({ 100, 100, 4 });
  phantom->SetSpacing(cfr::Vector3(0.7, 0.7, 3.0));
  phantom->SetNoiseSigma(0);
  ImageType::Pointer image = phantom->Generate();
  auto               detector = DetectorType::New();
  detector->SetInput(image);
  detector->SetTubeDiameter(pattern.GetTubeDiameter());
  detector->Update();
  const std::size_t all = detector->GetOutput()->GetNumberOfCandidates();
  ASSERT_EQ(all, 4u * 5u);
  // The device axis is at the grid centre; x > centre keeps the line and some helices.
  const auto         centre = phantom->GetImageFromDevice()(phantom->DeviceCenter());
  detector->SetRegionOfInterest(centre + cfr::Vector3(0, -100, -100), centre + cfr::Vector3(100, 100, 100));
  detector->Update();
  const std::size_t half = detector->GetOutput()->GetNumberOfCandidates();
  EXPECT_GT(half, 0u);
  EXPECT_LT(half, all);
  for (const auto & s : detector->GetOutput()->GetSlices())
  {
    for (const auto & c : s.candidates)
    {
      EXPECT_GE(c.position.x(), centre.x());
    }
  }
  // A rotated box (a 3D Slicer ROI turned 45 degrees about z): a slab 24 mm thick along the
  // diagonal through the axis. Its axis-aligned bounds hold every candidate; it must keep
  // exactly those it contains.
  detector->ClearRegionOfInterest();
  detector->Update();
  std::vector<cfr::Vector3> everything;
  for (const auto & s : detector->GetOutput()->GetSlices())
  {
    for (const auto & c : s.candidates)
    {
      everything.push_back(c.position);
    }
  }
  cfr::OrientedBox slab;
  slab.center = centre;
  slab.radius = cfr::Vector3(100, 12, 100);
  slab.axes = Eigen::AngleAxisd(3.14159265358979323846 / 4, cfr::Vector3::UnitZ()).toRotationMatrix();
  std::size_t inside = 0;
  for (const cfr::Vector3 & p : everything)
  {
    inside += slab.Contains(p) ? 1 : 0;
  }
  ASSERT_GT(inside, 0u);
  ASSERT_LT(inside, all);
  detector->SetRegionOfInterest(slab);
  detector->Update();
  EXPECT_EQ(detector->GetOutput()->GetNumberOfCandidates(), inside);
  for (const auto & s : detector->GetOutput()->GetSlices())
  {
    for (const auto & c : s.candidates)
    {
      EXPECT_TRUE(slab.Contains(c.position));
    }
  }
  detector->ClearRegionOfInterest();
  auto mask = DetectorType::MaskImageType::New();
  mask->CopyInformation(image);
  mask->SetRegions(image->GetLargestPossibleRegion());
  mask->Allocate();
  mask->FillBuffer(0);
  detector->SetMaskImage(mask);
  detector->Update();
  EXPECT_EQ(detector->GetOutput()->GetNumberOfCandidates(), 0u);
  mask->FillBuffer(1);
  mask->Modified();
  detector->Update();
  EXPECT_EQ(detector->GetOutput()->GetNumberOfCandidates(), all);
}

TEST(FiducialCandidateDetector, RefusesWithoutATubeDiameter)
{
  auto image = ImageType::New();
  ImageType::RegionType region;
  region.SetSize({ { 8, 8, 2 } });
  image->SetRegions(region);
  image->Allocate();
  image->FillBuffer(0);
  auto detector = DetectorType::New();
  detector->SetInput(image);
  EXPECT_THROW(detector->Update(), itk::ExceptionObject);
}

TEST(FiducialCandidateDetector, FindsTheSevenRodsInEverySliceOfTheRealZFrameImage)
{
  const std::string path = std::string(CFR_SHARED_DIR) + "/data/zframe/CoverTemplateMasked.nrrd";
  if (!std::filesystem::exists(path))
  {
    GTEST_SKIP() << "no " << path;
  }
  ImageType::Pointer image = itk::ReadCurveFiducialImage(path);
  // The built-in tube diameter is what this image shows (measured below).
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::ZFrame();
  auto                       set = Detect(image, pattern);
  ASSERT_EQ(set->GetSlices().size(), 20u);
  double widthSum = 0;
  int    count = 0;
  for (const auto & s : set->GetSlices())
  {
    const bool hasData = s.sliceIndex >= 5 && s.sliceIndex <= 11;
    EXPECT_EQ(s.candidates.size(), hasData ? 7u : 0u) << "slice " << s.sliceIndex;
    for (const auto & c : s.candidates)
    {
      // The vertical rods cross the axial slices squarely: their area gives the diameter.
      if (c.roundness > 0.85)
      {
        widthSum += std::sqrt(4 * c.area / M_PI);
        ++count;
      }
    }
  }
  ASSERT_GT(count, 10);
  EXPECT_NEAR(widthSum / count, pattern.GetTubeDiameter(), 0.75);
  std::cout << "z001 rods seen end-on: equivalent diameter " << widthSum / count << " mm over " << count << " sections\n";
}
