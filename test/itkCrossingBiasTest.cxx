/*=========================================================================
 *  CurveFiducialRegistration — the composite filter's crossing-bias step on phantoms: the
 *  centroids' bias along each fiducial against the truth, before and after; a frame of lines
 *  apart from each other solved once, as without it; the error at the frame's box corners
 *  against the predicted error over phantoms of both modalities (the large version:
 *  build/bin/CurveFiducialCrossingBiasStudy).
 *=========================================================================*/
#include "itkCrossingBiasStudy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

namespace
{
using itk::testing::BiasStudyCase;
using Modality = itk::CurveFiducialPhantomGenerator::Modality;
} // namespace

TEST(CrossingBias, ExactCTPhantomHelixCentroidsNoLongerDriftWhereHelicesMeet)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  BiasStudyCase              c;
  c.noise = 0;
  c.spacing = cfr::Vector3(0.5, 0.5, 1.0);
  c.size = { 150, 150, 90 };
  c.imageFromDevice.R = itk::testing::TiltRoll(0.2, 0.7, 1.1);
  const itk::testing::BiasSlopes s = itk::testing::MeasureBiasSlopes(pattern, c);
  ASSERT_TRUE(s.ok);
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    std::cout << pattern.GetFiducials()[f].name << ": centroid bias slope " << s.before[f] << " -> " << s.after[f]
              << " mm per 10 mm, RMS offset " << s.rmsBefore[f] << " -> " << s.rmsAfter[f] << " mm (" << s.points[f]
              << " points)\n";
    ASSERT_GE(s.points[f], 50) << pattern.GetFiducials()[f].name;
    // What is left is the detector's radial offset of about 0.045 mm (plastic inside, air outside
    // the tube), turning with a helix by 60 degrees over its length.
    EXPECT_LE(s.after[f], 0.01) << pattern.GetFiducials()[f].name;
    EXPECT_LE(s.rmsAfter[f], 0.06) << pattern.GetFiducials()[f].name;
  }
  // Helices 2 and 5, 3 and 4 pass within a tube of each other near z = 0: their merged blobs
  // made the drift, up to 1.5 mm off; the test can tell the step from none.
  for (std::size_t f : { 1, 2 })
  {
    EXPECT_GE(s.before[f], 0.03) << pattern.GetFiducials()[f].name;
    EXPECT_LE(s.after[f], 0.25 * s.before[f]) << pattern.GetFiducials()[f].name;
  }
}

TEST(CrossingBias, AFrameOfLinesApartIsSolvedOnceAsWithoutTheStep)
{
  // Six skew rods about a cylinder, each turned by a different angle: no two meet.
  std::vector<cfr::Fiducial> rods;
  for (int i = 0; i < 6; ++i)
  {
    const double a = i * M_PI / 3, b = a + (0.2 + 0.05 * i);
    rods.push_back({ "rod" + std::to_string(i),
                     cfr::FiducialCurve::Segment(cfr::Vector3(25 * std::cos(a), 25 * std::sin(a), 0),
                                                 cfr::Vector3(25 * std::cos(b), 25 * std::sin(b), 70)) });
  }
  const cfr::FiducialPattern pattern("rods", 3.0, rods);
  BiasStudyCase              c;
  c.spacing = cfr::Vector3(0.7, 0.7, 2.0);
  c.size = { 110, 110, 50 };
  c.imageFromDevice.R = itk::testing::TiltRoll(0.25, 0.4, 2.0);
  const auto image = itk::testing::RenderCase(pattern, c);
  const auto on = itk::testing::SolveCase(image, pattern, true), off = itk::testing::SolveCase(image, pattern, false);
  ASSERT_TRUE(on && off);
  EXPECT_EQ(on->GetCrossingBiasCorrection().corrected, 0);
  EXPECT_EQ(on->GetCrossingBiasCorrection().crowdedPoints, 0);
  EXPECT_EQ(on->GetCorrectedCandidates(), nullptr);
  EXPECT_EQ(on->GetDeviceFromImage().R, off->GetDeviceFromImage().R);
  EXPECT_EQ(on->GetDeviceFromImage().b, off->GetDeviceFromImage().b);
  EXPECT_LT((on->GetImageFromDevice()(cfr::Vector3(0, 0, 35)) - c.imageFromDevice(cfr::Vector3(0, 0, 35))).norm(), 0.2);
}

TEST(CrossingBias, BoxCornerErrorIsWhatThePoseCovariancePredicts)
{
  // 10 phantoms a modality (build/bin/CurveFiducialCrossingBiasStudy runs 50 and more).
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  for (Modality modality : { Modality::CT, Modality::MR })
  {
    std::mt19937_64     rng(modality == Modality::CT ? 11 : 12);
    std::vector<double> ratios;
    for (int i = 0; i < 10; ++i)
    {
      const BiasStudyCase c = itk::testing::RandomCase(rng, modality, 500 + 31 * i);
      const auto          image = itk::testing::RenderCase(pattern, c);
      ratios.push_back(itk::testing::BoxRatio(itk::testing::SolveCase(image, pattern, true), c, pattern));
      if (!std::isfinite(ratios.back()))
      {
        itk::testing::SolveCase(image, pattern, false); // says whether it fails without the step too
      }
    }
    const double median = itk::testing::Median(ratios);
    const long   posed = std::count_if(ratios.begin(), ratios.end(), [](double r) { return std::isfinite(r); });
    std::cout << (modality == Modality::CT ? "CT" : "MR") << ": box-max TRE / predicted, median " << median << " ("
              << posed << " of 10 posed)\n";
    // Refusals by the verdict are its own (the same without the step); the study's 50 phantoms a
    // modality give 1.37 (CT) and 1.19 (MR) at the median, 1.91 and 1.61 without the step.
    EXPECT_GE(posed, 8);
    EXPECT_GE(median, 0.7);
    EXPECT_LE(median, 1.65);
  }
}
