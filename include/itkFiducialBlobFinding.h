/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialBlobFinding_h
#define itkFiducialBlobFinding_h

#include "itkFiducialSliceWorkspace.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

namespace itk
{
namespace CurveFiducialDetail
{
/** The top-hat's noise: median and 1.4826·MAD over the pixels not exactly zero (a masked-out
 * region does not count), exactly. The top-hat of whole numbers is whole numbers (differences
 * of pixel values): then counted, in one pass; else by radix selection. */
template <typename TPixel>
std::pair<double, double>
EstimateNoise(const TPixel * slice, std::size_t n, float topMax, bool wholeNumbers, SliceWorkspace<TPixel> & ws)
{
  const float * top = ws.top.data();
  if (wholeNumbers && topMax < 65536.0f)
  {
    return ws.ranks.WholeNumberMedianAndScale(
      top, n, std::uint32_t(topMax), [slice](std::size_t i) { return slice[i] != 0; });
  }
  ws.values.resize(n);
  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    ws.values[m] = top[i]; // kept only if the pixel is not zero: no branch
    m += slice[i] != 0;
  }
  return ws.ranks.MedianAndScale(ws.values.data(), m);
}

/** Components of the top-hat above `low` that peak above `seed`, each cut at half its own
 * peak, labelled in ws.blobs; returns their number. */
template <typename TPixel>
int
FindBlobs(std::size_t nx, std::size_t ny, double low, double seed, SliceWorkspace<TPixel> & ws)
{
  const auto &      top = ws.top;
  const std::size_t n = nx * ny;
  Reserve(ws.above, n);
  // Most of a slice is below `low`: blocks of pixels none of which is above a float at or
  // below `low` (a vectorised test) are skipped; the others are listed by the exact test.
  float lowFloat = float(low);
  if (double(lowFloat) > low)
  {
    lowFloat = std::nextafter(lowFloat, -std::numeric_limits<float>::infinity());
  }
  constexpr std::size_t block = 32;
  std::size_t           m = 0;
  for (std::size_t b = 0; b < n; b += block)
  {
    const std::size_t e = std::min(n, b + block);
    bool              any = false;
    for (std::size_t i = b; i < e; ++i)
    {
      any |= top[i] > lowFloat;
    }
    if (!any)
    {
      continue;
    }
    for (std::size_t i = b; i < e; ++i)
    {
      ws.above[m] = i; // kept only if above `low`: no branch
      m += top[i] > low;
    }
  }
  const int components = ws.components.Label(ws.above.data(), m, nx, ny);
  ws.peak.assign(std::size_t(components) + 1, 0.0f);
  for (std::size_t i : ws.components.Pixels())
  {
    ws.peak[ws.components[i]] = std::max(ws.peak[ws.components[i]], top[i]);
  }
  ws.seeds.clear();
  for (std::size_t i : ws.components.Pixels())
  {
    const float peak = ws.peak[ws.components[i]];
    if (peak > seed && top[i] >= 0.5f * peak)
    {
      ws.seeds.push_back(i);
    }
  }
  return ws.blobs.Label(ws.seeds.data(), ws.seeds.size(), nx, ny);
}
} // namespace CurveFiducialDetail
} // namespace itk

#endif
