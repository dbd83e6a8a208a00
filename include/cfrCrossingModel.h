/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrCrossingModel_h
#define cfrCrossingModel_h

#include "cfrFiducialPattern.h"

namespace cfr
{
using Matrix26 = Eigen::Matrix<double, 2, 6>;

/** \class CrossingFit
 * \brief One observed point against the crossing of its fiducial with its slice: the
 * measurement model of the robust solver and of the Cramér–Rao bound (written once).
 *
 * The residual is the in-plane (u, v) vector from the observed point to the predicted
 * crossing, both in image space. The Jacobian is with respect to the pose perturbation of
 * PoseResult::covariance, x ↦ exp(matr(θ)) (R y + b) + t, parameters (θ, t), with the crossing
 * parameter s eliminated by the implicit function theorem: ds = −(∂g/∂(θ,t)) / (h·N) for
 * g(s) = (x(s) − q)·N, q, N the plane's point and normal in the device frame.
 * \ingroup CurveFiducialRegistration
 */
struct CrossingFit
{
  bool     valid = false;
  double   s = 0.0;                      ///< the crossing parameter on the fiducial
  Vector3  imagePoint = Vector3::Zero(); ///< the predicted crossing, image space
  Vector2  residual = Vector2::Zero();   ///< predicted − observed, in-plane (u, v), mm
  Matrix26 jacobian = Matrix26::Zero();  ///< d residual / d(θ, t)
};

/** The crossing of `curve` with the plane {x : (x − q)·n = 0} (device frame) nearest to the
 * parameter `s` by Newton's method on the unbounded curve; false if the curve runs (nearly)
 * parallel to the plane there or Newton does not settle. */
bool
SolveCrossing(const FiducialCurve & curve, const Vector3 & q, const Vector3 & n, double & s);

/** \class PlaneAtPose
 * \brief A slice's plane at a pose, as EvaluateCrossing uses it: its origin q and normal N in
 * the device frame, and P, whose rows are its in-plane axes u, v in the device frame. The same
 * for every point of the slice, so the refinement computes it once per slice and pose.
 * \ingroup CurveFiducialRegistration
 */
struct PlaneAtPose
{
  Vector3                     q = Vector3::Zero();
  Vector3                     N = Vector3::Zero();
  Eigen::Matrix<double, 2, 3> P = Eigen::Matrix<double, 2, 3>::Zero();
};

/** `plane` at `deviceFromImage` (PlaneAtPose). */
PlaneAtPose
PlaneInDevice(const RigidTransform & deviceFromImage, const ImagePlane & plane);

/** The first half of EvaluateCrossing: the crossing (fit.s, fit.imagePoint, fit.residual; no
 * Jacobian), and the device-frame point x and tangent h there, from which CrossingJacobian gives
 * the Jacobian. A refinement step that is rejected needs no Jacobian. With `known`, x and h are
 * given at `sStart` on entry (the curve's point and tangent do not depend on the pose: the last
 * evaluation's serve), which saves a sine and cosine. False (fit invalid) if there is no
 * crossing. */
bool
PredictCrossing(const FiducialCurve & curve, const RigidTransform & deviceFromImage, const ImagePlane & plane,
                const PlaneAtPose & device, const Vector3 & observed, double sStart, CrossingFit & fit, Vector3 & x,
                Vector3 & h, bool known = false);

/** The second half of EvaluateCrossing: d residual / d(θ, t) at the crossing x, tangent h. */
Matrix26
CrossingJacobian(const PlaneAtPose & device, const Vector3 & x, const Vector3 & h);

/** The predicted crossing of `curve` with `plane` at `deviceFromImage`, continued from the
 * parameter `sStart` (a previous solution or a guess), its residual against `observed`
 * (image space) and the Jacobian. With `sStart` NaN, the in-range crossing nearest to the
 * observed point is taken. */
CrossingFit
EvaluateCrossing(const FiducialCurve & curve, const RigidTransform & deviceFromImage, const ImagePlane & plane,
                 const Vector3 & observed, double sStart);

/** ComputeCrossings, plus the crossings of each fiducial continued up to `margin` mm beyond
 * its ends: a tube cut at its very end still shows a blob, and noise can move the fitted
 * plane past the end. */
std::vector<Crossing>
PredictCrossings(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const ImagePlane & plane,
                 double margin);

/** The second half of PredictCrossings: to `crossings`, ComputeCrossings' answer for the same
 * pose and plane, add those up to `margin` mm beyond the fiducials' ends (a caller that has
 * the in-range crossings already need not compute them again). */
void
AddCrossingsPastEnds(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const ImagePlane & plane,
                     double margin, std::vector<Crossing> & crossings);

/** Apply the perturbation δ = (θ, t) to a pose: (exp(matr(θ)) R, exp(matr(θ)) b + t). */
RigidTransform
PerturbPose(const RigidTransform & deviceFromImage, const Eigen::Matrix<double, 6, 1> & delta);

/** The RMS error (mm) at a device-frame target of a pose with covariance `covariance` (in the
 * parameters of PerturbPose): sqrt(trace(A Σ Aᵀ)), A = [−matr(x), I]. */
double
TargetErrorRMS(const Matrix6 & covariance, const Vector3 & targetDevice);

} // namespace cfr

#endif
