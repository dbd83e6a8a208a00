/*=========================================================================
 *  CurveFiducialRegistration — tests of FiducialCandidateDetector on phantoms and on the
 *  real Z-frame MR image.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkCurveFiducialImageFile.h"
#include "itkFiducialBlobMeasures.h"
#include "itkFiducialCandidateDetector.h"

#include <gtest/gtest.h>

#include "itkImageRegionRange.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>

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
Evaluate(const itk::FiducialCandidateSet & set, const cfr::FiducialPattern & pattern,
         const cfr::RigidTransform & imageFromDevice, const ImageType * image, double tolerance)
{
  Stats      st;
  double     sum = 0;
  const auto size = image->GetLargestPossibleRegion().GetSize();
  const auto spacing = image->GetSpacing();
  for (const itk::FiducialCandidateSlice & s : set.GetSlices())
  {
    for (const cfr::Crossing & x : cfr::ComputeCrossings(pattern, imageFromDevice.Inverse(), s.plane))
    {
      const cfr::Vector2 q = s.plane.ToPlane(x.imagePoint);
      const double       margin = 3 * pattern.GetTubeDiameter();
      if (q.x() > margin && q.y() > margin && q.x() < size[0] * spacing[0] - margin &&
          q.y() < size[1] * spacing[1] - margin)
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
  const auto centre = phantom->GetImageFromDevice()(phantom->DeviceCenter());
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
  auto                  image = ImageType::New();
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
  std::cout << "z001 rods seen end-on: equivalent diameter " << widthSum / count << " mm over " << count
            << " sections\n";
}

namespace
{
/** The extreme of src over the window of w pixels centred on (x, y) along (dx, dy), clipped
 * to the slice: the definition the van Herk passes must meet. */
float
BruteExtreme(const std::vector<float> & src, int nx, int ny, int x, int y, int w, int dx, int dy, bool maximum)
{
  float best = maximum ? -std::numeric_limits<float>::infinity() : std::numeric_limits<float>::infinity();
  for (int j = -w / 2; j <= w / 2; ++j)
  {
    const int xx = x + j * dx, yy = y + j * dy;
    if (xx >= 0 && yy >= 0 && xx < nx && yy < ny)
    {
      const float v = src[std::size_t(yy) * nx + xx];
      best = maximum ? std::max(best, v) : std::min(best, v);
    }
  }
  return best;
}

ImageType::Pointer
CTPhantom(unsigned nx, unsigned ny, unsigned nz, unsigned seed)
{
  auto phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetPattern(cfr::FiducialPattern::Paper());
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R = itk::testing::TiltRoll(0.3, 2.0, 1.3);
  phantom->SetImageFromDevice(imageFromDevice);
  phantom->SetSize({ nx, ny, nz });
  phantom->SetSpacing(cfr::Vector3(0.5, 0.5, 1.0));
  phantom->SetTissue(true);
  phantom->SetSeed(seed);
  return phantom->Generate();
}

/** Every candidate of two detections, field by field, bit for bit. */
void
ExpectSameCandidates(const itk::FiducialCandidateSet & a, const itk::FiducialCandidateSet & b, const std::string & what)
{
  ASSERT_EQ(a.GetSlices().size(), b.GetSlices().size()) << what;
  for (std::size_t k = 0; k < a.GetSlices().size(); ++k)
  {
    const auto & ca = a.GetSlices()[k].candidates;
    const auto & cb = b.GetSlices()[k].candidates;
    ASSERT_EQ(ca.size(), cb.size()) << what << ", slice " << k;
    for (std::size_t i = 0; i < ca.size(); ++i)
    {
      EXPECT_EQ(ca[i].position, cb[i].position) << what << ", slice " << k;
      EXPECT_EQ(ca[i].area, cb[i].area) << what << ", slice " << k;
      EXPECT_EQ(ca[i].roundness, cb[i].roundness) << what << ", slice " << k;
      EXPECT_EQ(ca[i].meanIntensity, cb[i].meanIntensity) << what << ", slice " << k;
    }
    EXPECT_EQ(a.GetSlices()[k].fieldMin, b.GetSlices()[k].fieldMin) << what << ", slice " << k;
    EXPECT_EQ(a.GetSlices()[k].fieldMax, b.GetSlices()[k].fieldMax) << what << ", slice " << k;
  }
}

