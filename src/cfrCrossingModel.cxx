/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrCrossingModel.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cfr
{
namespace
{
// SolveCrossing; `atRoot` tells whether x and h are the point and tangent at the returned s
// (Newton's last step was exactly zero), which EvaluateCrossing then need not compute again.
// With `known`, x and h hold them at the starting s already (the curve is the same at every
// pose: a refinement's last evaluation knows them).
bool
SolveCrossing(const FiducialCurve & curve, const Vector3 & q, const Vector3 & n, double & s, Vector3 & x, Vector3 & h,
              bool known, bool & atRoot)
{
  atRoot = false;
  const double scale = std::max(1.0, std::abs(curve.GetS1() - curve.GetS0()));
  for (int it = 0; it < 40; ++it)
  {
    if (it > 0 || !known)
    {
      curve.PositionAndTangent(s, x, h); // one sine and cosine for both
    }
    const double g = (x - q).dot(n);
    const double gp = h.dot(n);
    if (!(std::abs(gp) > 1e-12))
    {
      return false;
    }
    double step = g / gp;
    // A step beyond a quarter of the range would jump to another crossing: damp it.
    const double limit = 0.25 * scale;
    if (std::abs(step) > limit)
    {
      step = std::copysign(limit, step);
    }
    s -= step;
    if (std::abs(step) <= 1e-15 * scale)
    {
      atRoot = step == 0.0;
      return std::isfinite(s);
    }
  }
  const double g = (curve.Position(s) - q).dot(n);
  return std::isfinite(s) && std::abs(g) < 1e-9;
}
} // namespace

bool
SolveCrossing(const FiducialCurve & curve, const Vector3 & q, const Vector3 & n, double & s)
{
  Vector3 x, h;
  bool    atRoot = false;
  return SolveCrossing(curve, q, n, s, x, h, false, atRoot);
}

PlaneAtPose
PlaneInDevice(const RigidTransform & deviceFromImage, const ImagePlane & plane)
{
  PlaneAtPose     out;
  const Matrix3 & R = deviceFromImage.R;
  out.q = deviceFromImage(plane.origin);
  out.N = R * plane.Normal();
  out.P.row(0) = (R * plane.u).transpose();
  out.P.row(1) = (R * plane.v).transpose();
  return out;
}

bool
PredictCrossing(const FiducialCurve & curve, const RigidTransform & deviceFromImage, const ImagePlane & plane,
                const PlaneAtPose & device, const Vector3 & observed, double sStart, CrossingFit & fit, Vector3 & p,
                Vector3 & h, bool known)
{
  fit.valid = false;
  const Vector3 & q = device.q;
  const Vector3 & N = device.N;
  double          s = sStart;
  if (!std::isfinite(s))
  {
    known = false;
    const Vector3 target = deviceFromImage(observed);
    double        best = std::numeric_limits<double>::infinity();
    for (double c : curve.PlaneCrossings(q, N))
    {
      const double d = (curve.Position(c) - target).squaredNorm();
      if (d < best)
      {
        best = d;
        s = c;
      }
    }
    if (!std::isfinite(s))
    {
      return false;
    }
  }
  bool atRoot = false;
  if (!SolveCrossing(curve, q, N, s, p, h, known, atRoot))
  {
    return false;
  }
  if (!atRoot)
  {
    curve.PositionAndTangent(s, p, h);
  }
  fit.imagePoint = deviceFromImage.R.transpose() * (p - deviceFromImage.b);
  fit.residual = plane.ToPlane(fit.imagePoint) - plane.ToPlane(observed);
  fit.s = s;
  fit.valid = true;
  return true;
}

Matrix26
CrossingJacobian(const PlaneAtPose & device, const Vector3 & p, const Vector3 & h)
{
  const Vector3 & N = device.N;
  const double    hn = h.dot(N);
  // Implicit function theorem on g(s; θ, t) = (x(s) − q')·N' = 0: ∂g/∂θ = N × p, ∂g/∂t = −N.
  const Eigen::RowVector3d dsdTheta = -(N.cross(p)).transpose() / hn;
  const Eigen::RowVector3d dsdT = N.transpose() / hn;
  // Image point Rᵀ(exp(−matr(θ))(x(s) − t) − b): ∂/∂θ = Rᵀ(matr(p) + h ds/dθ), ∂/∂t = Rᵀ(−I + h ds/dt).
  Matrix26 jacobian;
  jacobian.leftCols<3>() = device.P * (Skew(p) + h * dsdTheta);
  jacobian.rightCols<3>() = device.P * (-Matrix3::Identity() + h * dsdT);
  return jacobian;
}

CrossingFit
EvaluateCrossing(const FiducialCurve & curve, const RigidTransform & deviceFromImage, const ImagePlane & plane,
                 const Vector3 & observed, double sStart)
{
  CrossingFit       fit;
  const PlaneAtPose device = PlaneInDevice(deviceFromImage, plane);
  Vector3           p, h;
  if (PredictCrossing(curve, deviceFromImage, plane, device, observed, sStart, fit, p, h))
  {
    fit.jacobian = CrossingJacobian(device, p, h);
  }
  else
  {
    fit = CrossingFit();
  }
  return fit;
}

RigidTransform
PerturbPose(const RigidTransform & deviceFromImage, const Eigen::Matrix<double, 6, 1> & delta)
{
  const Matrix3  Q = RotationFromVector(delta.head<3>());
  RigidTransform out;
  out.R = Q * deviceFromImage.R;
  out.b = Q * deviceFromImage.b + delta.tail<3>();
  return out;
}

double
TargetErrorRMS(const Matrix6 & covariance, const Vector3 & targetDevice)
{
  Eigen::Matrix<double, 3, 6> A;
  A.leftCols<3>() = -Skew(targetDevice);
  A.rightCols<3>() = Matrix3::Identity();
  return std::sqrt(std::max(0.0, (A * covariance * A.transpose()).trace()));
}

std::vector<Crossing>
PredictCrossings(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const ImagePlane & plane,
                 double margin)
{
  std::vector<Crossing> out = ComputeCrossings(pattern, deviceFromImage, plane);
  AddCrossingsPastEnds(pattern, deviceFromImage, plane, margin, out);
  return out;
}

void
AddCrossingsPastEnds(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const ImagePlane & plane,
                     double margin, std::vector<Crossing> & out)
{
  const Vector3        q = deviceFromImage(plane.origin), n = deviceFromImage.R * plane.Normal();
  const RigidTransform imageFromDevice = deviceFromImage.Inverse();
  for (std::size_t i = 0; i < pattern.size(); ++i)
  {
    const FiducialCurve & c = pattern.Curve(i);
    for (double end : { c.GetS0(), c.GetS1() })
    {
      // A plane farther from the end than the margin crosses nowhere within it: skip the Newton
      // search (damped, up to 40 steps when the plane is far; 63% of a 400-slice refusal's CPU).
      if (std::abs((c.Position(end) - q).dot(n)) > margin + 1e-6)
      {
        continue;
      }
      double s = end;
      if (!SolveCrossing(c, q, n, s) || c.Contains(s, 0.0) || (c.Position(s) - c.Position(end)).norm() > margin)
      {
        continue; // no crossing just beyond this end
      }
      const bool known = std::any_of(out.begin(), out.end(), [&](const Crossing & x) {
        return x.fiducial == static_cast<int>(i) && std::abs(x.parameter - s) < 1e-9 * std::max(1.0, std::abs(s));
      });
      if (!known)
      {
        out.push_back({ static_cast<int>(i), s, imageFromDevice(c.Position(s)) });
      }
    }
  }
}

} // namespace cfr
