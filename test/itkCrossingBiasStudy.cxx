/*=========================================================================
 *  CurveFiducialRegistration — the crossing-bias study at full size (a program, not a test):
 *    CurveFiducialCrossingBiasStudy [phantoms per modality, default 50] [seed]
 *  per modality, the median and worst of (largest error at the frame's box corners) / (largest
 *  predicted there) with the correction off and on; and on the exact CT phantom, each
 *  fiducial's centroid bias (slope along the axis, RMS) before and after.
 *=========================================================================*/
#include "itkCrossingBiasStudy.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <iostream>

namespace
{
using itk::testing::BiasStudyCase;
using Modality = itk::CurveFiducialPhantomGenerator::Modality;

void
ExactPhantom(const cfr::FiducialPattern & pattern, double sliceSpacing)
{
  BiasStudyCase c;
  c.noise = 0;
  c.spacing = cfr::Vector3(0.5, 0.5, sliceSpacing);
  c.size = { 150, 150, unsigned(90 / sliceSpacing) };
  c.imageFromDevice.R = itk::testing::TiltRoll(0.2, 0.7, 1.1);
  const itk::testing::BiasSlopes s = itk::testing::MeasureBiasSlopes(pattern, c);
  std::cout << "exact CT phantom, 0.5 x 0.5 x " << sliceSpacing << " mm, tilt 0.2 rad" << (s.ok ? "" : ": no pose")
            << "\n";
  for (std::size_t f = 0; s.ok && f < pattern.size(); ++f)
  {
    std::cout << "  " << pattern.GetFiducials()[f].name << ": slope " << s.before[f] << " -> " << s.after[f]
              << " mm per 10 mm, RMS offset " << s.rmsBefore[f] << " -> " << s.rmsAfter[f] << " mm (" << s.points[f]
              << " points)\n";
  }
}

void
StudyModality(const cfr::FiducialPattern & pattern, Modality modality, int phantoms, unsigned seed)
{
  std::mt19937_64     rng(seed);
  std::vector<double> off, on;
  double              seconds = 0;
  for (int i = 0; i < phantoms; ++i)
  {
    const BiasStudyCase c = itk::testing::RandomCase(rng, modality, seed + 31 * i);
    const auto          image = itk::testing::RenderCase(pattern, c);
    const auto          t0 = std::chrono::steady_clock::now();
    off.push_back(itk::testing::BoxRatio(itk::testing::SolveCase(image, pattern, false), c, pattern));
    const auto t1 = std::chrono::steady_clock::now();
    on.push_back(itk::testing::BoxRatio(itk::testing::SolveCase(image, pattern, true), c, pattern));
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count() -
               std::chrono::duration<double>(t1 - t0).count();
  }
  const auto worst = [](const std::vector<double> & v) {
    double w = 0;
    for (double x : v)
    {
      w = std::isfinite(x) ? std::max(w, x) : w;
    }
    return w;
  };
  const auto posed = [](const std::vector<double> & v) {
    return std::count_if(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
  };
  std::cout << (modality == Modality::CT ? "CT" : "MR") << ", " << phantoms << " phantoms (posed " << posed(off)
            << " -> " << posed(on) << "): box-max TRE / predicted, median " << itk::testing::Median(off) << " -> "
            << itk::testing::Median(on) << ", worst " << worst(off) << " -> " << worst(on)
            << "; the correction's extra solve " << 1000 * seconds / phantoms << " ms a phantom\n";
}
} // namespace

int
main(int argc, char * argv[])
{
  const int                  phantoms = argc > 1 ? std::atoi(argv[1]) : 50;
  const unsigned             seed = argc > 2 ? unsigned(std::atoi(argv[2])) : 7;
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  for (double slice : { 1.0, 2.0, 3.0 })
  {
    ExactPhantom(pattern, slice);
  }
  StudyModality(pattern, Modality::CT, phantoms, seed);
  StudyModality(pattern, Modality::MR, phantoms, seed + 1);
  return 0;
}
