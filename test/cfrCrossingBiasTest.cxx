/*=========================================================================
 *  CurveFiducialRegistration — the slab centroid's offset from the crossing (cfrCrossingBias.h)
 *  against the centroid of the tube in the slab, integrated numerically.
 *=========================================================================*/
#include "cfrCrossingBias.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace cfr;

namespace
{
/** The distance from p to the curve, by Newton on (x(s) − p)·x'(s) = 0 from s. */
double
DistanceToCurve(const FiducialCurve & c, const Vector3 & p, double s)
{
  for (int it = 0; it < 8; ++it)
  {
    Vector3 h, k;
    c.TangentAndSecondDerivative(s, h, k);
    const Vector3 r = c.Position(s) - p;
    s -= r.dot(h) / (h.squaredNorm() + r.dot(k));
  }
  return (c.Position(s) - p).norm();
}

/** The in-plane (u, v) centroid, relative to the crossing at s, of the tube of radius r about
 * `curve` in the slab of thickness T about `plane` (device frame): `levels` heights through the
 * slab, each section on a grid of step d about the centre line's crossing at that height. */
Vector2
SlabCentroid(const FiducialCurve & curve, const PlaneAtPose & plane, double s, double r, double T, int levels, double d)
{
  const Vector3 x0 = curve.Position(s);
  const Vector3 u = plane.P.row(0).transpose(), v = plane.P.row(1).transpose();
  double        w = 0;
  Vector2       sum = Vector2::Zero();
  for (int l = 0; l < levels; ++l)
  {
    const double z = T * ((l + 0.5) / levels - 0.5);
    double       sz = s;
    PlaneAtPose  level = plane;
    level.q = x0 + z * plane.N;
    EXPECT_TRUE(SolveCrossing(curve, level.q, plane.N, sz));
    const Vector3 h = curve.Tangent(sz);
    const double  reach = 1.3 * r * h.norm() / std::abs(h.dot(plane.N));
    const Vector2 c = plane.P * (curve.Position(sz) - x0);
    for (double a = c.x() - reach; a <= c.x() + reach; a += d)
    {
      for (double b = c.y() - reach; b <= c.y() + reach; b += d)
      {
        const Vector3 p = x0 + a * u + b * v + z * plane.N;
        if (DistanceToCurve(curve, p, sz) < r)
        {
          w += 1;
          sum += Vector2(a, b);
        }
      }
    }
  }
  return sum / w;
}

/** The plane through the crossing of `curve` at s, tilted by `tilt` (rad) about the device's x axis. */
PlaneAtPose
TiltedPlane(const FiducialCurve & curve, double s, double tilt)
{
  PlaneAtPose plane;
  plane.q = curve.Position(s);
  plane.N = Vector3(0, -std::sin(tilt), std::cos(tilt));
  const Vector3 u = Vector3::UnitX(), v = plane.N.cross(u);
  plane.P.row(0) = u.transpose();
  plane.P.row(1) = v.transpose();
  return plane;
}
} // namespace

TEST(CrossingBias, ALineHasNoOffsetAtAnyTilt)
{
  const FiducialCurve line = FiducialCurve::Line(Vector3(25, 0, 0), Vector3(0.3, 0.2, 1).normalized(), 0, 75);
  for (double tilt : { 0.0, 0.3, 0.7 })
  {
    const PlaneAtPose plane = TiltedPlane(line, 30, tilt);
    EXPECT_EQ(CrossingCentroidOffset(line, plane, 30, BoxProfileVariance(3.0), 1.5).norm(), 0.0);
  }
}

