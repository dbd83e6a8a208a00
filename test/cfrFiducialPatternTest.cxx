/*=========================================================================
 *  Tests of the built-in patterns and of the forward model.
 *=========================================================================*/
#include "cfrCrossingModel.h"
#include "cfrFiducialPattern.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

TEST(FiducialPattern, PaperFrameHasTable1Values)
{
  const FiducialPattern p = FiducialPattern::Paper();
  ASSERT_EQ(p.size(), 5u);
  p.Validate("paper");
  EXPECT_EQ(p.GetName(), "paper");
  EXPECT_EQ(p.GetFiducials()[0].name, "line1");
  EXPECT_EQ(p.Curve(0).GetKind(), FiducialCurve::Kind::Line);
  EXPECT_EQ(p.Curve(0).GetPoint(), Vector3(25, 0, 0));
  EXPECT_EQ(p.Curve(0).GetDirection(), Vector3(0, 0, 1));
  const double                    omega[] = { 60, 57, 63, 53 }, beta[] = { 70, 110, 250, 290 };
  const FiducialCurve::Handedness hand[] = { FiducialCurve::Handedness::Left,
                                             FiducialCurve::Handedness::Right,
                                             FiducialCurve::Handedness::Left,
                                             FiducialCurve::Handedness::Right };
  for (int i = 0; i < 4; ++i)
  {
    const FiducialCurve & c = p.Curve(i + 1);
    EXPECT_EQ(p.GetFiducials()[i + 1].name, "helix" + std::to_string(i + 2));
    EXPECT_EQ(c.GetKind(), FiducialCurve::Kind::Helix);
    EXPECT_EQ(c.GetAngularRate(), omega[i] / 360.0);
    EXPECT_EQ(c.GetPhase(), beta[i] * Pi / 180);
    EXPECT_EQ(c.GetHandedness(), hand[i]);
    EXPECT_EQ(c.GetRadius(), 25.0);
    EXPECT_EQ(c.GetAxialPitch(), 75.0 / (2 * Pi));
    EXPECT_EQ(c.GetS0(), 0.0);
    EXPECT_EQ(c.GetS1(), 2 * Pi);
    // s ∈ [0, 2π] spans the length; the helix turns 2π ω over it.
    EXPECT_NEAR(c.Position(2 * Pi).z(), 75.0, 1e-12);
    EXPECT_NEAR(c.Position(0).norm(), 25.0, 1e-12);
  }
}

TEST(FiducialPattern, ZFrameRodsJoinIntoThreeZs)
{
  const FiducialPattern z = FiducialPattern::ZFrame();
  ASSERT_EQ(z.size(), 7u);
  z.Validate("zframe");
  for (std::size_t i = 0; i + 1 < z.size(); ++i)
  {
    EXPECT_LT((z.Curve(i).Position(z.Curve(i).GetS1()) - z.Curve(i + 1).Position(0)).norm(), 1e-12);
  }
  EXPECT_NEAR(z.Curve(1).GetS1(), std::sqrt(2.0) * 60, 1e-12);
}

TEST(FiducialPattern, NLocalizerHasThreeNs)
{
  const FiducialPattern p = FiducialPattern::NLocalizer();
  ASSERT_EQ(p.size(), 9u);
  p.Validate("nlocalizer");
  // An axial slice cuts every rod once, and each N's diagonal crossing moves with the height.
  for (double z : { 20.0, 60.0, 100.0 })
  {
    RigidTransform deviceFromImage;
    deviceFromImage.b = Vector3(0, 0, z);
    const std::vector<Crossing> c = ComputeCrossings(p, deviceFromImage, ImagePlane());
    ASSERT_EQ(c.size(), 9u);
    for (int n = 0; n < 3; ++n)
    {
      const double along =
        (c[3 * n + 1].imagePoint - c[3 * n].imagePoint).norm() / (c[3 * n + 2].imagePoint - c[3 * n].imagePoint).norm();
      EXPECT_NEAR(along, 1 - z / 120.0, 1e-12) << "the N-localizer ratio";
    }
  }
}

