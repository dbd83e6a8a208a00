/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkResampledGridCheck.h"

#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialPixelTypes.h"
#include "itkDicomSeriesScan.h"

#include <cmath>
#include <cstdint>
#include <iomanip>
#include <sstream>

namespace itk
{
namespace
{
using Resampler = ResampleIntoRobotFrameImageFilter<CurveFiducialImageType>; // its limit, whatever the type

/** The most voxels of the grid at a spacing, and whether it fits. */
class GridMeasure
{
public:
  GridMeasure(const ImageBase<3> * input, const ResampledGridRequest & request)
    : m_Input(input)
    , m_Request(request)
  {
    const std::string & path = request.outputPath;
    m_WholeInMemory = path.size() < 5 || path.compare(path.size() - 5, 5, ".nrrd") != 0;
  }

  double
  Voxels(double spacing)
  {
    double n = 0;
    VisitCurveFiducialImage(m_Input, [&](const auto * image) {
      n = MostRobotFrameGridVoxels(image, m_Request.grid, spacing, m_Request.clipExtent);
      m_PixelBytes = sizeof(*image->GetBufferPointer());
    });
    return n;
  }

  std::string
  Shortfall(double voxels) const
  {
    return MemoryShortfall(static_cast<std::uint64_t>(voxels * m_PixelBytes));
  }

  bool
  Fits(double spacing)
  {
    const double n = this->Voxels(spacing);
    return n <= Resampler::MaximumNumberOfVoxels && (!m_WholeInMemory || this->Shortfall(n).empty());
  }

  // The smallest isotropic spacing that fits, to two digits, rounded up.
  double
  SmallestSpacingThatFits()
  {
    double lo = 1e-6, hi = 1e6;
    for (int i = 0; i < 100 && hi / lo > 1.001; ++i)
    {
      const double mid = std::sqrt(lo * hi);
      (this->Fits(mid) ? hi : lo) = mid;
    }
    const double unit = std::pow(10.0, std::floor(std::log10(hi)) - 1);
    return std::ceil(hi / unit) * unit;
  }

private:
  const ImageBase<3> *         m_Input;
  const ResampledGridRequest & m_Request;
  bool                         m_WholeInMemory = true;
  double                       m_PixelBytes = 0;
};
} // namespace

std::string
ResampledGridRefusal(const ImageBase<3> * input, const ResampledGridRequest & request)
{
  GridMeasure measure(input, request);
  if (measure.Fits(request.spacing))
  {
    return {};
  }
  const double       smallest = measure.SmallestSpacingThatFits();
  const double       voxels = measure.Voxels(request.spacing);
  std::ostringstream what;
  what << "--resampleSpacing " << request.spacing << " mm";
  if (request.spacing == 0)
  {
    what << " (the input's spacing)";
  }
  what << ": the volume resampled into robot coordinates (--resampleGrid " << request.gridName << ", --resampleRegion "
       << request.regionName << ") could need ";
  if (std::isfinite(voxels))
  {
    what << std::setprecision(3) << voxels << " voxels, whatever the pose; ";
  }
  else
  {
    what << "more voxels than can be counted; ";
  }
  if (voxels > Resampler::MaximumNumberOfVoxels)
  {
    what << "more than " << Resampler::MaximumNumberOfVoxels << " are refused";
  }
  else
  {
    what << request.outputPath << " is not .nrrd, so the whole grid is held in memory: " << measure.Shortfall(voxels);
  }
  what << "; give --resampleSpacing " << smallest << " or more"
       << (request.regionName == "input" ? ", or clip it with --resampleRegion frame" : "");
  return what.str();
}

} // namespace itk