TEST(CrossingBias, AHelixsOffsetIsTheTubesCentroidInTheSlab)
{
  // A tightly wound helix (radius 10 mm, a quarter turn in 20 mm) in slabs of 4 mm, where the
  // offset is tens of microns; and the paper frame's first helix, where it is microns.
  const FiducialCurve   tight = FiducialCurve::Helix(Vector3::Zero(),
                                                   Vector3::UnitZ(),
                                                   Vector3::UnitX(),
                                                   10.0,
                                                   20.0 / (0.5 * M_PI),
                                                   1.0,
                                                   0.0,
                                                   FiducialCurve::Handedness::Left,
                                                   0.0,
                                                   M_PI);
  const FiducialPattern paper = FiducialPattern::Paper();
  struct Case
  {
    const FiducialCurve * curve;
    double                T, tilt;
  };
  const Case cases[] = { { &tight, 4.0, 0.0 },
                         { &tight, 4.0, 0.35 },
                         { &tight, 2.0, 0.2 },
                         { &paper.Curve(1), 3.0, 0.0 },
                         { &paper.Curve(1), 3.0, 0.7 } };
  for (const Case & c : cases)
  {
    const double      s = c.curve->MidParameter();
    const PlaneAtPose plane = TiltedPlane(*c.curve, s, c.tilt);
    const Vector2     predicted = CrossingCentroidOffset(*c.curve, plane, s, BoxProfileVariance(c.T), 1.5);
    const Vector2     measured = SlabCentroid(*c.curve, plane, s, 1.5, c.T, 16, 0.02);
    std::cout << "T " << c.T << " mm, tilt " << c.tilt << " rad: predicted " << predicted.transpose()
              << " mm, integrated " << measured.transpose() << " mm\n";
    // The grid's own error is about a micron.
    EXPECT_LE((predicted - measured).norm(), 0.15 * measured.norm() + 1.5e-3);
  }
  EXPECT_GE(CrossingCentroidOffset(tight, TiltedPlane(tight, 1.0, 0.0), 1.0, BoxProfileVariance(4.0), 1.5).norm(),
            0.02);
  EXPECT_LE(
    CrossingCentroidOffset(paper.Curve(1), TiltedPlane(paper.Curve(1), 3.0, 0.7), 3.0, BoxProfileVariance(3.0), 1.5)
      .norm(),
    0.005);
}

TEST(CrossingBias, CrossSectionsThatTouchAreCrowded)
{
  // Two rods along z, 3 mm tubes; a third far away. Their crossings with z = 10 at 3.5 mm apart
  // touch with a 1 mm margin and not without it.
  const FiducialPattern pattern(
    "rods",
    3.0,
    { { "a", FiducialCurve::Line(Vector3(0, 0, 0), Vector3::UnitZ(), 0, 20) },
      { "b", FiducialCurve::Line(Vector3(3.5, 0, 0), Vector3::UnitZ(), 0, 20) },
      { "c", FiducialCurve::Line(Vector3(0, 30, 0), Vector3(0, 0.3, 1).normalized(), 0, 20) } });
  SliceObservation slice;
  slice.plane = ImagePlane::FromNormal(Vector3(0, 0, 10), Vector3::UnitZ());
  PoseResult result;
  result.slices.resize(1);
  for (int f = 0; f < 3; ++f)
  {
    const std::vector<Crossing> x = ComputeCrossings(pattern, RigidTransform(), slice.plane);
    slice.points.push_back({ x[std::size_t(f)].imagePoint, 1.0, 0.0, f });
    result.slices[0].labels.push_back(f);
  }
  const CrossingBiasCorrection apart = PredictCrossingBias(pattern, { slice }, result, BoxProfileVariance(2.0), 0.0);
  EXPECT_EQ(apart.crowdedPoints, 0);
  EXPECT_EQ(apart.corrected, 0) << "lines have no offset";
  const CrossingBiasCorrection touching = PredictCrossingBias(pattern, { slice }, result, BoxProfileVariance(2.0), 1.0);
  EXPECT_EQ(touching.crowdedPoints, 2);
  EXPECT_TRUE(touching.crowded[0][0] && touching.crowded[0][1] && !touching.crowded[0][2]);
  // Unlabelled points are neither moved nor judged.
  result.slices[0].labels = { -1, -1, -1 };
  EXPECT_EQ(PredictCrossingBias(pattern, { slice }, result, BoxProfileVariance(2.0), 1.0).crowdedPoints, 0);
}
