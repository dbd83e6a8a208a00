/*=========================================================================
 *  CurveFiducialRegistration — RankSelector: exactly the value nth_element gives, on data
 *  built to break a radix selection (ties, one bucket, signs, zeros, infinities, subnormals).
 *=========================================================================*/
#include "cfrRankSelection.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <random>

namespace
{
float
NthElement(std::vector<float> v, std::size_t k)
{
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(k), v.end());
  return v[k];
}

/** Same bits, or both zero (nth_element may return either zero where +0 and −0 tie). */
::testing::AssertionResult
SameValue(float a, float b)
{
  if ((a == 0 && b == 0) || std::memcmp(&a, &b, sizeof a) == 0)
  {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << a << " != " << b;
}

/** Every rank of small sets, a few ranks of large ones, against nth_element. */
void
ExpectSameRanks(const std::vector<float> & v, const std::string & what)
{
  cfr::RankSelector selector;
  const std::size_t n = v.size();
  const std::size_t step = n <= 64 ? 1 : n / 17;
  for (std::size_t k = 0; k < n; k += step)
  {
    EXPECT_TRUE(SameValue(selector.Select(v.data(), n, k), NthElement(v, k))) << what << ", n " << n << ", k " << k;
  }
  EXPECT_TRUE(SameValue(selector.Select(v.data(), n, n - 1), NthElement(v, n - 1))) << what << ", the largest";
}
} // namespace

TEST(RankSelector, AgreesWithNthElementOnAdversarialData)
{
  std::mt19937                          rng(12);
  std::normal_distribution<float>       normal(0.0f, 20.0f);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  const float                           inf = std::numeric_limits<float>::infinity();
  const float                           tiny = std::numeric_limits<float>::denorm_min();
  for (std::size_t n : { 1, 2, 3, 4, 7, 64, 1000, 100001 })
  {
    std::vector<float> noise(n), ties(n), bucket(n), zeros(n), mixed(n), extremes(n);
    for (std::size_t i = 0; i < n; ++i)
    {
      noise[i] = std::abs(normal(rng));
      ties[i] = float(rng() % 3);                            // three values only
      bucket[i] = 1.0f + unit(rng) / 256;                    // all in one top-16-bit bucket
      zeros[i] = rng() % 3 ? 0.0f : std::abs(normal(rng));   // mostly zeros: the median is 0
      mixed[i] = normal(rng) * (rng() % 2 ? 1e-30f : 1e30f); // both signs, far exponents
      const float special[] = { -inf, inf, -0.0f, 0.0f, tiny, -tiny, 1.0f, -1.0f };
      extremes[i] = special[rng() % 8];
    }
    ExpectSameRanks(noise, "|noise|");
    ExpectSameRanks(ties, "three values");
    ExpectSameRanks(bucket, "one bucket");
    ExpectSameRanks(zeros, "mostly zeros");
    ExpectSameRanks(mixed, "both signs");
    ExpectSameRanks(extremes, "infinities, signed zeros, subnormals");
  }
}

TEST(RankSelector, MedianAndScaleIsTheExactMedianAndMad)
{
  std::mt19937                    rng(5);
  std::normal_distribution<float> normal(3.0f, 2.0f);
  cfr::RankSelector               selector;
  for (std::size_t n : { 1, 2, 5, 10, 4096, 65537 })
  {
    std::vector<float> v(n);
    for (float & x : v)
    {
      x = normal(rng);
    }
    const auto         robust = selector.MedianAndScale(v.data(), n);
    const float        median = NthElement(v, n / 2);
    std::vector<float> deviation(v);
    for (float & x : deviation)
    {
      x = std::abs(x - median);
    }
    EXPECT_EQ(robust.first, double(median)) << n;
    EXPECT_EQ(robust.second, 1.4826 * double(NthElement(deviation, n / 2))) << n;
  }
  EXPECT_EQ(selector.MedianAndScale(nullptr, 0), std::make_pair(0.0, 0.0));
  // The input is left as it was (the detector reads it again).
  std::vector<float> v = { 5, 1, 4, 2, 3 };
  selector.MedianAndScale(v.data(), v.size());
  EXPECT_EQ(v, (std::vector<float>{ 5, 1, 4, 2, 3 }));
}

TEST(RankSelector, WholeNumbersAreCountedToTheSameMedianAndMad)
{
  std::mt19937      rng(8);
  cfr::RankSelector selector;
  for (std::size_t n : { 1, 2, 3, 10, 1001, 70000 })
  {
    for (std::uint32_t range : { 1u, 2u, 7u, 300u, 5000u, 65536u })
    {
      std::vector<float> v(n);
      std::vector<bool>  keep(n);
      std::vector<float> kept;
      for (std::size_t i = 0; i < n; ++i)
      {
        // Skewed toward small values, as a top-hat is; now and then the largest.
        v[i] = float(rng() % 50 == 0 ? range - 1 : (rng() % range) * (rng() % 2));
        keep[i] = n < 3 || rng() % 4 != 0;
        if (keep[i])
        {
          kept.push_back(v[i]);
        }
      }
      const auto counted =
        selector.WholeNumberMedianAndScale(v.data(), n, range - 1, [&](std::size_t i) { return keep[i]; });
      const float        median = NthElement(kept, kept.size() / 2);
      std::vector<float> deviation(kept);
      for (float & x : deviation)
      {
        x = std::abs(x - median);
      }
      EXPECT_EQ(counted.first, double(median)) << n << " " << range;
      EXPECT_EQ(counted.second, 1.4826 * double(NthElement(deviation, kept.size() / 2))) << n << " " << range;
      EXPECT_EQ(counted, selector.MedianAndScale(kept.data(), kept.size())) << n << " " << range;
    }
  }
  // Nothing kept: no noise, as for no values.
  const std::vector<float> v = { 3, 1, 2 };
  EXPECT_EQ(selector.WholeNumberMedianAndScale(v.data(), 3, 3, [](std::size_t) { return false; }),
            std::make_pair(0.0, 0.0));
}
