/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialSignalField_h
#define itkFiducialSignalField_h

#include "cfrGeometry.h"
#include "cfrOrientedBox.h"

#include <algorithm>
#include <cstddef>
#include <limits>

namespace itk
{
namespace CurveFiducialDetail
{
/** The smallest value of a slice and, per row, whether any pixel is above it. Reductions of
 * one row at a time in the slice's type: they vectorise, where a search for each pixel
 * above the minimum would branch on every one. */
template <typename TPixel>
TPixel
SliceMinimum(const TPixel * slice, std::size_t n)
{
  TPixel lowest = slice[0];
  for (std::size_t i = 1; i < n; ++i)
  {
    lowest = slice[i] < lowest ? slice[i] : lowest;
  }
  return lowest;
}

/** Where in a slice (nx × ny pixels, pixel spacing sx, sy, its first pixel at plane coordinates
 * first) a crossing could be found, in plane coordinates: the pixels with signal (above the
 * slice's minimum: a masked or blank slice has none, and then the field is empty), less `margin`
 * at the border (a blob cut by it is dropped). The box of the pixels above the minimum is
 * found from each row's maximum; only the rows that have such a pixel are searched, from
 * each end, and only up to the columns already reached. */
template <typename TPixel>
void
SignalField(const TPixel * slice, std::size_t nx, std::size_t ny, double sx, double sy, const cfr::Vector2 & first,
            double margin, cfr::Vector2 & fieldMin, cfr::Vector2 & fieldMax)
{
  const TPixel lowest = SliceMinimum(slice, nx * ny);
  std::size_t  i0 = nx, i1 = 0, j0 = ny, j1 = 0;
  bool         found = false;
  for (std::size_t j = 0; j < ny; ++j)
  {
    const TPixel * row = slice + j * nx;
    TPixel         highest = row[0];
    for (std::size_t i = 1; i < nx; ++i)
    {
      highest = row[i] > highest ? row[i] : highest;
    }
    if (!(highest > lowest))
    {
      continue;
    }
    found = true;
    j0 = std::min(j0, j);
    j1 = j;
    for (std::size_t i = 0; i < i0; ++i) // the first such pixel left of those found so far
    {
      if (row[i] > lowest)
      {
        i0 = i;
        break;
      }
    }
    for (std::size_t i = nx; i-- > i1;) // the last one right of them
    {
      if (row[i] > lowest)
      {
        i1 = i;
        break;
      }
    }
  }
  if (!found)
  {
    fieldMin = cfr::Vector2(1, 1);
    fieldMax = cfr::Vector2(0, 0); // empty
    return;
  }
  fieldMin = first + cfr::Vector2(i0 * sx + margin, j0 * sy + margin);
  fieldMax = first + cfr::Vector2(i1 * sx - margin, j1 * sy - margin);
}

/** The bounding rectangle, in `plane`'s coordinates, of the box's corners projected on it:
 * where the region of interest's shadow falls on a slice. */
inline void
BoxShadow(const cfr::OrientedBox & box, const cfr::ImagePlane & plane, cfr::Vector2 & lo, cfr::Vector2 & hi)
{
  lo = cfr::Vector2::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  for (int corner = 0; corner < 8; ++corner)
  {
    const cfr::Vector3 sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
    const cfr::Vector2 c = plane.ToPlane(box.center + box.axes * box.radius.cwiseProduct(sign));
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
}
} // namespace CurveFiducialDetail
} // namespace itk

#endif
