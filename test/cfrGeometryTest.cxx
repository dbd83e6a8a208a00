/*=========================================================================
 *  Tests of the geometry and of the fiducial curves.
 *=========================================================================*/
#include "cfrFiducialCurve.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

#include <cmath>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

TEST(Geometry, SkewIsTheCrossProductAndUnskewInvertsIt)
{
  const Vector3 n(0.3, -1.2, 2.0), x(-0.7, 0.4, 1.1);
  EXPECT_LT((Skew(n) * x - n.cross(x)).norm(), 1e-15);
  EXPECT_LT((Unskew(Skew(n)) - n).norm(), 1e-15);
}

TEST(Geometry, RotationVectorRoundTrip)
{
  std::mt19937_64 rng(7);
  for (int i = 0; i < 100; ++i)
  {
    const Matrix3 R = testing::RandomRotation(rng);
    const Matrix3 back = RotationFromVector(VectorFromRotation(R));
    EXPECT_LT((back - R).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  }
  const Vector3 tiny(1e-10, -2e-10, 3e-10);
  EXPECT_LT((RotationFromVector(tiny) - (Matrix3::Identity() + Skew(tiny))).norm(), 1e-19);
}

TEST(Geometry, NearestRotationRepairsADriftedMatrix)
{
  const Matrix3 R = testing::RotationZ(0.4);
  const Matrix3 drifted = R + 1e-3 * Matrix3::Ones();
  const Matrix3 Q = NearestRotation(drifted);
  EXPECT_LT((Q.transpose() * Q - Matrix3::Identity()).norm(), 1e-14);
  EXPECT_NEAR(Q.determinant(), 1.0, 1e-14);
  EXPECT_LT((Q - R).norm(), 1e-2);
}

TEST(Geometry, RigidTransformInverseAndComposition)
{
  std::mt19937_64 rng(3);
  RigidTransform  a, c;
  a.R = testing::RandomRotation(rng);
  a.b = Vector3(1, -2, 3);
  c.R = testing::RandomRotation(rng);
  c.b = Vector3(-4, 0.5, 2);
  const Vector3 x(0.1, 0.2, -0.3);
  EXPECT_LT(((a * a.Inverse())(x)-x).norm(), 1e-14);
  EXPECT_LT(((a * c)(x)-a(c(x))).norm(), 1e-14);
  EXPECT_LT((RigidTransform::FromMatrix(a.Matrix()).Matrix() - a.Matrix()).norm(), 1e-15);
}

TEST(Geometry, PlaneFromNormalIsOrthonormalAndRightHanded)
{
  const Vector3 normals[] = { Vector3::UnitZ(), Vector3::UnitX(), Vector3(1, 2, -3) };
  for (const Vector3 & n : normals)
  {
    const ImagePlane p = ImagePlane::FromNormal(Vector3(1, 2, 3), n);
    EXPECT_NEAR(p.u.norm(), 1, 1e-15);
    EXPECT_NEAR(p.v.norm(), 1, 1e-15);
    EXPECT_NEAR(p.u.dot(p.v), 0, 1e-15);
    EXPECT_LT((p.Normal() - n.normalized()).norm(), 1e-15);
    const Vector3 x = p.FromPlane(Vector2(0.5, -1.5));
    EXPECT_LT((p.ToPlane(x) - Vector2(0.5, -1.5)).norm(), 1e-14);
  }
}

TEST(FiducialCurve, HelixMatchesThePapersEquation)
{
  // x2 = [r cos(ω2 s2 − β2), −r sin(ω2 s2 − β2), a s2] and h2 = [−r ω2 sin, −r ω2 cos, a].
  const double        r = 25, a = 75 / (2 * Pi), w = 60.0 / 360.0, beta = 70 * Pi / 180;
  const FiducialCurve c = FiducialCurve::Helix(
    Vector3::Zero(), Vector3::UnitZ(), Vector3::UnitX(), r, a, w, beta, FiducialCurve::Handedness::Left, 0, 2 * Pi);
  for (double s = 0; s <= 2 * Pi; s += 0.3)
  {
    const double  phi = w * s - beta;
    const Vector3 x(r * std::cos(phi), -r * std::sin(phi), a * s);
    const Vector3 h(-r * w * std::sin(phi), -r * w * std::cos(phi), a);
    EXPECT_LT((c.Position(s) - x).norm(), 1e-13);
    EXPECT_LT((c.Tangent(s) - h).norm(), 1e-13);
  }
}

TEST(FiducialCurve, DerivativesMatchFiniteDifferences)
{
  const FiducialCurve curves[] = {
    FiducialCurve::Helix(Vector3(1, 2, 3),
                         Vector3(0.2, 0.1, 1),
                         Vector3(1, 0, 0),
                         20,
                         8,
                         0.4,
                         0.7,
                         FiducialCurve::Handedness::Right,
                         -3,
                         5),
    FiducialCurve::Segment(Vector3(1, 2, 3), Vector3(-4, 5, 9)),
  };
  const double hstep = 1e-5;
  for (const FiducialCurve & c : curves)
  {
    for (double s = c.GetS0(); s <= c.GetS1(); s += 0.37)
    {
      const Vector3 d1 = (c.Position(s + hstep) - c.Position(s - hstep)) / (2 * hstep);
      const Vector3 d2 = (c.Tangent(s + hstep) - c.Tangent(s - hstep)) / (2 * hstep);
      EXPECT_LT((d1 - c.Tangent(s)).norm(), 1e-7);
      EXPECT_LT((d2 - c.SecondDerivative(s)).norm(), 1e-7);
    }
  }
}

TEST(FiducialCurve, LineCrossings)
{
  const FiducialCurve line = FiducialCurve::Line(Vector3(25, 0, 0), Vector3(0, 0, 2), 0, 75);
  EXPECT_DOUBLE_EQ(line.GetDirection().norm(), 1.0);
  const std::vector<double> s = line.PlaneCrossings(Vector3(0, 0, 30), Vector3::UnitZ());
  ASSERT_EQ(s.size(), 1u);
  EXPECT_NEAR(s[0], 30, 1e-12);
  EXPECT_TRUE(line.PlaneCrossings(Vector3(0, 0, 80), Vector3::UnitZ()).empty()) << "beyond the end";
  EXPECT_TRUE(line.PlaneCrossings(Vector3(0, 0, 30), Vector3::UnitX()).empty()) << "parallel plane";
}

TEST(FiducialCurve, HelixCrossingsAreAllFoundAndExact)
{
  // A helix of several turns and a plane almost along its axis: many crossings.
  const FiducialCurve c = FiducialCurve::Helix(
    Vector3::Zero(), Vector3::UnitZ(), Vector3::UnitX(), 10, 2, 1.0, 0.3, FiducialCurve::Handedness::Right, 0, 6 * Pi);
  const Vector3             q(3, 0, 5), n = Vector3(1, 0, 0.05).normalized();
  const std::vector<double> roots = c.PlaneCrossings(q, n);
  // Count sign changes on a fine grid as an independent check.
  int    changes = 0;
  double prev = (c.Position(0) - q).dot(n);
  for (int i = 1; i <= 200000; ++i)
  {
    const double f = (c.Position(6 * Pi * i / 200000) - q).dot(n);
    changes += (f < 0) != (prev < 0);
    prev = f;
  }
  EXPECT_EQ(static_cast<int>(roots.size()), changes);
  EXPECT_GE(roots.size(), 5u);
  for (double s : roots)
  {
    EXPECT_LT(std::abs((c.Position(s) - q).dot(n)), 1e-12);
    EXPECT_TRUE(c.Contains(s));
  }
}

TEST(Geometry, UnitVectorNeitherOverflowsNorUnderflows)
{
  const Vector3 ordinary(0.3, -1.7, 2.9);
  EXPECT_EQ(UnitVector(ordinary), ordinary.normalized()) << "the same bits as Eigen for ordinary vectors";
  for (double scale : { 8e307, 1e-310, 4.9e-324 }) // |v| overflows; underflows; v in units of the least subnormal
  {
    const Vector3 u = UnitVector(Vector3(1, 2, 2) * scale);
    EXPECT_NEAR((u - Vector3(1, 2, 2) / 3).norm(), 0.0, 1e-15) << scale;
  }
  EXPECT_EQ(UnitVector(Vector3::Zero()), Vector3::Zero());
  const ImagePlane plane = ImagePlane::FromNormal(Vector3::Zero(), Vector3(0, 1.5e308, 1.5e308));
  EXPECT_NEAR((plane.Normal() - Vector3(0, 1, 1) / std::sqrt(2.0)).norm(), 0.0, 1e-15);
}

} // namespace
} // namespace cfr