/** A copy of a float image in another pixel type (values cast as they are). */
template <typename TPixel>
typename itk::Image<TPixel, 3>::Pointer
ConvertImage(const ImageType * image)
{
  auto converted = itk::Image<TPixel, 3>::New();
  converted->CopyInformation(image);
  converted->SetRegions(image->GetBufferedRegion());
  converted->Allocate();
  std::transform(image->GetBufferPointer(),
                 image->GetBufferPointer() + image->GetBufferedRegion().GetNumberOfPixels(),
                 converted->GetBufferPointer(),
                 [](float v) { return TPixel(v); });
  return converted;
}

template <typename TImage>
itk::FiducialCandidateSet::Pointer
DetectTyped(const TImage * image, double tubeDiameter)
{
  auto detector = itk::FiducialCandidateDetector<TImage>::New();
  detector->SetInput(image);
  detector->SetTubeDiameter(tubeDiameter);
  detector->Update();
  itk::FiducialCandidateSet::Pointer out = detector->GetOutput();
  return out;
}
} // namespace

TEST(FiducialCandidateDetector, ItsNoiseThresholdIsTheExactOne)
{
  // The threshold median + 4σ equals the one from sorting-based selection (nth_element, what
  // the detector used before) on real top-hats: a CT phantom's slices with tissue and 20 HU
  // noise (radix selection), the same rounded to whole HU (counted, as for an integer
  // image), and both with a quarter masked to zero.
  using namespace itk::CurveFiducialDetail;
  ImageType::Pointer image = CTPhantom(160, 160, 6, 11);
  const std::size_t  nx = 160, ny = 160, n = nx * ny;
  const auto         limits = MakeDetectionLimits(0.5, 0.5, cfr::FiducialPattern::Paper().GetTubeDiameter(), 1.0, 60.0);
  SliceWorkspace<float> ws;
  for (int variant = 0; variant < 4; ++variant)
  {
    const bool masked = variant & 1, rounded = variant & 2;
    for (std::size_t k = 0; k < 6; ++k)
    {
      std::vector<float> slice(image->GetBufferPointer() + k * n, image->GetBufferPointer() + (k + 1) * n);
      if (masked)
      {
        std::fill(slice.begin(), slice.begin() + n / 4, 0.0f);
      }
      if (rounded)
      {
        std::transform(slice.begin(), slice.end(), slice.begin(), [](float v) { return std::round(v); });
      }
      const float        topMax = WhiteTopHat(slice.data(), nx, ny, limits.wx, limits.wy, limits.wd, ws.topHat, ws.top);
      const auto         noise = EstimateNoise(slice.data(), n, topMax, rounded, ws);
      std::vector<float> values;
      for (std::size_t i = 0; i < n; ++i)
      {
        if (slice[i] != 0)
        {
          values.push_back(ws.top[i]);
        }
      }
      const std::size_t mid = values.size() / 2;
      std::nth_element(values.begin(), values.begin() + mid, values.end());
      const float median = values[mid];
      for (float & v : values)
      {
        v = std::abs(v - median);
      }
      std::nth_element(values.begin(), values.begin() + mid, values.end());
      const double sigma = 1.4826 * values[mid];
      EXPECT_GT(sigma, 1.0) << "slice " << k << ": the top-hat of 20 HU noise is not flat";
      EXPECT_EQ(noise.first + 4 * noise.second, double(median) + 4 * sigma)
        << "slice " << k << (masked ? ", masked" : "") << (rounded ? ", whole numbers" : "");
    }
  }
}

