/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRankSelection_h
#define cfrRankSelection_h

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

namespace cfr
{
/** \class RankSelector
 * \brief The k-th smallest of n floats, exactly the value std::nth_element would put at k,
 * without reordering or sorting them: a radix selection on their bit patterns.
 *
 * A float's bits, with the sign bit flipped for positives and every bit flipped for
 * negatives, order as the floats do. One pass counts the values by their top 16 bits (sign,
 * exponent, 7 bits of mantissa: buckets 1/128 of an octave wide); a second copies out the
 * bucket that holds rank k; counting that bucket by the low 16 bits gives the k-th key, so
 * the value, exactly. No comparison depends on the data's order (nth_element's partitions
 * mispredict about every other branch on noise), and the cost is bounded whatever the data:
 * for image noise the bucket holds a few per cent of the values, at worst (all within 1/128
 * of an octave, e.g. mostly zeros) all of them. The counts and the copy are kept between
 * calls. NaN has no rank: not allowed; n < 2³².
 * \ingroup CurveFiducialRegistration
 */
class RankSelector
{
public:
  /** The k-th smallest (0-based, k < n) of transform(values[i]), i < n. */
  template <typename TTransform>
  float
  Select(const float * values, std::size_t n, std::size_t k, TTransform transform)
  {
    m_Count.assign(std::size_t(1) << 16, 0);
    for (std::size_t i = 0; i < n; ++i)
    {
      ++m_Count[Key(transform(values[i])) >> 16];
    }
    std::uint32_t bucket = 0;
    while (k >= m_Count[bucket])
    {
      k -= m_Count[bucket++];
    }
    // Copied out without a branch: each value written, the end advanced only for the bucket's.
    if (m_Bucket.size() < n)
    {
      m_Bucket.resize(n);
    }
    std::size_t m = 0;
    for (std::size_t i = 0; i < n; ++i)
    {
      const float v = transform(values[i]);
      m_Bucket[m] = v;
      m += Key(v) >> 16 == bucket;
    }
    // The low 16 bits within that bucket: the k-th key, hence the value, exactly.
    m_Count.assign(std::size_t(1) << 16, 0);
    for (std::size_t i = 0; i < m; ++i)
    {
      ++m_Count[Key(m_Bucket[i]) & 0xffffu];
    }
    std::uint32_t low = 0;
    while (k >= m_Count[low])
    {
      k -= m_Count[low++];
    }
    return FromKey((bucket << 16) | low);
  }

  /** The k-th smallest of values[i], i < n. */
  float
  Select(const float * values, std::size_t n, std::size_t k)
  {
    return Select(values, n, k, [](float v) { return v; });
  }

  /** Median (the value of rank n/2) and 1.4826 × the median absolute deviation from it, as
   * a robust location and scale; {0, 0} for no values. */
  std::pair<double, double>
  MedianAndScale(const float * values, std::size_t n)
  {
    if (n == 0)
    {
      return { 0.0, 0.0 };
    }
    const float median = Select(values, n, n / 2);
    const float mad = Select(values, n, n / 2, [median](float v) { return std::abs(v - median); });
    return { double(median), 1.4826 * double(mad) };
  }

  /** MedianAndScale, exactly, of the values i < n with keep(i), for values the caller knows
   * to be whole numbers in [0, largest] — the top-hat of an integer image —: one pass counts
   * them, and both figures are read off the counts (deviations from a whole median are whole,
   * and deviation d is taken by the values median ± d). */
  template <typename TKeep>
  std::pair<double, double>
  WholeNumberMedianAndScale(const float * values, std::size_t n, std::uint32_t largest, TKeep keep)
  {
    // Four interleaved counts, summed after: runs of equal values (the top-hat's zeros) would
    // otherwise make each increment wait for the previous one's store.
    const std::size_t bins = std::size_t(largest) + 1;
    m_Count.assign(4 * bins, 0);
    std::uint32_t * const count[4] = { &m_Count[0], &m_Count[bins], &m_Count[2 * bins], &m_Count[3 * bins] };
    const std::size_t     whole = n - n % 4;
    std::size_t           i = 0;
    for (; i < whole; i += 4)
    {
      for (std::size_t j = 0; j < 4; ++j)
      {
        count[j][std::uint32_t(values[i + j])] += keep(i + j);
      }
    }
    for (; i < n; ++i)
    {
      count[0][std::uint32_t(values[i])] += keep(i);
    }
    std::size_t kept = 0;
    for (std::size_t v = 0; v < bins; ++v)
    {
      m_Count[v] += m_Count[bins + v] + m_Count[2 * bins + v] + m_Count[3 * bins + v];
      kept += m_Count[v];
    }
    if (kept == 0)
    {
      return { 0.0, 0.0 };
    }
    std::size_t   rank = kept / 2;
    std::uint32_t median = 0;
    while (rank >= m_Count[median])
    {
      rank -= m_Count[median++];
    }
    std::size_t below = 0, d = 0; // below: the deviations smaller than d
    for (;; ++d)
    {
      const std::size_t at =
        d == 0 ? m_Count[median]
               : (d <= median ? m_Count[median - d] : 0) + (median + d <= largest ? m_Count[median + d] : 0);
      if (kept / 2 < below + at)
      {
        break;
      }
      below += at;
    }
    return { double(median), 1.4826 * double(d) };
  }

private:
  static std::uint32_t
  Key(float v)
  {
    std::uint32_t u;
    std::memcpy(&u, &v, sizeof u);
    // Negatives: every bit flipped; positives: the sign bit set. Branch-free.
    return u ^ (std::uint32_t(std::int32_t(u) >> 31) | 0x80000000u);
  }

  static float
  FromKey(std::uint32_t key)
  {
    const std::uint32_t u = (key & 0x80000000u) ? (key & 0x7fffffffu) : ~key;
    float               v;
    std::memcpy(&v, &u, sizeof v);
    return v;
  }

  std::vector<std::uint32_t> m_Count;
  std::vector<float>         m_Bucket;
};

} // namespace cfr

#endif
