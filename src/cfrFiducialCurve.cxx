/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrFiducialCurve.h"

#include <algorithm>
#include <cmath>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

// The root of f in [lo, hi] where f is monotone and changes sign: safeguarded Newton.
// `fd(s, f, f')` gives the value and the derivative at once (one sine and cosine for both).
// `flo` is f(lo), when the caller has it already.
template <typename ValueAndDerivative>
double
MonotoneRoot(const ValueAndDerivative & fd, double lo, double hi, double flo)
{
  double s = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it)
  {
    double fs = 0.0, d = 0.0;
    fd(s, fs, d);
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
    double next = d != 0.0 ? s - fs / d : 0.5 * (lo + hi);
    if (!(next > lo && next < hi))
    {
      next = 0.5 * (lo + hi); // Newton left the bracket: bisect instead
    }
    if (std::abs(next - s) <= 4e-16 * std::max(1.0, std::abs(s)))
    {
      return next;
    }
    s = next;
  }
  return s;
}

template <typename ValueAndDerivative>
double
MonotoneRoot(const ValueAndDerivative & fd, double lo, double hi)
{
  double flo = 0.0, unused = 0.0;
  fd(lo, flo, unused);
  return MonotoneRoot(fd, lo, hi, flo);
}

// f(s) = (x(s) − q)·n, the side of the plane {x : (x − q)·n = 0} the curve's point x(s) is on.
struct PlaneOffset
{
  const FiducialCurve & curve;
  const Vector3 &       q;
  const Vector3 &       n;

  double
  Value(double s) const
  {
    return (curve.Position(s) - q).dot(n);
  }
  void
  ValueAndSlope(double s, double & value, double & slope) const
  {
    Vector3 p, t;
    curve.PositionAndTangent(s, p, t);
    value = (p - q).dot(n);
    slope = t.dot(n);
  }
  void
  SlopeAndCurvature(double s, double & slope, double & curvature) const
  {
    Vector3 t, a;
    curve.TangentAndSecondDerivative(s, t, a);
    slope = t.dot(n);
    curvature = a.dot(n);
  }
};

// A line's crossing: (p + s a − q)·n = 0 directly; none when the line runs parallel to the plane.
void
LineCrossing(const FiducialCurve & line, const Vector3 & q, const Vector3 & n, std::vector<double> & roots)
{
  const double an = line.GetDirection().dot(n);
  if (std::abs(an) < 1e-12 * n.norm())
  {
    return;
  }
  const double s = (q - line.GetPoint()).dot(n) / an;
  if (s >= line.GetS0() && s <= line.GetS1())
  {
    roots.push_back(s);
  }
}

// The root in a piece [a, b] on which f is monotone (f(a) == 0: a itself); `atCut`: fa is
// ValueAndSlope's value at a, which the root search need not compute again.
void
AddMonotoneRoot(const PlaneOffset & f, double a, double b, double fa, double fb, bool atCut,
                std::vector<double> & roots)
{
  const auto ffp = [&f](double s, double & value, double & slope) { f.ValueAndSlope(s, value, slope); };
  if (fa == 0.0)
  {
    roots.push_back(a);
  }
  else if (b > a && fb != 0.0 && (fa < 0) != (fb < 0))
  {
    roots.push_back(atCut ? MonotoneRoot(ffp, a, b, fa) : MonotoneRoot(ffp, a, b));
  }
}

// The cuts that split the helix's [s0, s1] into pieces on which f' is monotone: f'' ∝
// cos(ω s − β − ψ), ψ = atan2(B, A), vanishes every π/ω.
std::vector<double>
MonotoneSlopeCuts(const FiducialCurve & helix, double A, double B)
{
  std::vector<double> cuts{ helix.GetS0(), helix.GetS1() };
  const double        psi = std::atan2(B, A);
  const double        step = Pi / helix.GetAngularRate();
  const double        first = (psi + 0.5 * Pi + helix.GetPhase()) / helix.GetAngularRate();
  for (double s = first + std::ceil((helix.GetS0() - first) / step) * step; s < helix.GetS1(); s += step)
  {
    cuts.push_back(s);
  }
  std::sort(cuts.begin(), cuts.end());
  return cuts;
}

// f = L(s) + r (A cos φ + B sin φ), L linear: where |L| exceeds r (|A| + |B|) at both ends of a
// piece, with one sign, f has that sign all over it (no root, f nowhere 0), so its cuts need no
// evaluation and its extremum no search.
struct FarFromPlane
{
  double base, rate, reach, rounding;

