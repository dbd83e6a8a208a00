/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialDetectionLimits_h
#define itkFiducialDetectionLimits_h

#include "cfrOrientedBox.h"

#include "itkContinuousIndex.h"
#include "itkIntTypes.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace itk
{
namespace CurveFiducialDetail
{
/** Per image: the top-hat's windows (odd pixel counts), the size and shape limits of a tube's
 * cross-section (see the class documentation), and the part of the image searched. */
struct DetectionLimits
{
  double sx = 0, sy = 0, s = 0, d = 0; // pixel spacing, the larger one, the tube diameter (mm)
  int    wx = 1, wy = 1, wd = 1;       // the square along rows, across rows, along the diagonals
  double minArea = 0, maxArea = 0, minWidth = 0, maxWidth = 0, minRoundness = 0;
  // The rectangle of each slice searched (offsets from the buffered region's corner, size) and
  // the slices searched (image indices): all of them, or what a region of interest reaches.
  std::size_t    x0 = 0, y0 = 0, nx = 0, ny = 0;
  IndexValueType kFirst = 0, kLast = -1;
};

inline DetectionLimits
MakeDetectionLimits(double sx, double sy, double d, double thickness, double maximumTiltDegrees)
{
  DetectionLimits l;
  l.sx = sx;
  l.sy = sy;
  l.s = std::max(sx, sy);
  l.d = d;
  const double W = 1.75 * d + l.s; // a side no tube section can hold
  l.wx = 2 * int(std::ceil(0.5 * W / sx)) + 1;
  l.wy = 2 * int(std::ceil(0.5 * W / sy)) + 1;
  l.wd = 2 * int(std::ceil(0.5 * W / (std::sqrt(sx * sx + sy * sy)))) + 1;
  const double area0 = 0.25 * M_PI * d * d;
  const double tilt = maximumTiltDegrees * M_PI / 180.0;
  l.maxArea = 1.5 * (area0 / std::cos(tilt) + d * thickness * std::tan(tilt)) + M_PI * d * l.s;
  l.minArea = 0.25 * area0;
  l.minWidth = 0.4 * d;
  l.maxWidth = 1.75 * d + 2 * l.s;
  l.minRoundness = 1.0 / (1.0 / std::cos(tilt) + thickness * std::tan(tilt) / d + 1.0);
  return l;
}

/** The bounds, in continuous index coordinates of `image`, of the box's corners: they hold
 * every point of the box (an index is an affine function of the point). */
template <typename TImage>
void
BoxIndexBounds(const TImage * image, const cfr::OrientedBox & box, double lo[3], double hi[3])
{
  std::fill(lo, lo + 3, std::numeric_limits<double>::infinity());
  std::fill(hi, hi + 3, -std::numeric_limits<double>::infinity());
  for (int corner = 0; corner < 8; ++corner)
  {
    const cfr::Vector3         sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
    const cfr::Vector3         c = box.center + box.axes * sign.cwiseProduct(box.radius);
    typename TImage::PointType p;
    for (unsigned d = 0; d < 3; ++d)
    {
      p[d] = c[d];
    }
    ContinuousIndex<double, 3> ci;
    image->TransformPhysicalPointToContinuousIndex(p, ci);
    for (unsigned d = 0; d < 3; ++d)
    {
      lo[d] = std::min(lo[d], ci[d]);
      hi[d] = std::max(hi[d], ci[d]);
    }
  }
}

/** Sets the slices and the rectangle of each slice `limits` searches: the whole buffered
 * region of `image`, or (`box` not null) what that region of interest reaches, its
 * bounding rectangle grown by a margin that keeps each blob inside it as on the whole slice. */
template <typename TImage>
void
ChooseSearchedPart(const TImage * image, const cfr::OrientedBox * box, double tubeDiameter, double maximumTiltDegrees,
                   double thickness, DetectionLimits & limits)
{
  const auto region = image->GetBufferedRegion();
  limits.x0 = limits.y0 = 0;
  limits.nx = region.GetSize()[0];
  limits.ny = region.GetSize()[1];
  limits.kFirst = region.GetIndex()[2];
  limits.kLast = region.GetIndex()[2] + IndexValueType(region.GetSize()[2]) - 1;
  if (!box)
  {
    return;
  }
  double lo[3], hi[3];
  BoxIndexBounds(image, *box, lo, hi);
  // A candidate's centroid lies in its slice's plane: only the slices the region reaches.
  limits.kFirst = std::max(limits.kFirst, IndexValueType(std::ceil(lo[2] - 1e-9)));
  limits.kLast = std::min(limits.kLast, IndexValueType(std::floor(hi[2] + 1e-9)));
  // In-plane, a margin such that a blob whose centroid is inside keeps all its pixels and
  // their top-hat (the opening reaches 2·W), as on the whole slice: twice the square, a tube
  // section's largest extent at the largest tilt, two pixels.
  const double W = 1.75 * tubeDiameter + limits.s;
  const double tilt = maximumTiltDegrees * M_PI / 180.0;
  const double margin = 2 * W + tubeDiameter / std::cos(tilt) + thickness * std::tan(tilt) + 2 * limits.s;
  const double spacing[2] = { limits.sx, limits.sy };
  std::size_t  first[2], last[2];
  for (unsigned d = 0; d < 2; ++d)
  {
    const double size = double(region.GetSize()[d]), start = double(region.GetIndex()[d]);
    first[d] = std::size_t(std::clamp(std::floor(lo[d] - margin / spacing[d] - start), 0.0, size));
    last[d] = std::size_t(std::clamp(std::ceil(hi[d] + margin / spacing[d] - start) + 1, 0.0, size));
  }
  if (first[0] >= last[0] || first[1] >= last[1])
  {
    limits.kLast = limits.kFirst - 1; // the region misses the image
    return;
  }
  limits.x0 = first[0];
  limits.y0 = first[1];
  limits.nx = last[0] - first[0];
  limits.ny = last[1] - first[1];
}
} // namespace CurveFiducialDetail
} // namespace itk

#endif