TEST(FiducialCandidateDetector, IntegerPixelTypesGiveTheFloatImagesCandidates)
{
  // The stored type of a DICOM series (short, unsigned short) is converted per slice: on a
  // phantom rounded to whole numbers, the candidates are the float image's, bit for bit.
  ImageType::Pointer image = CTPhantom(160, 160, 8, 5);
  for (float & v : itk::ImageRegionRange<ImageType>(*image, image->GetBufferedRegion()))
  {
    v = std::round(v);
  }
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  auto                       reference = Detect(image, pattern);
  EXPECT_GE(reference->GetNumberOfCandidates(), 30u);
  const auto detectAs = [&](auto pixel, float offset) {
    using IntegerImage = itk::Image<decltype(pixel), 3>;
    auto converted = IntegerImage::New();
    converted->CopyInformation(image);
    converted->SetRegions(image->GetBufferedRegion());
    converted->Allocate();
    std::transform(image->GetBufferPointer(),
                   image->GetBufferPointer() + image->GetBufferedRegion().GetNumberOfPixels(),
                   converted->GetBufferPointer(),
                   [offset](float v) { return decltype(pixel)(v + offset); });
    auto detector = itk::FiducialCandidateDetector<IntegerImage>::New();
    detector->SetInput(converted);
    detector->SetPattern(pattern);
    detector->Update();
    itk::FiducialCandidateSet::Pointer out = detector->GetOutput();
    return out;
  };
  ExpectSameCandidates(*reference, *detectAs(short(0), 0.0f), "short");
  // Unsigned, as stored with a rescale intercept: every intensity 2048 higher (none clipped).
  // The top-hat is a difference and the centroid weights ratios of differences, so they are
  // the same; the mean intensity moves by 2048; and the pixels of exactly 0 HU, which the
  // masked-pixel rule left out of the noise statistics, now count: thresholds move a little.
  EXPECT_GT(*std::min_element(image->GetBufferPointer(), image->GetBufferPointer() + 160 * 160 * 8), -2048.0f);
  auto shifted = detectAs((unsigned short)(0), 2048.0f);
  ASSERT_EQ(shifted->GetNumberOfCandidates(), reference->GetNumberOfCandidates());
  for (std::size_t k = 0; k < reference->GetSlices().size(); ++k)
  {
    for (std::size_t i = 0; i < reference->GetSlices()[k].candidates.size(); ++i)
    {
      const auto & a = reference->GetSlices()[k].candidates[i];
      const auto & b = shifted->GetSlices()[k].candidates[i];
      EXPECT_LT((a.position - b.position).norm(), 1e-3) << "slice " << k;
      EXPECT_NEAR(b.meanIntensity - a.meanIntensity, 2048.0, 1e-6) << "slice " << k;
    }
  }
}

TEST(FiducialCandidateDetector, OneThreadOrManyGiveTheSameCandidates)
{
  // Each thread reuses its own buffers from slice to slice: nothing may leak between slices.
  ImageType::Pointer                              image = CTPhantom(128, 128, 16, 9);
  const cfr::FiducialPattern                      pattern = cfr::FiducialPattern::Paper();
  std::vector<itk::FiducialCandidateSet::Pointer> sets;
  for (int units : { 1, 3, 8 })
  {
    auto detector = DetectorType::New();
    detector->SetInput(image);
    detector->SetPattern(pattern);
    detector->GetMultiThreader()->SetMaximumNumberOfThreads(units);
    detector->GetMultiThreader()->SetNumberOfWorkUnits(units);
    detector->Update();
    sets.push_back(detector->GetOutput());
  }
  EXPECT_GE(sets[0]->GetNumberOfCandidates(), 40u);
  ExpectSameCandidates(*sets[0], *sets[1], "3 work units");
  ExpectSameCandidates(*sets[0], *sets[2], "8 work units");
  // A detection of one slice alone is that slice's detection within the volume.
  auto                  single = ImageType::New();
  ImageType::RegionType region = image->GetBufferedRegion();
  region.SetIndex(2, 7);
  region.SetSize(2, 1);
  auto extract = itk::ImageRegionRange<ImageType>(*image, region);
  single->CopyInformation(image);
  single->SetRegions(region);
  single->Allocate();
  std::copy(extract.begin(), extract.end(), single->GetBufferPointer());
  auto detector = DetectorType::New();
  detector->SetInput(single);
  detector->SetPattern(pattern);
  detector->Update();
  ASSERT_EQ(detector->GetOutput()->GetSlices().size(), 1u);
  EXPECT_EQ(detector->GetOutput()->GetSlices()[0].sliceIndex, 7);
  const auto & alone = detector->GetOutput()->GetSlices()[0].candidates;
  const auto & within = sets[0]->GetSlices()[7].candidates;
  ASSERT_EQ(alone.size(), within.size());
  for (std::size_t i = 0; i < alone.size(); ++i)
  {
    EXPECT_EQ(alone[i].position, within[i].position);
  }
}