  FarFromPlane(const FiducialCurve & helix, const Vector3 & q, const Vector3 & n, double A, double B)
    : base((helix.GetPoint() - q).dot(n))
    , rate(helix.GetAxialPitch() * helix.GetDirection().dot(n))
    , reach(std::abs(helix.GetRadius()) * (std::abs(A) + std::abs(B)))
    , rounding(1e-9 * n.norm() *
               (helix.GetPoint().norm() + q.norm() + 2 * std::abs(helix.GetRadius()) +
                std::abs(helix.GetAxialPitch()) * std::max(std::abs(helix.GetS0()), std::abs(helix.GetS1()))))
  {}
  bool
  operator()(double a, double b) const
  {
    const double la = base + rate * a, lb = base + rate * b;
    return (la < 0) == (lb < 0) && std::min(std::abs(la), std::abs(lb)) > reach + rounding;
  }
};

// The roots in the piece [a, b] between two cuts, from f and f' at its ends: where f' changes
// sign, its root (an extremum of f) splits the piece in two on which f is monotone.
void
PieceCrossings(const PlaneOffset & f, double a, double b, double fa, double fb, double slopeA, double slopeB,
               std::vector<double> & roots)
{
  if (b > a && (slopeA < 0) != (slopeB < 0))
  {
    const auto fpfpp = [&f](double s, double & slope, double & curvature) { f.SlopeAndCurvature(s, slope, curvature); };
    const double e = MonotoneRoot(fpfpp, a, b), fe = f.Value(e);
    AddMonotoneRoot(f, a, e, fa, fe, true, roots);
    AddMonotoneRoot(f, e, b, fe, fb, false, roots);
  }
  else
  {
    AddMonotoneRoot(f, a, b, fa, fb, true, roots);
  }
}

// A helix's crossings, piece by piece, each piece holding at most one root; the pieces far from
// the plane skipped (the same roots, for the pieces near the plane only).
void
HelixCrossings(const PlaneOffset & f, double A, double B, std::vector<double> & roots)
{
  const std::vector<double> cuts = MonotoneSlopeCuts(f.curve, A, B);
  const FarFromPlane        farFromPlane(f.curve, f.q, f.n, A, B);
  // f and f' at each cut, kept: each cut ends one piece and starts the next.
  std::vector<double> values(cuts.size()), slopes(cuts.size());
  std::vector<char>   known(cuts.size(), 0);
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i)
  {
    const double a = cuts[i], b = cuts[i + 1];
    if (farFromPlane(a, b))
    {
      continue;
    }
    for (const std::size_t j : { i, i + 1 })
    {
      if (!known[j])
      {
        f.ValueAndSlope(cuts[j], values[j], slopes[j]);
        known[j] = 1;
      }
    }
    PieceCrossings(f, a, b, values[i], values[i + 1], slopes[i], slopes[i + 1], roots);
  }
  if (known.back() && values.back() == 0.0)
  {
    roots.push_back(f.curve.GetS1());
  }
}

// Sorted, and the roots found twice (at a cut shared by two pieces) once.
void
SortDistinct(std::vector<double> & roots)
{
  std::sort(roots.begin(), roots.end());
  roots.erase(std::unique(roots.begin(), roots.end(), [](double x, double y) { return std::abs(x - y) < 1e-12; }),
              roots.end());
}
} // namespace

FiducialCurve
FiducialCurve::Line(const Vector3 & point, const Vector3 & direction, double s0, double s1)
{
  FiducialCurve c;
  c.m_Kind = Kind::Line;
  c.m_Point = point;
  // A direction already unit stays bit-identical, so a written pattern reads back exactly.
  const double norm = direction.norm();
  c.m_Axis = std::abs(norm - 1.0) <= 4e-16 ? direction : UnitVector(direction);
  c.m_S0 = s0;
  c.m_S1 = s1;
  return c;
}

FiducialCurve
FiducialCurve::Segment(const Vector3 & from, const Vector3 & to)
{
  return Line(from, to - from, 0.0, (to - from).norm());
}

FiducialCurve
FiducialCurve::Helix(const Vector3 & center, const Vector3 & axis, const Vector3 & reference, double radius,
                     double axialPitch, double angularRate, double phase, Handedness handedness, double s0, double s1)
{
  FiducialCurve c;
  c.m_Kind = Kind::Helix;
  c.m_Point = center;
  const double norm = axis.norm();
  c.m_Axis = std::abs(norm - 1.0) <= 4e-16 ? axis : UnitVector(axis);
  // A reference near 1e308 would overflow the projection; ordinary ones are used as given.
  const Vector3 r = reference.cwiseAbs().maxCoeff() < 1e150 ? reference : UnitVector(reference);
  const Vector3 ref = r - r.dot(c.m_Axis) * c.m_Axis;
  c.m_Reference = std::abs(ref.norm() - 1.0) <= 4e-16 ? ref : UnitVector(ref);
  c.m_Binormal = c.m_Axis.cross(c.m_Reference);
  c.m_Radius = radius;
  c.m_AxialPitch = axialPitch;
  c.m_AngularRate = angularRate;
  c.m_Phase = phase;
  c.m_Handedness = handedness;
  c.m_S0 = s0;
  c.m_S1 = s1;
  return c;
}