TEST(FiducialPattern, BuiltInByNameAndUnknownNameListsTheNames)
{
  EXPECT_EQ(FiducialPattern::BuiltIn("paper").size(), 5u);
  EXPECT_EQ(FiducialPattern::BuiltIn("zframe-z001").size(), 7u);
  EXPECT_EQ(FiducialPattern::BuiltIn("nlocalizer-3n").size(), 9u);
  try
  {
    FiducialPattern::BuiltIn("nope");
    FAIL() << "an unknown name must throw";
  }
  catch (const PatternError & e)
  {
    EXPECT_NE(std::string(e.what()).find("nope"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("paper"), std::string::npos);
  }
}

TEST(ForwardModel, PerpendicularSliceCutsEveryFiducialOnceOnTheCylinder)
{
  const FiducialPattern p = FiducialPattern::Paper();
  for (double z = 5; z < 75; z += 5)
  {
    RigidTransform deviceFromImage;
    deviceFromImage.b = Vector3(0, 0, z);
    const std::vector<Crossing> c = ComputeCrossings(p, deviceFromImage, ImagePlane());
    ASSERT_EQ(c.size(), 5u);
    for (int i = 0; i < 5; ++i)
    {
      EXPECT_EQ(c[i].fiducial, i);
      EXPECT_NEAR(c[i].imagePoint.z(), 0.0, 1e-12);
      EXPECT_NEAR(c[i].imagePoint.head<2>().norm(), 25.0, 1e-12);
      EXPECT_LT((deviceFromImage(c[i].imagePoint) - p.Curve(i).Position(c[i].parameter)).norm(), 1e-12);
    }
  }
}

TEST(ForwardModel, ObliqueSlicesGiveCrossingsOnPlaneAndCurve)
{
  const FiducialPattern p = FiducialPattern::Paper();
  std::mt19937_64       rng(11);
  for (int trial = 0; trial < 200; ++trial)
  {
    RigidTransform deviceFromImage;
    deviceFromImage.R = testing::RandomRotation(rng);
    deviceFromImage.b = Vector3(5, -3, 37.5);
    const ImagePlane plane = ImagePlane::FromNormal(Vector3(1, 2, 3), Vector3(0.3, 0.2, 1));
    for (const Crossing & c : ComputeCrossings(p, deviceFromImage, plane))
    {
      EXPECT_LT(std::abs((c.imagePoint - plane.origin).dot(plane.Normal())), 1e-9);
      EXPECT_LT((deviceFromImage(c.imagePoint) - p.Curve(c.fiducial).Position(c.parameter)).norm(), 1e-9);
    }
  }
}

// PredictCrossings skips the Newton search past an end when the plane lies farther from that
// end than the margin: its crossings must be those of the full search, planes near and far.
TEST(ForwardModel, CrossingsPastTheEndsAreThoseOfTheFullSearchNearAndFar)
{
  std::mt19937_64                        rng(12);
  std::uniform_real_distribution<double> height(-150, 150), margin(0, 6);
  int                                    pastEnds = 0;
  for (const char * name : { "paper", "leksell-g", "zframe-z003" })
  {
    const FiducialPattern p = FiducialPattern::BuiltIn(name);
    for (int trial = 0; trial < 300; ++trial)
    {
      RigidTransform deviceFromImage;
      deviceFromImage.R = testing::RandomRotation(rng);
      deviceFromImage.b = Vector3(5, -3, 20);
      const ImagePlane plane = ImagePlane::FromNormal(Vector3(1, 2, height(rng)), Vector3(0.1, -0.2, 1));
      const double     m = margin(rng);
      // The full search, no piece skipped: Newton from each end, kept within the margin.
      std::vector<Crossing> expected = ComputeCrossings(p, deviceFromImage, plane);
      const std::size_t     inside = expected.size();
      const Vector3         q = deviceFromImage(plane.origin), n = deviceFromImage.R * plane.Normal();
      for (std::size_t i = 0; i < p.size(); ++i)
      {
        const FiducialCurve & c = p.Curve(i);
        for (double end : { c.GetS0(), c.GetS1() })
        {
          double s = end;
          if (SolveCrossing(c, q, n, s) && !c.Contains(s, 0.0) && (c.Position(s) - c.Position(end)).norm() <= m)
          {
            expected.push_back({ static_cast<int>(i), s, Vector3::Zero() });
          }
        }
      }
      pastEnds += static_cast<int>(expected.size() - inside);
      const std::vector<Crossing> got = PredictCrossings(p, deviceFromImage, plane, m);
      ASSERT_EQ(got.size(), expected.size()) << name << ", trial " << trial;
      for (std::size_t k = 0; k < got.size(); ++k)
      {
        EXPECT_EQ(got[k].fiducial, expected[k].fiducial) << name << ", trial " << trial;
        EXPECT_NEAR(got[k].parameter, expected[k].parameter, 1e-9) << name << ", trial " << trial;
      }
    }
  }
  EXPECT_GT(pastEnds, 5); // the planes do reach past the ends, within the margin
}

TEST(ForwardModel, APlaneAlongTheAxisCrossesAHelixSeveralTimesOrNever)
{
  const FiducialPattern p = FiducialPattern::Paper();
  RigidTransform        deviceFromImage;
  deviceFromImage.R << 0, 0, 1, 0, 1, 0, -1, 0, 0; // image normal (z) ↦ device x
  std::vector<int> perFiducial(5, 0);
  for (const Crossing & c : ComputeCrossings(p, deviceFromImage, ImagePlane()))
  {
    ++perFiducial[c.fiducial];
  }
  EXPECT_EQ(perFiducial[0], 0) << "the line lies parallel to the plane x = 0";
  int total = 0;
  for (int i = 1; i < 5; ++i)
  {
    total += perFiducial[i];
  }
  EXPECT_GE(total, 1);
}

// The plane crossings as they were computed before f and f' were taken from one sine and
// cosine and kept at the cuts: each value from Position, Tangent, SecondDerivative alone.
double
ReferenceRoot(const std::function<double(double)> & f, const std::function<double(double)> & fp, double lo, double hi)
{
  double flo = f(lo);
  double s = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it)
  {
    const double fs = f(s);
    if (fs == 0.0)
    {
      return s;
    }
    if ((fs < 0) == (flo < 0))
    {
      lo = s;
      flo = fs;
    }
    else
    {
      hi = s;
    }
    const double d = fp(s);
    double       next = d != 0.0 ? s - fs / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi))
    {
      next = 0.5 * (lo + hi);
    }
    if (std::abs(next - s) <= 4e-16 * std::max(1.0, std::abs(s)))
    {
      return next;
    }
    s = next;
  }
  return s;
}