TEST(FiducialCandidateDetector, ARegionOfInterestBoundsTheWorkNotTheCandidatesInsideIt)
{
  // Searching only the slices and the rectangle a region reaches finds the candidates the
  // whole-slice search keeps inside it: the same ones, at the same places (the noise level is
  // the rectangle's, so the background moves by a fraction of a HU: well under 0.01 mm).
  ImageType::Pointer         image = CTPhantom(200, 200, 24, 13);
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  auto                       whole = Detect(image, pattern);
  ImageType::PointType       first, last;
  image->TransformIndexToPhysicalPoint({ { 0, 0, 0 } }, first);
  image->TransformIndexToPhysicalPoint({ { 199, 199, 23 } }, last);
  const cfr::Vector3            lo(first[0], first[1], first[2]), hi(last[0], last[1], last[2]);
  const cfr::Vector3            centre = 0.5 * (lo + hi);
  std::vector<cfr::OrientedBox> regions(4);
  regions[0] =
    cfr::OrientedBox::FromCorners(centre - cfr::Vector3(30, 30, 5), centre + cfr::Vector3(30, 0, 5)); // a few slices
  regions[1] =
    cfr::OrientedBox::FromCorners(lo - cfr::Vector3(5, 5, 5), centre + cfr::Vector3(0, 10, 20)); // at a corner
  regions[2].center = centre;                                                                    // turned
  regions[2].radius = cfr::Vector3(35, 12, 40);
  regions[2].axes = Eigen::AngleAxisd(0.6, cfr::Vector3(1, 2, 3).normalized()).toRotationMatrix();
  regions[3] = cfr::OrientedBox::FromCorners(hi + cfr::Vector3(50, 50, 50), hi + cfr::Vector3(60, 60, 60)); // outside
  // A face 0.3 mm past a candidate's centroid: its blob reaches well beyond the region.
  ASSERT_GT(whole->GetSlices()[12].candidates.size(), 0u);
  const cfr::Vector3 edge = whole->GetSlices()[12].candidates[0].position;
  regions.push_back(cfr::OrientedBox::FromCorners(edge - cfr::Vector3(25, 25, 3), edge + cfr::Vector3(0.3, 25, 3)));
  for (std::size_t r = 0; r < regions.size(); ++r)
  {
    auto detector = DetectorType::New();
    detector->SetInput(image);
    detector->SetPattern(pattern);
    detector->SetRegionOfInterest(regions[r]);
    detector->Update();
    const auto & cropped = detector->GetOutput()->GetSlices();
    ASSERT_EQ(cropped.size(), whole->GetSlices().size());
    std::size_t inside = 0;
    for (std::size_t k = 0; k < cropped.size(); ++k)
    {
      std::vector<cfr::Vector3> expected;
      for (const auto & c : whole->GetSlices()[k].candidates)
      {
        if (regions[r].Contains(c.position))
        {
          expected.push_back(c.position);
        }
      }
      ASSERT_EQ(cropped[k].candidates.size(), expected.size()) << "region " << r << ", slice " << k;
      for (std::size_t i = 0; i < expected.size(); ++i)
      {
        EXPECT_LT((cropped[k].candidates[i].position - expected[i]).norm(), 0.01) << "region " << r << ", slice " << k;
      }
      EXPECT_EQ(cropped[k].sliceIndex, whole->GetSlices()[k].sliceIndex);
      inside += expected.size();
    }
    if (r == 3)
    {
      EXPECT_EQ(inside, 0u);
    }
    else
    {
      EXPECT_GE(inside, r == 4 ? 1u : 10u) << "region " << r << " holds too few candidates to show anything";
    }
  }
}