Vector3
FiducialCurve::Position(double s) const
{
  if (m_Kind == Kind::Line)
  {
    return m_Point + s * m_Axis;
  }
  const double phi = m_AngularRate * s - m_Phase;
  const double h = static_cast<double>(m_Handedness);
  return m_Point + m_Radius * std::cos(phi) * m_Reference + h * m_Radius * std::sin(phi) * m_Binormal +
         m_AxialPitch * s * m_Axis;
}

Vector3
FiducialCurve::Tangent(double s) const
{
  if (m_Kind == Kind::Line)
  {
    return m_Axis;
  }
  const double phi = m_AngularRate * s - m_Phase;
  const double h = static_cast<double>(m_Handedness);
  const double rw = m_Radius * m_AngularRate;
  return -rw * std::sin(phi) * m_Reference + h * rw * std::cos(phi) * m_Binormal + m_AxialPitch * m_Axis;
}

Vector3
FiducialCurve::SecondDerivative(double s) const
{
  if (m_Kind == Kind::Line)
  {
    return Vector3::Zero();
  }
  const double phi = m_AngularRate * s - m_Phase;
  const double h = static_cast<double>(m_Handedness);
  const double rww = m_Radius * m_AngularRate * m_AngularRate;
  return -rww * std::cos(phi) * m_Reference - h * rww * std::sin(phi) * m_Binormal;
}

void
FiducialCurve::PositionAndTangent(double s, Vector3 & position, Vector3 & tangent) const
{
  if (m_Kind == Kind::Line)
  {
    position = m_Point + s * m_Axis;
    tangent = m_Axis;
    return;
  }
  // The expressions of Position and Tangent, term for term, so the values are the same.
  const double phi = m_AngularRate * s - m_Phase;
  const double h = static_cast<double>(m_Handedness);
  const double c = std::cos(phi), sn = std::sin(phi);
  const double rw = m_Radius * m_AngularRate;
  position = m_Point + m_Radius * c * m_Reference + h * m_Radius * sn * m_Binormal + m_AxialPitch * s * m_Axis;
  tangent = -rw * sn * m_Reference + h * rw * c * m_Binormal + m_AxialPitch * m_Axis;
}

void
FiducialCurve::TangentAndSecondDerivative(double s, Vector3 & tangent, Vector3 & second) const
{
  if (m_Kind == Kind::Line)
  {
    tangent = m_Axis;
    second = Vector3::Zero();
    return;
  }
  const double phi = m_AngularRate * s - m_Phase;
  const double h = static_cast<double>(m_Handedness);
  const double c = std::cos(phi), sn = std::sin(phi);
  const double rw = m_Radius * m_AngularRate;
  const double rww = m_Radius * m_AngularRate * m_AngularRate;
  tangent = -rw * sn * m_Reference + h * rw * c * m_Binormal + m_AxialPitch * m_Axis;
  second = -rww * c * m_Reference - h * rww * sn * m_Binormal;
}

bool
FiducialCurve::Contains(double s, double tolerance) const
{
  const double tol = tolerance * std::max(1.0, std::abs(m_S1 - m_S0));
  return s >= m_S0 - tol && s <= m_S1 + tol;
}

std::vector<double>
FiducialCurve::PlaneCrossings(const Vector3 & q, const Vector3 & n) const
{
  std::vector<double> roots;
  if (m_Kind == Kind::Line)
  {
    LineCrossing(*this, q, n, roots);
    return roots;
  }
  const PlaneOffset f{ *this, q, n };
  if (m_Kind == Kind::Helix && m_AngularRate > 0.0)
  {
    // f = L(s) + r (A cos φ + B sin φ), L linear, φ = ω s − β.
    const double h = static_cast<double>(m_Handedness);
    const double A = m_Reference.dot(n), B = h * m_Binormal.dot(n);
    HelixCrossings(f, A, B, roots);
  }
  else
  {
    const double f0 = f.Value(m_S0), f1 = f.Value(m_S1);
    AddMonotoneRoot(f, m_S0, m_S1, f0, f1, false, roots);
    if (f1 == 0.0)
    {
      roots.push_back(m_S1);
    }
  }
  SortDistinct(roots);
  return roots;
}

} // namespace cfr