std::vector<double>
ReferenceHelixCrossings(const FiducialCurve & c, const Vector3 & q, const Vector3 & n)
{
  const auto          f = [&](double s) { return (c.Position(s) - q).dot(n); };
  const auto          fp = [&](double s) { return c.Tangent(s).dot(n); };
  const auto          fpp = [&](double s) { return c.SecondDerivative(s).dot(n); };
  std::vector<double> cuts{ c.GetS0(), c.GetS1() };
  const double        h = static_cast<double>(c.GetHandedness());
  const Vector3       binormal = c.GetDirection().cross(c.GetReference());
  const double        psi = std::atan2(h * binormal.dot(n), c.GetReference().dot(n));
  const double        step = Pi / c.GetAngularRate();
  const double        first = (psi + 0.5 * Pi + c.GetPhase()) / c.GetAngularRate();
  for (double s = first + std::ceil((c.GetS0() - first) / step) * step; s < c.GetS1(); s += step)
  {
    cuts.push_back(s);
  }
  std::sort(cuts.begin(), cuts.end());
  std::vector<double> refined;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i)
  {
    refined.push_back(cuts[i]);
    if (cuts[i + 1] > cuts[i] && (fp(cuts[i]) < 0) != (fp(cuts[i + 1]) < 0))
    {
      refined.push_back(ReferenceRoot(fp, fpp, cuts[i], cuts[i + 1]));
    }
  }
  refined.push_back(c.GetS1());
  std::vector<double> roots;
  for (std::size_t i = 0; i + 1 < refined.size(); ++i)
  {
    const double a = refined[i], b = refined[i + 1], fa = f(a), fb = f(b);
    if (fa == 0.0)
    {
      roots.push_back(a);
    }
    else if (b > a && fb != 0.0 && (fa < 0) != (fb < 0))
    {
      roots.push_back(ReferenceRoot(f, fp, a, b));
    }
  }
  if (f(c.GetS1()) == 0.0)
  {
    roots.push_back(c.GetS1());
  }
  std::sort(roots.begin(), roots.end());
  roots.erase(std::unique(roots.begin(), roots.end(), [](double x, double y) { return std::abs(x - y) < 1e-12; }),
              roots.end());
  return roots;
}