namespace
{
/** Every running extreme of a slice of TPixel, in every direction, against its definition. */
template <typename TPixel>
void
ExpectRunningExtremesMeetTheirDefinition(const char * type)
{
  using namespace itk::CurveFiducialDetail;
  std::mt19937 rng(11);
  // Integers, so ties happen: the 16-bit types' whole range, float's [−100, 100]; and each
  // type's extremes (for the integer types also what pads the windows).
  int low = -100, high = 100;
  if constexpr (std::is_integral<TPixel>::value)
  {
    low = int(std::numeric_limits<TPixel>::lowest());
    high = int(std::numeric_limits<TPixel>::max());
  }
  std::uniform_int_distribution<int> value(low, high);
  std::vector<TPixel>                g, h;
  for (int nx : { 1, 2, 7, 33 })
  {
    for (int ny : { 1, 4, 9 })
    {
      std::vector<TPixel> src(std::size_t(nx) * ny), dst(src.size());
      for (std::size_t i = 0; i < src.size(); ++i)
      {
        src[i] = i % 5 == 0   ? std::numeric_limits<TPixel>::max()
                 : i % 7 == 0 ? std::numeric_limits<TPixel>::lowest()
                              : TPixel(value(rng));
      }
      const std::vector<float> reference(src.begin(), src.end()); // exact: 16-bit values
      for (int w : { 1, 3, 5, 7, 9, 15, 17, 31, 41, 101 })
      {
        const std::string where =
          std::string(type) + " " + std::to_string(nx) + "x" + std::to_string(ny) + ", w " + std::to_string(w);
        for (bool maximum : { false, true })
        {
          if (maximum)
          {
            ExtremeAlongRows<true>(src.data(), dst.data(), nx, ny, w, g, h);
          }
          else
          {
            ExtremeAlongRows<false>(src.data(), dst.data(), nx, ny, w, g, h);
          }
          for (int y = 0; y < ny; ++y)
          {
            for (int x = 0; x < nx; ++x)
            {
              ASSERT_EQ(float(dst[std::size_t(y) * nx + x]), BruteExtreme(reference, nx, ny, x, y, w, 1, 0, maximum))
                << where << " rows" << (maximum ? " max" : " min");
            }
          }
          for (int dx : { 0, 1, -1 })
          {
            if (maximum)
            {
              ExtremeAcrossRows<true>(src.data(), dst.data(), nx, ny, w, dx, g, h);
            }
            else
            {
              ExtremeAcrossRows<false>(src.data(), dst.data(), nx, ny, w, dx, g, h);
            }
            for (int y = 0; y < ny; ++y)
            {
              for (int x = 0; x < nx; ++x)
              {
                ASSERT_EQ(float(dst[std::size_t(y) * nx + x]), BruteExtreme(reference, nx, ny, x, y, w, dx, 1, maximum))
                  << where << ", dx " << dx << (maximum ? " max" : " min");
              }
            }
          }
        }
      }
    }
  }
}

/** SignalField by its definition: the box of the pixels above the slice's minimum. */
template <typename TPixel>
void
BruteSignalField(const std::vector<TPixel> & slice, std::size_t nx, std::size_t ny, cfr::Vector2 & lo,
                 cfr::Vector2 & hi)
{
  const TPixel lowest = *std::min_element(slice.begin(), slice.end());
  long         i0 = long(nx), i1 = -1, j0 = long(ny), j1 = -1;
  for (std::size_t j = 0; j < ny; ++j)
  {
    for (std::size_t i = 0; i < nx; ++i)
    {
      if (slice[j * nx + i] > lowest)
      {
        i0 = std::min(i0, long(i));
        i1 = std::max(i1, long(i));
        j0 = std::min(j0, long(j));
        j1 = std::max(j1, long(j));
      }
    }
  }
  if (i1 < 0)
  {
    lo = cfr::Vector2(1, 1);
    hi = cfr::Vector2(0, 0);
    return;
  }
  const cfr::Vector2 first(-3.0, 7.0); // as the test calls SignalField
  lo = first + cfr::Vector2(i0 * 0.5 + 1.25, j0 * 0.75 + 1.25);
  hi = first + cfr::Vector2(i1 * 0.5 - 1.25, j1 * 0.75 - 1.25);
}

template <typename TPixel>
void
ExpectSignalFieldMeetsItsDefinition(const char * type)
{
  using namespace itk::CurveFiducialDetail;
  std::mt19937 rng(5);
  const TPixel floor = std::is_signed<TPixel>::value ? TPixel(-1000) : TPixel(3);
  for (std::size_t nx : { 1, 2, 13, 64 })
  {
    for (std::size_t ny : { 1, 3, 40 })
    {
      // Blank; one pixel above the floor at each corner, in the middle of each edge and
      // inside; a row; a column; two opposite pixels; sparse random pixels; every pixel but
      // one above the floor (the floor itself at a corner or inside).
      std::vector<std::vector<std::size_t>> cases = { {} };
      for (std::size_t p : { std::size_t(0),
                             nx - 1,
                             (ny - 1) * nx,
                             ny * nx - 1,
                             nx / 2,
                             (ny - 1) * nx + nx / 2,
                             (ny / 2) * nx,
                             (ny / 2) * nx + nx - 1,
                             (ny / 2) * nx + nx / 2 })
      {
        cases.push_back({ p });
      }
      cases.push_back({});
      for (std::size_t i = 0; i < nx; ++i)
      {
        cases.back().push_back((ny / 2) * nx + i);
      }
      cases.push_back({});
      for (std::size_t j = 0; j < ny; ++j)
      {
        cases.back().push_back(j * nx + nx / 3);
      }
      cases.push_back({ nx - 1, (ny - 1) * nx });
      cases.push_back({});
      for (std::size_t i = 0; i < nx * ny; ++i)
      {
        if (rng() % 97 == 0)
        {
          cases.back().push_back(i);
        }
      }
      for (std::size_t keep : { std::size_t(0), (ny / 2) * nx + nx / 2 })
      {
        cases.push_back({});
        for (std::size_t i = 0; i < nx * ny; ++i)
        {
          if (i != keep)
          {
            cases.back().push_back(i);
          }
        }
      }
      for (std::size_t c = 0; c < cases.size(); ++c)
      {
        std::vector<TPixel> slice(nx * ny, floor);
        for (std::size_t p : cases[c])
        {
          slice[p] = TPixel(floor + 1 + rng() % 50);
        }
        cfr::Vector2 lo, hi, expectedLo, expectedHi;
        SignalField(slice.data(), nx, ny, 0.5, 0.75, cfr::Vector2(-3.0, 7.0), 1.25, lo, hi);
        BruteSignalField(slice, nx, ny, expectedLo, expectedHi);
        ASSERT_EQ(lo, expectedLo) << type << " " << nx << "x" << ny << ", case " << c;
        ASSERT_EQ(hi, expectedHi) << type << " " << nx << "x" << ny << ", case " << c;
      }
    }
  }
}
} // namespace

