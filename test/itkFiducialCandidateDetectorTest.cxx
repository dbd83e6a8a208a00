/*=========================================================================
 *  CurveFiducialRegistration — tests of FiducialCandidateDetector on phantoms and on the
 *  real Z-frame MR image.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkCurveFiducialImageFile.h"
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
  }
}
} // namespace

TEST(FiducialTopHat, RunningExtremesMeetTheirDefinitionOnEverySizeAndWindow)
{
  // Sizes smaller and larger than the window, windows from 1 pixel to wider than the slice.
  using namespace itk::CurveFiducialDetail;
  std::mt19937                          rng(4);
  std::uniform_real_distribution<float> value(-100.0f, 100.0f);
  std::vector<float>                    g, h;
  for (int nx : { 1, 2, 5, 17 })
  {
    for (int ny : { 1, 3, 16 })
    {
      std::vector<float> src(std::size_t(nx) * ny), dst(src.size());
      for (float & v : src)
      {
        v = float(int(value(rng))); // integers: ties happen
      }
      for (int w : { 1, 3, 5, 9, 41 })
      {
        const std::string where = std::to_string(nx) + "x" + std::to_string(ny) + ", w " + std::to_string(w);
        ExtremeAlongRows<false>(src.data(), dst.data(), nx, ny, w, g, h);
        for (int y = 0; y < ny; ++y)
        {
          for (int x = 0; x < nx; ++x)
          {
            ASSERT_EQ(dst[std::size_t(y) * nx + x], BruteExtreme(src, nx, ny, x, y, w, 1, 0, false)) << where << " rows";
          }
        }
        for (int dx : { 0, 1, -1 })
        {
          for (bool maximum : { false, true })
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
                ASSERT_EQ(dst[std::size_t(y) * nx + x], BruteExtreme(src, nx, ny, x, y, w, dx, 1, maximum))
                  << where << ", dx " << dx << (maximum ? " max" : " min");
              }
            }
          }
        }
      }
    }
  }
}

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
  SliceWorkspace     ws;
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
    std::transform(image->GetBufferPointer(), image->GetBufferPointer() + image->GetBufferedRegion().GetNumberOfPixels(),
                   converted->GetBufferPointer(), [offset](float v) { return decltype(pixel)(v + offset); });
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
  ImageType::Pointer         image = CTPhantom(128, 128, 16, 9);
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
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
  auto single = ImageType::New();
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
  const cfr::Vector3 lo(first[0], first[1], first[2]), hi(last[0], last[1], last[2]);
  const cfr::Vector3 centre = 0.5 * (lo + hi);
  std::vector<cfr::OrientedBox> regions(4);
  regions[0] = cfr::OrientedBox::FromCorners(centre - cfr::Vector3(30, 30, 5), centre + cfr::Vector3(30, 0, 5)); // a few slices
  regions[1] = cfr::OrientedBox::FromCorners(lo - cfr::Vector3(5, 5, 5), centre + cfr::Vector3(0, 10, 20));      // at a corner
  regions[2].center = centre;                                                                                      // turned
  regions[2].radius = cfr::Vector3(35, 12, 40);
  regions[2].axes = Eigen::AngleAxisd(0.6, cfr::Vector3(1, 2, 3).normalized()).toRotationMatrix();
  regions[3] = cfr::OrientedBox::FromCorners(hi + cfr::Vector3(50, 50, 50), hi + cfr::Vector3(60, 60, 60));    // outside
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
