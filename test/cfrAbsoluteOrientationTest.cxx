/*=========================================================================
 *  Tests of Horn's absolute orientation.
 *=========================================================================*/
#include "cfrAbsoluteOrientation.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

namespace cfr
{
namespace
{
// A point of three draws of `dist` (in the order of testing::Draws).
template <class Distribution>
Vector3
Point(Distribution & dist, std::mt19937_64 & rng)
{
  const std::array<double, 3> d = testing::Draws<3>(dist, rng);
  return Vector3(d[0], d[1], d[2]);
}

RigidTransform
RandomTransform(std::mt19937_64 & rng)
{
  std::uniform_real_distribution<double> u(-50, 50);
  RigidTransform                         t;
  t.R = testing::RandomRotation(rng);
  t.b = Point(u, rng);
  return t;
}

TEST(AbsoluteOrientation, RecoversGeneralTransforms)
{
  std::mt19937_64                        rng(1);
  std::uniform_real_distribution<double> u(-40, 40);
  for (int trial = 0; trial < 200; ++trial)
  {
    const RigidTransform truth = RandomTransform(rng);
    std::vector<Vector3> from, to;
    for (int i = 0; i < 3 + trial % 8; ++i)
    {
      from.push_back(Point(u, rng));
      to.push_back(truth(from.back()));
    }
    const auto t = AbsoluteOrientation(from, to);
    ASSERT_TRUE(t.has_value());
    const auto [e1, e2] = testing::PoseErrors(truth, *t);
    EXPECT_LT(e1, 1e-12);
    EXPECT_LT(e2, 1e-10);
    EXPECT_NEAR(t->R.determinant(), 1.0, 1e-12);
  }
}

TEST(AbsoluteOrientation, CoplanarPointsAreEnough)
{
  std::mt19937_64                        rng(2);
  std::uniform_real_distribution<double> u(-40, 40);
  for (int trial = 0; trial < 200; ++trial)
  {
    const RigidTransform truth = RandomTransform(rng);
    std::vector<Vector3> from, to;
    for (int i = 0; i < 3 + trial % 4; ++i)
    {
      const std::array<double, 2> d = testing::Draws<2>(u, rng);
      from.emplace_back(d[0], d[1], 0.0); // one image slice
      to.push_back(truth(from.back()));
    }
    const auto t = AbsoluteOrientation(from, to);
    ASSERT_TRUE(t.has_value());
    const auto [e1, e2] = testing::PoseErrors(truth, *t);
    EXPECT_LT(e1, 1e-11);
    EXPECT_LT(e2, 1e-9);
  }
}

TEST(AbsoluteOrientation, NoisyPointsGiveTheLeastSquaresFit)
{
  std::mt19937_64                        rng(3);
  std::uniform_real_distribution<double> u(-40, 40);
  std::normal_distribution<double>       noise(0.0, 0.1);
  const RigidTransform                   truth = RandomTransform(rng);
  std::vector<Vector3>                   from, to;
  for (int i = 0; i < 2000; ++i)
  {
    from.push_back(Point(u, rng));
    to.push_back(truth(from.back()) + Point(noise, rng));
  }
  const auto t = AbsoluteOrientation(from, to);
  ASSERT_TRUE(t.has_value());
  const auto [e1, e2] = testing::PoseErrors(truth, *t);
  EXPECT_LT(e1, 1e-3); // σ / (√n · spread) ≈ 1e−4
  EXPECT_LT(e2, 2e-2);
  // The least-squares fit is no worse than the truth on the data it was fitted to.
  double fitted = 0, true_ = 0;
  for (std::size_t i = 0; i < from.size(); ++i)
  {
    fitted += ((*t)(from[i]) - to[i]).squaredNorm();
    true_ += (truth(from[i]) - to[i]).squaredNorm();
  }
  EXPECT_LE(fitted, true_);
}

TEST(AbsoluteOrientation, WeightsSelectThePointsThatCount)
{
  std::mt19937_64                        rng(4);
  std::uniform_real_distribution<double> u(-40, 40);
  const RigidTransform                   truth = RandomTransform(rng);
  std::vector<Vector3>                   from, to;
  std::vector<double>                    w;
  for (int i = 0; i < 10; ++i)
  {
    from.push_back(Point(u, rng));
    to.push_back(truth(from.back()) + (i == 0 ? Vector3(30, 0, 0) : Vector3::Zero()));
    w.push_back(i == 0 ? 0.0 : 1.0); // the outlier weighs nothing
  }
  const auto t = AbsoluteOrientation(from, to, w);
  ASSERT_TRUE(t.has_value());
  EXPECT_LT(testing::PoseErrors(truth, *t).first, 1e-11);
}

TEST(AbsoluteOrientation, RefusesTooFewOrCollinearPoints)
{
  const std::vector<Vector3> two{ { 0, 0, 0 }, { 1, 0, 0 } };
  EXPECT_FALSE(AbsoluteOrientation(two, two).has_value());
  const std::vector<Vector3> line{ { 0, 0, 0 }, { 1, 1, 1 }, { 2, 2, 2 }, { 5, 5, 5 } };
  EXPECT_FALSE(AbsoluteOrientation(line, line).has_value());
  const std::vector<Vector3> three{ { 0, 0, 0 }, { 1, 0, 0 }, { 0, 1, 0 } };
  EXPECT_FALSE(AbsoluteOrientation(three, two).has_value()) << "mismatched sizes";
}

} // namespace
} // namespace cfr