TEST(FiducialTopHat, RunningExtremesMeetTheirDefinitionInEveryPixelTypeSizeAndWindow)
{
  // Sizes smaller and larger than the window, windows from 1 pixel to wider than the slice.
  // The 16-bit passes pad with the type's own extremes, which the data may hold too.
  ExpectRunningExtremesMeetTheirDefinition<float>("float");
  ExpectRunningExtremesMeetTheirDefinition<short>("short");
  ExpectRunningExtremesMeetTheirDefinition<unsigned short>("unsigned short");
}

TEST(FiducialTopHat, TheStoredTypesTopHatIsTheFloatOnesValueForValue)
{
  // Opening and top-hat in short or unsigned short hold exactly the values the float top-hat
  // gives on the same pixels, up to the types' extremes (a top-hat of 65535).
  using namespace itk::CurveFiducialDetail;
  const std::size_t nx = 61, ny = 47;
  std::mt19937      rng(8);
  const auto        compare = [&](auto pixel, int lowest, int highest) {
    using P = decltype(pixel);
    std::uniform_int_distribution<int> noise(lowest, lowest + 40);
    std::vector<P>                     slice(nx * ny);
    for (std::size_t i = 0; i < slice.size(); ++i)
    {
      slice[i] = P(noise(rng));
    }
    for (std::size_t i : { std::size_t(0), nx * ny - 1, 20 * nx + 30, 20 * nx + 31, 21 * nx + 30, 5 * nx + nx - 1 })
    {
      slice[i] = P(highest); // spikes at the corners, inside and on an edge
    }
    const std::vector<float> asFloat(slice.begin(), slice.end());
    TopHatBuffers<P>         typed;
    TopHatBuffers<float>     floating;
    std::vector<float>       topTyped, topFloat;
    for (int w : { 3, 13, 25 })
    {
      const float maxTyped = WhiteTopHat(slice.data(), nx, ny, w, w + 2, w - 2, typed, topTyped);
      const float maxFloat = WhiteTopHat(asFloat.data(), nx, ny, w, w + 2, w - 2, floating, topFloat);
      ASSERT_EQ(maxTyped, maxFloat) << "w " << w;
      for (std::size_t i = 0; i < nx * ny; ++i)
      {
        ASSERT_EQ(topTyped[i], topFloat[i]) << "pixel " << i << ", w " << w;
        ASSERT_EQ(float(typed.opening[i]), floating.opening[i]) << "pixel " << i << ", w " << w;
      }
    }
    EXPECT_GE(*std::max_element(topTyped.begin(), topTyped.end()), float(highest - lowest - 40));
  };
  compare(short(0), -32768, 32767);
  compare((unsigned short)(0), 0, 65535);
  compare(short(0), -1024, 3071);
}

TEST(FiducialCandidateDetector, ItsSignalFieldIsTheBoxOfThePixelsAboveTheSlicesMinimum)
{
  // The field is found from row maxima and searches from each end of the rows with signal:
  // a lone pixel at any corner or edge, one row, one column, a floor pixel anywhere.
  ExpectSignalFieldMeetsItsDefinition<float>("float");
  ExpectSignalFieldMeetsItsDefinition<short>("short");
  ExpectSignalFieldMeetsItsDefinition<unsigned short>("unsigned short");
}

