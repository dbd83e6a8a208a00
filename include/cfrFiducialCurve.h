/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrFiducialCurve_h
#define cfrFiducialCurve_h

#include "cfrGeometry.h"

#include <string>

namespace cfr
{
/** \class FiducialCurve
 * \brief A fiducial's centre line in the device frame: a straight line or a circular helix,
 * in the seed paper's parameterisation so that its equations read straight off the code.
 *
 * Line:  x(s) = p + s v, |v| = 1, s ∈ [s0, s1] (mm along the line).
 * Helix: x(s) = c + r cos(ω s − β) e_x + h r sin(ω s − β) e_y + a s e_z, s ∈ [s0, s1],
 * with e_z the axis, e_x a reference direction ⟂ e_z, e_y = e_z × e_x, h = +1 for a
 * right-handed helix and −1 for a left-handed one. For the paper's helix 2,
 * c = 0, e_z = z, e_x = x, h = −1 gives x2 = [r cos(ω2 s2 − β2), −r sin(ω2 s2 − β2), a s2].
 * \ingroup CurveFiducialRegistration
 */
class FiducialCurve
{
public:
  enum class Kind
  {
    Line,
    Helix
  };
  enum class Handedness
  {
    Right = 1,
    Left = -1
  };

  /** A line through `point` along `direction` (normalised); s is the distance from point. */
  static FiducialCurve
  Line(const Vector3 & point, const Vector3 & direction, double s0, double s1);
  /** The segment from `from` to `to`: s ∈ [0, |to − from|]. */
  static FiducialCurve
  Segment(const Vector3 & from, const Vector3 & to);
  /** A helix about the axis through `center` along `axis`; `reference` is projected ⟂ axis. */
  static FiducialCurve
  Helix(const Vector3 & center, const Vector3 & axis, const Vector3 & reference, double radius, double axialPitch,
        double angularRate, double phase, Handedness handedness, double s0, double s1);

  Kind
  GetKind() const
  {
    return m_Kind;
  }
  /** x(s). */
  Vector3
  Position(double s) const;
  /** dx/ds (the paper's h_i). */
  Vector3
  Tangent(double s) const;
  /** d²x/ds². */
  Vector3
  SecondDerivative(double s) const;
  /** Position(s) and Tangent(s) bit for bit, from one sine and cosine (Newton's inner loop). */
  void
  PositionAndTangent(double s, Vector3 & position, Vector3 & tangent) const;
  /** Tangent(s) and SecondDerivative(s) bit for bit, from one sine and cosine. */
  void
  TangentAndSecondDerivative(double s, Vector3 & tangent, Vector3 & second) const;

  double
  GetS0() const
  {
    return m_S0;
  }
  double
  GetS1() const
  {
    return m_S1;
  }
  double
  MidParameter() const
  {
    return 0.5 * (m_S0 + m_S1);
  }
  bool
  Contains(double s, double tolerance = 1e-9) const;

  /** Line: the point p and unit direction v. Helix: the centre c and unit axis e_z. */
  const Vector3 &
  GetPoint() const
  {
    return m_Point;
  }
  const Vector3 &
  GetDirection() const
  {
    return m_Axis;
  }
  /** Helix only: e_x, r, a, ω, β, h. */
  const Vector3 &
  GetReference() const
  {
    return m_Reference;
  }
  double
  GetRadius() const
  {
    return m_Radius;
  }
  double
  GetAxialPitch() const
  {
    return m_AxialPitch;
  }
  double
  GetAngularRate() const
  {
    return m_AngularRate;
  }
  double
  GetPhase() const
  {
    return m_Phase;
  }
  Handedness
  GetHandedness() const
  {
    return m_Handedness;
  }

  /** All parameters s ∈ [s0, s1] where the curve crosses the plane {x : (x − q)·n = 0}. */
  std::vector<double>
  PlaneCrossings(const Vector3 & q, const Vector3 & n) const;

private:
  FiducialCurve() = default;

  Kind       m_Kind = Kind::Line;
  Vector3    m_Point = Vector3::Zero();
  Vector3    m_Axis = Vector3::UnitZ();
  Vector3    m_Reference = Vector3::UnitX();
  Vector3    m_Binormal = Vector3::UnitY(); // e_z × e_x
  double     m_Radius = 0.0;
  double     m_AxialPitch = 0.0;
  double     m_AngularRate = 0.0;
  double     m_Phase = 0.0;
  Handedness m_Handedness = Handedness::Right;
  double     m_S0 = 0.0;
  double     m_S1 = 0.0;
};

} // namespace cfr

#endif
