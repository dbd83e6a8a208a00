/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPatternSymmetry.h"

#include "cfrAbsoluteOrientation.h"
#include "cfrFiducialPattern.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace cfr
{
namespace
{
constexpr int Samples = 17;

using Samples3 = std::vector<Vector3>;

// A curve's samples at equal fractions of its range (equal fractions of its length: lines and
// helices run at constant speed), either way along.
Samples3
SampleCurve(const FiducialCurve & c, bool reversed)
{
  Samples3 x;
  for (int n = 0; n < Samples; ++n)
  {
    const double t = (reversed ? Samples - 1 - n : n) / double(Samples - 1);
    x.push_back(c.Position(c.GetS0() + t * (c.GetS1() - c.GetS0())));
  }
  return x;
}

double
Length(const Samples3 & x)
{
  double length = 0.0;
  for (std::size_t n = 1; n < x.size(); ++n)
  {
    length += (x[n] - x[n - 1]).norm();
  }
  return length;
}

// What a symmetry must keep of each fiducial: its kind, tube, length and samples.
struct FiducialShape
{
  FiducialCurve::Kind kind;
  double              diameter;
  double              length;
  Samples3            forward, backward;
};

std::vector<FiducialShape>
Shapes(const FiducialPattern & pattern)
{
  std::vector<FiducialShape> shapes;
  for (std::size_t i = 0; i < pattern.size(); ++i)
  {
    const FiducialCurve & c = pattern.Curve(i);
    FiducialShape         s{ c.GetKind(), pattern.TubeDiameter(i), 0.0, SampleCurve(c, false), SampleCurve(c, true) };
    s.length = Length(s.forward);
    shapes.push_back(std::move(s));
  }
  return shapes;
}

double
Tolerance(const FiducialShape & a, const FiducialShape & b)
{
  return 0.25 * std::min(a.diameter, b.diameter);
}

// Whether fiducial j can be the image of fiducial i under some symmetry.
bool
Matches(const FiducialShape & a, const FiducialShape & b)
{
  return a.kind == b.kind && a.diameter == b.diameter && std::abs(a.length - b.length) <= Tolerance(a, b);
}

const Vector3 &
Middle(const FiducialShape & s)
{
  return s.forward[Samples / 2];
}

// The largest distance of `m`'s image of `from` to `to`, sample by sample.
double
Deviation(const RigidTransform & m, const Samples3 & from, const Samples3 & to)
{
  double worst = 0.0;
  for (std::size_t n = 0; n < from.size(); ++n)
  {
    worst = std::max(worst, (m(from[n]) - to[n]).norm());
  }
  return worst;
}

// `m` as a symmetry: every fiducial carried onto a distinct matching one within tolerance.
std::optional<PatternSymmetry>
Check(const std::vector<FiducialShape> & shapes, const RigidTransform & m)
{
  PatternSymmetry g;
  g.motion = m;
  g.permutation.assign(shapes.size(), -1);
  g.reversed.assign(shapes.size(), 0);
  std::vector<char> taken(shapes.size(), 0);
  for (std::size_t i = 0; i < shapes.size(); ++i)
  {
    for (std::size_t j = 0; j < shapes.size() && g.permutation[i] < 0; ++j)
    {
      for (const bool back : { false, true })
      {
        const double d = Deviation(m, shapes[i].forward, back ? shapes[j].backward : shapes[j].forward);
        if (!taken[j] && Matches(shapes[i], shapes[j]) && d <= Tolerance(shapes[i], shapes[j]))
        {
          g.permutation[i] = static_cast<int>(j);
          g.reversed[i] = back;
          g.deviation = std::max(g.deviation, d);
          taken[j] = 1;
          break;
        }
      }
    }
    if (g.permutation[i] < 0)
    {
      return std::nullopt;
    }
  }
  return g;
}

bool
SameMotion(const RigidTransform & a, const RigidTransform & b)
{
  return (a.R - b.R).norm() < 1e-3 && (a.b - b.b).norm() < 1e-2;
}

// The second base fiducial: the first whose samples with the first's span a plane.
int
SecondBase(const std::vector<FiducialShape> & shapes)
{
  for (std::size_t c = 1; c < shapes.size(); ++c)
  {
    Samples3 both = shapes[0].forward;
    both.insert(both.end(), shapes[c].forward.begin(), shapes[c].forward.end());
    if (AbsoluteOrientation(both, both))
    {
      return static_cast<int>(c);
    }
  }
  return -1;
}
} // namespace

std::vector<PatternSymmetry>
FindPatternSymmetries(const FiducialPattern & pattern)
{
  const std::vector<FiducialShape> shapes = Shapes(pattern);
  std::vector<PatternSymmetry>     group;
  if (std::optional<PatternSymmetry> identity = Check(shapes, RigidTransform()))
  {
    group.push_back(*identity);
  }
  const int c = SecondBase(shapes);
  if (shapes.empty() || c < 0)
  {
    return group; // collinear fiducials: no pose to turn
  }
  const double span = (Middle(shapes[0]) - Middle(shapes[c])).norm();
  for (std::size_t j = 0; j < shapes.size(); ++j)
  {
    for (std::size_t k = 0; k < shapes.size(); ++k)
    {
      if (j == k || !Matches(shapes[0], shapes[j]) || !Matches(shapes[c], shapes[k]) ||
          std::abs((Middle(shapes[j]) - Middle(shapes[k])).norm() - span) > Tolerance(shapes[0], shapes[j]))
      {
        continue;
      }
      for (int way = 0; way < 4; ++way)
      {
        Samples3 from = shapes[0].forward, to = (way & 1) ? shapes[j].backward : shapes[j].forward;
        from.insert(from.end(), shapes[c].forward.begin(), shapes[c].forward.end());
        const Samples3 & toC = (way & 2) ? shapes[k].backward : shapes[k].forward;
        to.insert(to.end(), toC.begin(), toC.end());
        const std::optional<RigidTransform> m = AbsoluteOrientation(from, to);
        if (!m || std::any_of(
                    group.begin(), group.end(), [&](const PatternSymmetry & g) { return SameMotion(g.motion, *m); }))
        {
          continue;
        }
        if (std::optional<PatternSymmetry> g = Check(shapes, *m))
        {
          group.push_back(*g);
        }
      }
    }
  }
  return group;
}

double
RotationAngleDegrees(const RigidTransform & motion)
{
  const double c = std::clamp(0.5 * (motion.R.trace() - 1.0), -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

} // namespace cfr