TEST(FiducialCandidateDetector, ItsBlockSkipNeverDropsAPixelAboveTheLowThreshold)
{
  // FindBlobs skips the blocks with no pixel above a float at or below `low`: a pixel just
  // above `low` (where float(low) rounds up past it), alone in its block, in the last and
  // partial block, at the first pixel, must be listed as the exact test lists it; a pixel
  // equal to `low` must not be.
  using namespace itk::CurveFiducialDetail;
  std::mt19937 rng(21);
  for (std::size_t nx : { 1, 31, 33, 100 })
  {
    for (std::size_t ny : { 1, 7 })
    {
      const std::size_t n = nx * ny;
      const float       v = 123.456f;
      for (double low : { double(v) - 1e-9, double(v), double(std::nextafter(v, 0.0f)), 0.5 * double(v) })
      {
        SliceWorkspace<short> ws;
        ws.top.assign(n, 0.0f);
        for (std::size_t i = 0; i < n; ++i)
        {
          ws.top[i] = rng() % 41 == 0 ? v : float(rng() % 100); // below v, sometimes v
        }
        for (std::size_t i : { std::size_t(0), n - 1, n / 2 })
        {
          ws.top[i] = v;
        }
        FindBlobs(nx, ny, low, 1e30, ws); // no seed: only the listing and the components
        std::vector<std::size_t> expected;
        for (std::size_t i = 0; i < n; ++i)
        {
          if (ws.top[i] > low)
          {
            expected.push_back(i);
          }
        }
        ASSERT_EQ(ws.components.Pixels(), expected) << nx << "x" << ny << ", low " << low;
        if (low < double(v))
        {
          EXPECT_GE(expected.size(), std::min<std::size_t>(n, 2u));
        }
      }
    }
  }
}

TEST(FiducialCandidateDetector, EdgeFaintSmallAndFramelessSlicesGiveTheSameCandidatesInEveryPixelType)
{
  // Adversarial slices for the stored-type search: tube sections 3, 4 and 8 pixels from the
  // slice's border (a blob within two pixels of it is dropped), one cut by the border, one
  // faint (half the others' contrast, above the 30% rule), one at the smallest area the
  // limits allow; a slice of noise alone, a constant slice, a slice of zeros (masked). Each
  // pixel type finds the float image's candidates and fields, bit for bit, and the sections
  // that should be found are.
  const double          d = 4.0; // tube diameter (mm); spacing 0.5 mm
  auto                  image = ImageType::New();
  ImageType::RegionType region({ { 0, 0, 0 } }, { { 120, 100, 5 } });
  image->SetRegions(region);
  const double spacing[3] = { 0.5, 0.5, 1.0 };
  image->SetSpacing(spacing);
  image->Allocate();
  std::mt19937                     rng(17);
  std::normal_distribution<double> noise(0.0, 15.0);
  struct Disc
  {
    double x, y, radius, contrast; // pixels, pixels, mm, HU
    bool   found;
  };
  const double      r = 0.5 * d / 0.5;                                 // the radius in pixels
  std::vector<Disc> discs = { { 3 + r, 50, 0.5 * d, 600, true },       // its edge 3 pixels from the border
                              { 60, 99 - r - 4, 0.5 * d, 600, true },  // 4 pixels from the far edge
                              { 119 - r - 8, 20, 0.5 * d, 600, true }, // 8 pixels from the right
                              { 60, 1, 0.5 * d, 600, false },          // cut by the border
                              { 40, 30, 0.5 * d, 300, true },          // faint: half the contrast
                              { 80, 70, 0.55 * 0.5 * d, 600, true } }; // small: 0.3 of a section's area (floor 0.25)
  for (std::size_t k = 0; k < 5; ++k)
  {
    for (int y = 0; y < 100; ++y)
    {
      for (int x = 0; x < 120; ++x)
      {
        double value = 200.0; // positive: the unsigned short copy holds the same values
        if (k <= 1)
        {
          for (const Disc & c : discs)
          {
            // Partial volume: the fraction of the pixel inside the disc, 4×4 subsamples.
            int inside = 0;
            for (int s = 0; s < 16; ++s)
            {
              const double px = x - 0.375 + 0.25 * (s % 4), py = y - 0.375 + 0.25 * (s / 4);
              inside += std::hypot(px - c.x, py - c.y) * 0.5 <= c.radius;
            }
            value += c.contrast * inside / 16.0;
          }
        }
        if (k <= 2)
        {
          value += noise(rng); // slice 2: noise alone
        }
        if (k == 4)
        {
          value = 0.0; // masked
        }
        image->SetPixel({ { x, y, long(k) } }, float(std::round(value)));
      }
    }
  }
  auto reference = DetectTyped(image.GetPointer(), d);
  ExpectSameCandidates(*reference, *DetectTyped(ConvertImage<short>(image).GetPointer(), d), "short");
  ExpectSameCandidates(*reference, *DetectTyped(ConvertImage<unsigned short>(image).GetPointer(), d), "unsigned short");
  const auto & slices = reference->GetSlices();
  for (std::size_t k = 0; k < 2; ++k)
  {
    for (const Disc & c : discs)
    {
      bool seen = false;
      for (const auto & candidate : slices[k].candidates)
      {
        seen |= std::hypot(candidate.position.x() - c.x * 0.5, candidate.position.y() - c.y * 0.5) < 0.2;
      }
      EXPECT_EQ(seen, c.found) << "slice " << k << ", the disc at (" << c.x << ", " << c.y << ")";
    }
    EXPECT_EQ(slices[k].candidates.size(), 5u) << "slice " << k;
  }
  for (std::size_t k = 2; k < 5; ++k)
  {
    EXPECT_TRUE(slices[k].candidates.empty()) << "slice " << k << " holds no tube";
  }
  EXPECT_GT(slices[3].fieldMin.x(), slices[3].fieldMax.x()) << "a constant slice has no field";
  EXPECT_GT(slices[4].fieldMin.x(), slices[4].fieldMax.x()) << "a slice of zeros has no field";
  EXPECT_LT(slices[2].fieldMin.x(), slices[2].fieldMax.x());
}

