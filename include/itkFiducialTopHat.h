/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialTopHat_h
#define itkFiducialTopHat_h

#include <algorithm>
#include <cstddef>
#include <limits>
#include <vector>

namespace itk
{
namespace CurveFiducialDetail
{
/** The detector's background removal on one slice (float pixels, row-major, nx × ny): a white
 * top-hat by the union of a square and a square turned 45°, from separable running min/max
 * filters (van Herk/Gil–Werman: three comparisons per pixel whatever the window). Every
 * window is clipped to the slice: the extreme is over the pixels inside.
 *
 * The passes along rows run along each (contiguous) row. The passes across rows — columns
 * and both diagonals — run row by row over whole rows at once, so they read memory in order
 * and vectorise, where one line at a time would stride through the slice. */

/** Grows v to at least n elements; never shrinks it, so buffers shared by passes of different
 * sizes are not zero-filled again. */
inline void
Reserve(std::vector<float> & v, std::size_t n)
{
  if (v.size() < n)
  {
    v.resize(n);
  }
}

template <bool TMax>
inline float
Better(float a, float b)
{
  return TMax ? std::max(a, b) : std::min(a, b);
}

template <bool TMax>
constexpr float
Identity()
{
  return TMax ? -std::numeric_limits<float>::infinity() : std::numeric_limits<float>::infinity();
}

/** dst = running extreme of `w` (odd) pixels centred on each pixel, along every row of src.
 * Per row, in blocks of w padded pixels: the prefix extreme from each block's start and the
 * suffix extreme to its end, the two scans interleaved (independent chains); a window of w
 * pixels is one suffix and one prefix. */
template <bool TMax>
void
ExtremeAlongRows(const float * src, float * dst, std::size_t nx, std::size_t ny, int w, std::vector<float> & g, std::vector<float> & h)
{
  const std::size_t r = std::size_t(w / 2), mm = (nx + 2 * r + w - 1) / w * w; // padded, whole blocks
  Reserve(g, 2 * mm);
  Reserve(h, mm);
  float * padded = g.data();    // the row, `fill` outside
  float * prefix = g.data() + mm;
  float * suffix = h.data();
  std::fill(padded, padded + r, Identity<TMax>());
  std::fill(padded + r + nx, padded + mm, Identity<TMax>());
  for (std::size_t y = 0; y < ny; ++y)
  {
    std::copy(src + y * nx, src + (y + 1) * nx, padded + r);
    for (std::size_t b = 0; b < mm; b += w)
    {
      const std::size_t e = b + w - 1;
      float             forward = prefix[b] = padded[b];
      float             backward = suffix[e] = padded[e];
      for (std::size_t j = 1; j < std::size_t(w); ++j)
      {
        prefix[b + j] = forward = Better<TMax>(padded[b + j], forward);
        suffix[e - j] = backward = Better<TMax>(padded[e - j], backward);
      }
    }
    float * out = dst + y * nx;
    for (std::size_t i = 0; i < nx; ++i)
    {
      out[i] = Better<TMax>(suffix[i], prefix[i + 2 * r]); // the window [i − r, i + r]
    }
  }
}

/** dst = running extreme of `w` (odd) pixels along the lines (x + dx t, y + t), dx ∈ {−1, 0, 1}
 * (columns for 0, the diagonals for ±1), centred on each pixel. Blocks of w padded rows:
 * g holds the extreme from its block's first row down to each pixel along its line, h from
 * each pixel down to its block's last row; a window of w rows is one h and one g. */
template <bool TMax>
void
ExtremeAcrossRows(const float *        src,
                  float *              dst,
                  std::size_t          nx,
                  std::size_t          ny,
                  int                  w,
                  int                  dx,
                  std::vector<float> & g,
                  std::vector<float> & h)
{
  constexpr float   fill = Identity<TMax>();
  const std::size_t r = std::size_t(w / 2);
  const std::size_t pad = dx == 0 ? 0 : r;                  // a diagonal's window leaves the slice sideways
  const std::size_t width = nx + 2 * pad;                   // padded columns
  const std::size_t rows = (ny + 2 * r + w - 1) / w * w;    // padded rows r above, ≥ r below, whole blocks
  Reserve(g, rows * width);
  Reserve(h, rows * width);
  // Row p of the padded slice: image row p − r, columns shifted by pad, `fill` outside.
  const auto load = [&](std::size_t p, float * row) {
    if (p < r || p >= ny + r)
    {
      std::fill(row, row + width, fill);
      return;
    }
    std::fill(row, row + pad, fill);
    std::copy(src + (p - r) * nx, src + (p - r + 1) * nx, row + pad);
    std::fill(row + pad + nx, row + width, fill);
  };
  // row[x] = Better(row[x], previous[x − shift]); outside the padded row the line has left the slice.
  const auto combine = [&](float * row, const float * previous, int shift) {
    const std::size_t first = shift > 0 ? 1 : 0, last = shift < 0 ? width - 1 : width;
    for (std::size_t x = first; x < last; ++x)
    {
      row[x] = Better<TMax>(row[x], previous[x - shift]);
    }
  };
  for (std::size_t p = 0; p < rows; ++p)
  {
    load(p, &g[p * width]);
    if (p % w != 0)
    {
      combine(&g[p * width], &g[(p - 1) * width], dx);
    }
  }
  for (std::size_t p = rows; p-- > 0;)
  {
    load(p, &h[p * width]);
    if (p % w != std::size_t(w - 1))
    {
      combine(&h[p * width], &h[(p + 1) * width], -dx);
    }
  }
  // Pixel (x, y): its window runs from padded (x + pad − dx r, y) to (x + pad + dx r, y + 2r).
  const long back = long(pad) - dx * long(r), ahead = long(pad) + dx * long(r);
  for (std::size_t y = 0; y < ny; ++y)
  {
    const float * first = &h[y * width] + back;
    const float * last = &g[(y + 2 * r) * width] + ahead;
    float *       out = dst + y * nx;
    for (std::size_t x = 0; x < nx; ++x)
    {
      out[x] = Better<TMax>(first[x], last[x]);
    }
  }
}

/** What the top-hat keeps from slice to slice: no allocation once the slice size is known. */
struct TopHatBuffers
{
  std::vector<float> opening, turned, scratch, g, h;
};

/** top = max(0, slice − opening), the opening being the larger of the openings by a wx × wy
 * rectangle and by a square of wd pixels along each diagonal (all odd): together they follow
 * a curved edge where the rectangle alone leaves slivers. buffers.opening keeps the opening
 * (the local background). Returns the largest value of top. */
inline float
WhiteTopHat(const float * slice, std::size_t nx, std::size_t ny, int wx, int wy, int wd, TopHatBuffers & buffers,
            std::vector<float> & top)
{
  const std::size_t n = nx * ny;
  Reserve(buffers.opening, n);
  Reserve(buffers.turned, n);
  Reserve(buffers.scratch, n);
  Reserve(top, n);
  float * opening = buffers.opening.data();
  float * turned = buffers.turned.data();
  float * scratch = buffers.scratch.data();
  auto &  g = buffers.g;
  auto &  h = buffers.h;
  // The rectangle: erosion then dilation, each along rows and across them.
  ExtremeAlongRows<false>(slice, scratch, nx, ny, wx, g, h);
  ExtremeAcrossRows<false>(scratch, opening, nx, ny, wy, 0, g, h);
  ExtremeAcrossRows<true>(opening, scratch, nx, ny, wy, 0, g, h);
  ExtremeAlongRows<true>(scratch, opening, nx, ny, wx, g, h);
  // The turned square: along both diagonals.
  ExtremeAcrossRows<false>(slice, scratch, nx, ny, wd, 1, g, h);
  ExtremeAcrossRows<false>(scratch, turned, nx, ny, wd, -1, g, h);
  ExtremeAcrossRows<true>(turned, scratch, nx, ny, wd, 1, g, h);
  ExtremeAcrossRows<true>(scratch, turned, nx, ny, wd, -1, g, h);
  float topMax = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    opening[i] = std::max(opening[i], turned[i]);
    top[i] = std::max(0.0f, slice[i] - opening[i]);
    topMax = std::max(topMax, top[i]);
  }
  return topMax;
}

} // namespace CurveFiducialDetail
} // namespace itk

#endif
