/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialBlobMeasures_h
#define itkFiducialBlobMeasures_h

#include "itkFiducialCandidateSet.h"
#include "itkFiducialDetectionLimits.h"
#include "itkFiducialSparseLabels.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

namespace itk
{
namespace CurveFiducialDetail
{
/** A blob's extent and intensities, then its partial-volume-weighted moments (mm). */
struct BlobMoments
{
  double w = 0, x = 0, y = 0, xx = 0, xy = 0, yy = 0, intensity = 0, peak = 0,
         plateau = -std::numeric_limits<double>::infinity();
  int pixels = 0;
  int x0 = std::numeric_limits<int>::max(), x1 = -1, y0 = std::numeric_limits<int>::max(), y1 = -1;
};

/** How far (pixels) a blob is grown for its centroid, so the partial-volume rim counts. */
constexpr int BlobGrowth = 2;

/** Each blob's (labels 1..blobs, in an nx-wide slice) pixel extent, summed intensity, peak
 * top-hat, brightest pixel (the plateau) and pixel count; entry 0 is unused. */
template <typename TPixel>
std::vector<BlobMoments>
BlobExtents(const TPixel * slice, const WorkBuffer<float> & top, const SparseLabels & labels, int blobs, std::size_t nx)
{
  std::vector<BlobMoments> m(std::size_t(blobs) + 1);
  for (std::size_t i : labels.Pixels())
  {
    BlobMoments & a = m[labels[i]];
    const int     x = int(i % nx), y = int(i / nx);
    a.x0 = std::min(a.x0, x);
    a.x1 = std::max(a.x1, x);
    a.y0 = std::min(a.y0, y);
    a.y1 = std::max(a.y1, y);
    a.intensity += slice[i];
    a.peak = std::max(a.peak, double(top[i]));
    a.plateau = std::max(a.plateau, double(slice[i]));
    ++a.pixels;
  }
  return m;
}

/** Whether the blob, grown, reaches past the border of an nx × ny slice: its centroid would be
 * pulled inward, so it is no crossing. (At the border of a region of interest's rectangle the
 * margin puts it outside the region.) */
inline bool
CutByBorder(const BlobMoments & a, std::size_t nx, std::size_t ny)
{
  return a.x0 - BlobGrowth < 0 || a.y0 - BlobGrowth < 0 || a.x1 + BlobGrowth >= int(nx) || a.y1 + BlobGrowth >= int(ny);
}

/** Whether pixel (x, y) is in blob b grown by BlobGrowth: of the blob, or within BlobGrowth of
 * it and of the same low-threshold component or below it, but of no other blob. */
inline bool
InGrownBlob(const SparseLabels & labels, int b, int x, int y, std::size_t nx, std::size_t ny)
{
  const std::size_t i = std::size_t(y) * nx + std::size_t(x);
  if (labels[i] && labels[i] != b)
  {
    return false;
  }
  bool near = labels[i] == b;
  for (int dy = -BlobGrowth; dy <= BlobGrowth && !near; ++dy)
  {
    for (int dx = -BlobGrowth; dx <= BlobGrowth && !near; ++dx)
    {
      const int xx = x + dx, yy = y + dy;
      near = xx >= 0 && yy >= 0 && xx < int(nx) && yy < int(ny) && labels[std::size_t(yy) * nx + xx] == b;
    }
  }
  return near;
}

/** Adds to a.w and a's moments the grown blob b's pixels, each weighed by the fraction of it
 * the tube fills: (I − background) / (plateau − background), the background being the opening
 * plus the top-hat's median. Unlike the top-hat itself the fraction does not depend on what
 * lies behind the tube (plastic on one side, air on the other); in noise the opening lies below
 * the local mean by about the top-hat's median, so added back, the background pixels around a
 * blob weigh nothing on average. Positions in mm along the rows and columns (spacing sx, sy). */
template <typename TPixel>
void
AccumulateTubeFractions(const TPixel * slice, const TPixel * opening, double noiseMedian, const SparseLabels & labels,
                        int b, std::size_t nx, std::size_t ny, double sx, double sy, BlobMoments & a)
{
  for (int y = a.y0 - BlobGrowth; y <= a.y1 + BlobGrowth; ++y)
  {
    for (int x = a.x0 - BlobGrowth; x <= a.x1 + BlobGrowth; ++x)
    {
      if (!InGrownBlob(labels, b, x, y, nx, ny))
      {
        continue;
      }
      const std::size_t i = std::size_t(y) * nx + std::size_t(x);
      const double      background = opening[i] + noiseMedian;
      const double      contrast = a.plateau - background;
      const double      w = contrast > 0 ? std::min(1.0, std::max(0.0, (slice[i] - background) / contrast)) : 0.0;
      const double      px = x * sx, py = y * sy;
      a.w += w;
      a.x += w * px;
      a.y += w * py;
      a.xx += w * px * px;
      a.xy += w * px * py;
      a.yy += w * py * py;
    }
  }
}

/** The candidate a weighted blob makes (area, roundness, mean intensity; not its position) and
 * its centroid (cx, cy: mm from the searched rectangle's first pixel); false if it has no
 * weight or fails the size and shape limits. For a straight tube the slab between the
 * slice's faces is centrally symmetric about the crossing of the centre line with the
 * mid-plane, so this centroid is that crossing however thick the slice and tilted the tube. */
inline bool
MeasureShape(const BlobMoments & a, const DetectionLimits & limits, FiducialCandidate & c, double & cx, double & cy)
{
  if (!(a.w > 0))
  {
    return false;
  }
  cx = a.x / a.w;
  cy = a.y / a.w;
  const double vxx = a.xx / a.w - cx * cx, vyy = a.yy / a.w - cy * cy, vxy = a.xy / a.w - cx * cy;
  const double tr = 0.5 * (vxx + vyy), det = std::sqrt(std::max(0.0, 0.25 * (vxx - vyy) * (vxx - vyy) + vxy * vxy));
  const double lmax = tr + det, lmin = std::max(0.0, tr - det);
  c.area = a.w * limits.sx * limits.sy;
  c.roundness = lmax > 0 ? std::sqrt(lmin / lmax) : 0.0;
  c.meanIntensity = a.intensity / a.pixels;
  const double width = 4 * std::sqrt(lmin); // the diameter of a uniform disc of that variance
  return !(c.area < limits.minArea || c.area > limits.maxArea || width < limits.minWidth || width > limits.maxWidth ||
           c.roundness < limits.minRoundness);
}

/** Faint blobs beside bright markers are partial-volume ends, noise or small vessels: a
 * marker's contrast is at least 30% of the brightest tube-shaped blob's in its slice. */
inline void
DropFaintCandidates(std::vector<FiducialCandidate> & candidates, const std::vector<double> & peaks)
{
  const double                   brightest = peaks.empty() ? 0.0 : *std::max_element(peaks.begin(), peaks.end());
  std::vector<FiducialCandidate> kept;
  for (std::size_t i = 0; i < candidates.size(); ++i)
  {
    if (peaks[i] >= 0.3 * brightest)
    {
      kept.push_back(candidates[i]);
    }
  }
  candidates.swap(kept);
}
} // namespace CurveFiducialDetail
} // namespace itk

#endif