TEST(FiducialCandidateDetector, ItsBlobMeasuresGiveADiscsCentreAreaAndRoundness)
{
  // The measure steps on a uniform disc of the paper's tube diameter (3 mm, 12 pixels across
  // at 0.25 mm) on a zero background: every pixel of it weighs 1, none around it.
  using namespace itk::CurveFiducialDetail;
  const std::size_t        nx = 40, ny = 40;
  const double             spacing = 0.25, cx0 = 17.3, cy0 = 21.6, radius = 6.0; // pixels
  std::vector<float>       slice(nx * ny, 0.0f), opening(nx * ny, 0.0f);
  WorkBuffer<float>        top(nx * ny);
  std::vector<std::size_t> inside;
  for (std::size_t i = 0; i < nx * ny; ++i)
  {
    const double dx = double(i % nx) - cx0, dy = double(i / nx) - cy0;
    slice[i] = dx * dx + dy * dy <= radius * radius ? 100.0f : 0.0f;
    top[i] = slice[i];
    if (slice[i] > 0)
    {
      inside.push_back(i);
    }
  }
  SparseLabels labels;
  ASSERT_EQ(labels.Label(inside.data(), inside.size(), nx, ny), 1);
  std::vector<BlobMoments> m = BlobExtents(slice.data(), top, labels, 1, nx);
  BlobMoments &            a = m[1];
  EXPECT_EQ(a.pixels, int(inside.size()));
  EXPECT_EQ(a.plateau, 100.0);
  EXPECT_EQ(a.peak, 100.0);
  EXPECT_FALSE(CutByBorder(a, nx, ny));
  // The grown blob: BlobGrowth pixels beyond its rightmost pixel, not one more.
  const int row = int(std::lround(cy0));
  EXPECT_TRUE(InGrownBlob(labels, 1, a.x1 + BlobGrowth, row, nx, ny));
  EXPECT_FALSE(InGrownBlob(labels, 1, a.x1 + BlobGrowth + 1, row, nx, ny));
  EXPECT_FALSE(InGrownBlob(labels, 2, int(std::lround(cx0)), row, nx, ny)) << "a pixel of another blob";

  AccumulateTubeFractions(slice.data(), opening.data(), 0.0, labels, 1, nx, ny, spacing, spacing, a);
  EXPECT_EQ(a.w, double(inside.size()));
  const DetectionLimits  limits = MakeDetectionLimits(spacing, spacing, 2 * radius * spacing, 1.0, 60.0);
  itk::FiducialCandidate c;
  double                 cx = 0, cy = 0;
  ASSERT_TRUE(MeasureShape(a, limits, c, cx, cy));
  EXPECT_NEAR(cx, cx0 * spacing, 0.05);
  EXPECT_NEAR(cy, cy0 * spacing, 0.05);
  EXPECT_NEAR(c.area, M_PI * radius * radius * spacing * spacing, 0.3);
  EXPECT_GT(c.roundness, 0.95);
  EXPECT_EQ(c.meanIntensity, 100.0);

  // The same disc a pixel from the border is cut by it; a blob without weight is no candidate.
  BlobMoments edge = a;
  edge.x0 = 1;
  EXPECT_TRUE(CutByBorder(edge, nx, ny));
  BlobMoments empty;
  EXPECT_FALSE(MeasureShape(empty, limits, c, cx, cy));

  // The faint ones: below 30% of the brightest contrast of the slice.
  std::vector<itk::FiducialCandidate> candidates(3);
  DropFaintCandidates(candidates, { 10.0, 2.9, 3.0 });
  EXPECT_EQ(candidates.size(), 2u);
}