TEST(ForwardModel, OneSineAndCosineGiveTheSameCrossingsBitForBit)
{
  const FiducialPattern            p = FiducialPattern::Paper();
  std::mt19937                     rng(12);
  std::uniform_real_distribution<> u(-1.0, 1.0);
  int                              compared = 0, crossings = 0, several = 0;
  // The paper's helices, and one of three turns that a plane along its axis cuts many times.
  std::vector<FiducialCurve> curves{ p.Curve(1), p.Curve(2), p.Curve(3), p.Curve(4) };
  curves.push_back(FiducialCurve::Helix(Vector3(0, 0, 40),
                                        Vector3(0, 0.1, 1),
                                        Vector3(1, 0, 0),
                                        25.0,
                                        4.0,
                                        1.0,
                                        0.3,
                                        FiducialCurve::Handedness::Left,
                                        -10.0,
                                        10.0));
  for (int trial = 0; trial < 4000; ++trial)
  {
    const FiducialCurve & c = curves[trial % curves.size()];
    // Planes of every tilt through the frame's cylinder (and a few beside it).
    const Vector3             n = Vector3(u(rng), u(rng), 4 * u(rng) * (trial % 3 == 0 ? 0.05 : 1.0)).normalized();
    const Vector3             q(40 * u(rng), 40 * u(rng), 40 + 60 * u(rng));
    const std::vector<double> expected = ReferenceHelixCrossings(c, q, n), actual = c.PlaneCrossings(q, n);
    ASSERT_EQ(actual.size(), expected.size()) << "trial " << trial;
    for (std::size_t r = 0; r < expected.size(); ++r)
    {
      EXPECT_EQ(actual[r], expected[r]) << "trial " << trial; // bit for bit, not nearly
    }
    crossings += static_cast<int>(expected.size());
    several += expected.size() > 1 ? 1 : 0;
    const double s = c.GetS0() + (c.GetS1() - c.GetS0()) * (0.5 + 0.7 * u(rng)); // past the ends too
    Vector3      x, t, t2, a;
    c.PositionAndTangent(s, x, t);
    c.TangentAndSecondDerivative(s, t2, a);
    EXPECT_EQ(x, c.Position(s));
    EXPECT_EQ(t, c.Tangent(s));
    EXPECT_EQ(t2, c.Tangent(s));
    EXPECT_EQ(a, c.SecondDerivative(s));
    ++compared;
  }
  EXPECT_EQ(compared, 4000);
  EXPECT_GT(crossings, 1000) << "many planes cut the helix";
  EXPECT_GT(several, 100) << "and some of them more than once (the pieces between f's extrema)";
  // A line: its position and tangent as they are.
  Vector3 x, t;
  p.Curve(0).PositionAndTangent(7.5, x, t);
  EXPECT_EQ(x, p.Curve(0).Position(7.5));
  EXPECT_EQ(t, p.Curve(0).Tangent(7.5));
}

// PlaneCrossings leaves out the pieces whose linear part keeps the helix's whole reach from the
// plane; planes that (nearly) graze the helix's cylinder, where that bound is tight, and planes
// that cut it steeply must still give the reference's crossings bit for bit.
TEST(ForwardModel, PlanesGrazingTheHelixGiveTheReferenceCrossings)
{
  std::mt19937                     rng(21);
  std::uniform_real_distribution<> u(-1.0, 1.0);
  const FiducialCurve              c = FiducialCurve::Helix(Vector3(0, 0, 40),
                                               Vector3(0, 0.1, 1),
                                               Vector3(1, 0, 0),
                                               25.0,
                                               4.0,
                                               1.0,
                                               0.3,
                                               FiducialCurve::Handedness::Left,
                                               -10.0,
                                               10.0);
  const Vector3                    axis = c.GetDirection();
  const Vector3                    e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  int                              compared = 0, crossings = 0, none = 0;
  for (const double miss : { -1e-3, -1e-9, 0.0, 1e-9, 1e-6, 1e-3, 0.5 })
  {
    for (int trial = 0; trial < 200; ++trial)
    {
      const double              angle = 3.14159265358979323846 * u(rng), tilt = trial % 4 == 0 ? 0.0 : 1e-3 * u(rng);
      const Vector3             side = std::cos(angle) * e1 + std::sin(angle) * e2;
      const Vector3             n = (side + tilt * axis).normalized();
      const Vector3             q = c.GetPoint() + (c.GetRadius() + miss) * side + 30 * u(rng) * axis;
      const std::vector<double> expected = ReferenceHelixCrossings(c, q, n), actual = c.PlaneCrossings(q, n);
      ASSERT_EQ(actual.size(), expected.size()) << "miss " << miss << " trial " << trial;
      for (std::size_t r = 0; r < expected.size(); ++r)
      {
        EXPECT_EQ(actual[r], expected[r]) << "miss " << miss << " trial " << trial; // bit for bit
      }
      crossings += static_cast<int>(expected.size());
      none += expected.empty() ? 1 : 0;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 1400);
  EXPECT_GT(crossings, 1000) << "the grazing planes touch the helix at many turns";
  EXPECT_GT(none, 100) << "and those just outside it miss";
}

} // namespace
} // namespace cfr
