/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialTopHat_h
#define itkFiducialTopHat_h

#include "itkFirstTouchMemory.h"

#include <algorithm>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <vector>

namespace itk
{
namespace CurveFiducialDetail
{
/** The detector's background removal on one slice (row-major, nx × ny): a white
 * top-hat by the union of a square and a square turned 45°, from separable running min/max
 * filters (van Herk/Gil–Werman: three comparisons per pixel whatever the window). Every
 * window is clipped to the slice: the extreme is over the pixels inside.
 *
 * The passes along rows run along each (contiguous) row. The passes across rows — columns
 * and both diagonals — run row by row over whole rows at once, so they read memory in order
 * and vectorise, where one line at a time would stride through the slice.
 *
 * The pixel type T is the slice's: float, or the stored integer type of a DICOM series
 * (short, unsigned short). Minima and maxima are exact in either, so the opening and the
 * top-hat hold the same values; 16-bit pixels are half the memory traffic and twice the
 * lanes per vector instruction of float. */

/** A per-pixel work buffer: large ones on 2 MiB pages, grown without zero fill (every pass
 * writes what it reads next). */
template <typename T>
using WorkBuffer = std::vector<T, FirstTouchAllocator<T>>;

/** Grows v to at least n elements; never shrinks it, so buffers shared by passes of different
 * sizes are not filled again. */
template <typename TVector>
inline void
Reserve(TVector & v, std::size_t n)
{
  if (v.size() < n)
  {
    v.resize(n);
  }
}

template <bool TMax, typename T>
inline T
Better(T a, T b)
{
  return TMax ? std::max(a, b) : std::min(a, b);
}

/** What no pixel beats: ±infinity, or the integer type's extremes. */
template <bool TMax, typename T>
constexpr T
Identity()
{
  using L = std::numeric_limits<T>;
  if constexpr (L::has_infinity)
  {
    return TMax ? -L::infinity() : L::infinity();
  }
  else
  {
    return TMax ? L::lowest() : L::max();
  }
}

/** dst = running extreme of `w` (odd) pixels centred on each pixel, along every row of src.
 * Per row, padded by w/2 pixels of `fill` each side, by doubling spans: after the pass of
 * span s each pixel holds the extreme of the s pixels from it, so the next pass (one
 * comparison with the pixel s further) gives 2s; a window of w is two overlapping spans of
 * the largest power of two s ≤ w. ⌊log₂ w⌋ + 1 passes over contiguous memory, each
 * vectorised; van Herk's prefix and suffix scans (three comparisons a pixel) are chains a
 * vector unit cannot run. */
template <bool TMax, typename T, typename TBuffer>
void
ExtremeAlongRows(const T * src, T * dst, std::size_t nx, std::size_t ny, int w, TBuffer & g, TBuffer & h)
{
  const std::size_t r = std::size_t(w / 2), length = nx + 2 * r;
  Reserve(g, length);
  Reserve(h, length);
  for (std::size_t y = 0; y < ny; ++y)
  {
    T * cur = g.data();
    T * next = h.data();
    std::fill(cur, cur + r, Identity<TMax, T>());
    std::copy(src + y * nx, src + (y + 1) * nx, cur + r);
    std::fill(cur + r + nx, cur + length, Identity<TMax, T>());
    std::size_t s = 1, valid = length; // cur[i] for i < valid: the extreme of padded [i, i + s)
    for (; 2 * s <= std::size_t(w); s *= 2)
    {
      valid -= s;
      const T * __restrict in = cur;
      T * __restrict out = next;
      for (std::size_t i = 0; i < valid; ++i)
      {
        out[i] = Better<TMax>(in[i], in[i + s]);
      }
      std::swap(cur, next);
    }
    const T * __restrict in = cur;
    T * __restrict out = dst + y * nx;
    const std::size_t second = std::size_t(w) - s; // [i, i + s) and [i + w − s, i + w): padded [i, i + w)
    for (std::size_t i = 0; i < nx; ++i)
    {
      out[i] = Better<TMax>(in[i], in[i + second]);
    }
  }
}

/** dst = running extreme of `w` (odd) pixels along the lines (x + dx t, y + t), dx ∈ {−1, 0, 1}
 * (columns for 0, the diagonals for ±1), centred on each pixel. Blocks of w padded rows:
 * g holds the extreme from its block's first row down to each pixel along its line, h from
 * each pixel down to its block's last row; a window of w rows is one h and one g. The output
 * rows of block b need h of block b and g of blocks b and b + 1 only, so g is kept for two
 * blocks and h for one (a few dozen rows, in cache) instead of for the whole slice. */
template <bool TMax, typename T, typename TBuffer>
void
ExtremeAcrossRows(const T * src, T * dst, std::size_t nx, std::size_t ny, int w, int dx, TBuffer & g, TBuffer & h)
{
  constexpr T       fill = Identity<TMax, T>();
  const std::size_t r = std::size_t(w / 2), block = std::size_t(w);
  const std::size_t pad = dx == 0 ? 0 : r; // a diagonal's window leaves the slice sideways
  const std::size_t width = nx + 2 * pad;  // padded columns
  Reserve(g, 2 * block * width);
  Reserve(h, block * width);
  // Row p of the padded slice: image row p − r, columns shifted by pad, `fill` outside.
  const auto load = [&](std::size_t p, T * row) {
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
  const auto combine = [&](T * row, const T * previous, int shift) {
    const std::size_t first = shift > 0 ? 1 : 0, last = shift < 0 ? width - 1 : width;
    for (std::size_t x = first; x < last; ++x)
    {
      row[x] = Better<TMax>(row[x], previous[x - shift]);
    }
  };
  const auto gRow = [&](std::size_t p) { return &g[(p % (2 * block)) * width]; }; // two blocks, in turn
  const auto fillG = [&](std::size_t b) {
    for (std::size_t p = b * block; p < (b + 1) * block; ++p)
    {
      load(p, gRow(p));
      if (p % block != 0)
      {
        combine(gRow(p), gRow(p - 1), dx);
      }
    }
  };
  // Pixel (x, y): its window runs from padded (x + pad − dx r, y) to (x + pad + dx r, y + 2r).
  const long back = long(pad) - dx * long(r), ahead = long(pad) + dx * long(r);
  fillG(0);
  for (std::size_t b = 0; b * block < ny; ++b)
  {
    fillG(b + 1); // y + 2r of an output row of block b lies in block b or b + 1
    const std::size_t b0 = b * block;
    for (std::size_t p = b0 + block; p-- > b0;)
    {
      load(p, &h[(p - b0) * width]);
      if (p % block != block - 1)
      {
        combine(&h[(p - b0) * width], &h[(p - b0 + 1) * width], -dx);
      }
    }
    for (std::size_t y = b0; y < std::min(ny, b0 + block); ++y)
    {
      const T * first = &h[(y - b0) * width] + back;
      const T * last = gRow(y + 2 * r) + ahead;
      T *       out = dst + y * nx;
      for (std::size_t x = 0; x < nx; ++x)
      {
        out[x] = Better<TMax>(first[x], last[x]);
      }
    }
  }
}

/** What the top-hat keeps from slice to slice: no allocation once the slice size is known.
 * The opening, the turned square's opening and a scratch slice share one block (Reserve):
 * three slices of 16-bit pixels fill the 2 MiB pages that one each would leave mostly empty. */
template <typename T>
struct TopHatBuffers
{
  TopHatBuffers() = default;
  TopHatBuffers(const TopHatBuffers &) = delete; // opening, turned, scratch point into planes
  TopHatBuffers &
  operator=(const TopHatBuffers &) = delete;

  /** Room for slices of n pixels. */
  void
  Reserve(std::size_t n)
  {
    if (planes.size() < 3 * n)
    {
      planes.resize(3 * n);
    }
    opening = planes.data();
    turned = opening + n;
    scratch = turned + n;
  }

  WorkBuffer<T> planes;
  T *           opening = nullptr; // the opening of the last slice (the local background)
  T *           turned = nullptr;
  T *           scratch = nullptr;
  WorkBuffer<T> g, h;
};

/** top = max(0, slice − opening), the opening being the larger of the openings by a wx × wy
 * rectangle and by a square of wd pixels along each diagonal (all odd): together they follow
 * a curved edge where the rectangle alone leaves slivers. buffers.opening keeps the opening
 * (the local background). Returns the largest value of top. For integer pixels top is the
 * difference in int, then as float: the same value as float arithmetic gives (exact below 2²⁴). */
template <typename T, typename TTop>
float
WhiteTopHat(const T * slice, std::size_t nx, std::size_t ny, int wx, int wy, int wd, TopHatBuffers<T> & buffers,
            TTop & top)
{
  const std::size_t n = nx * ny;
  buffers.Reserve(n);
  Reserve(top, n);
  T *    opening = buffers.opening;
  T *    turned = buffers.turned;
  T *    scratch = buffers.scratch;
  auto & g = buffers.g;
  auto & h = buffers.h;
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
  float * out = top.data();
  if constexpr (std::is_integral<T>::value)
  {
    int topMax = 0; // an integer maximum vectorises; a float one would not (NaN and −0 rules)
    for (std::size_t i = 0; i < n; ++i)
    {
      opening[i] = std::max(opening[i], turned[i]);
      const int t = std::max(0, int(slice[i]) - int(opening[i]));
      out[i] = float(t);
      topMax = std::max(topMax, t);
    }
    return float(topMax);
  }
  else
  {
    float topMax = 0;
    for (std::size_t i = 0; i < n; ++i)
    {
      opening[i] = std::max(opening[i], turned[i]);
      out[i] = std::max(0.0f, slice[i] - opening[i]);
      topMax = std::max(topMax, out[i]);
    }
    return topMax;
  }
}

} // namespace CurveFiducialDetail
} // namespace itk

#endif
