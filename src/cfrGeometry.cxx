/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrGeometry.h"

#include <cmath>

namespace cfr
{
Matrix3
Skew(const Vector3 & n)
{
  Matrix3 N;
  N << 0, -n.z(), n.y(), n.z(), 0, -n.x(), -n.y(), n.x(), 0;
  return N;
}

Vector3
Unskew(const Matrix3 & N)
{
  return { 0.5 * (N(2, 1) - N(1, 2)), 0.5 * (N(0, 2) - N(2, 0)), 0.5 * (N(1, 0) - N(0, 1)) };
}

Matrix3
RotationFromVector(const Vector3 & w)
{
  const double  theta = w.norm();
  const Matrix3 K = Skew(w);
  if (theta < 1e-8)
  {
    // Taylor terms keep full precision for tiny steps (the last iterations of a solver).
    return Matrix3::Identity() + K + 0.5 * K * K;
  }
  return Matrix3::Identity() + (std::sin(theta) / theta) * K + ((1.0 - std::cos(theta)) / (theta * theta)) * K * K;
}

Vector3
VectorFromRotation(const Matrix3 & R)
{
  return Eigen::AngleAxisd(R).angle() * Eigen::AngleAxisd(R).axis();
}

Matrix3
NearestRotation(const Matrix3 & M)
{
  Eigen::JacobiSVD<Matrix3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3                   D = Matrix3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

RigidTransform
RigidTransform::Inverse() const
{
  RigidTransform t;
  t.R = R.transpose();
  t.b = -(t.R * b);
  return t;
}

RigidTransform
RigidTransform::operator*(const RigidTransform & other) const
{
  RigidTransform t;
  t.R = R * other.R;
  t.b = R * other.b + b;
  return t;
}

Matrix4
RigidTransform::Matrix() const
{
  Matrix4 m = Matrix4::Identity();
  m.topLeftCorner<3, 3>() = R;
  m.topRightCorner<3, 1>() = b;
  return m;
}

RigidTransform
RigidTransform::FromMatrix(const Matrix4 & m)
{
  RigidTransform t;
  t.R = m.topLeftCorner<3, 3>();
  t.b = m.topRightCorner<3, 1>();
  return t;
}

Vector3
UnitVector(const Vector3 & v)
{
  const double norm = v.norm();
  if (norm > 1e-150 && norm < 1e150)
  {
    return v / norm;
  }
  // Scaled by its largest component first, |v| can neither overflow nor underflow.
  const double largest = v.cwiseAbs().maxCoeff();
  if (!(largest > 0) || !std::isfinite(largest))
  {
    return v;
  }
  const Vector3 scaled = v / largest;
  return scaled / scaled.norm();
}

ImagePlane
ImagePlane::FromNormal(const Vector3 & origin, const Vector3 & normal)
{
  ImagePlane    p;
  const Vector3 n = UnitVector(normal);
  // Any unit vector ⟂ n; start from the axis least aligned with n for accuracy.
  Eigen::Index k;
  n.cwiseAbs().minCoeff(&k);
  p.origin = origin;
  p.u = n.cross(Vector3::Unit(k)).normalized();
  p.v = n.cross(p.u);
  return p;
}

} // namespace cfr
