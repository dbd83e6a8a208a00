/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrGeometry_h
#define cfrGeometry_h

// One Eigen per binary: the core uses the Eigen that ITK bundles (see README).
#include "itk_eigen.h"
#include ITK_EIGEN(Dense)

#include <cmath>
#include <limits>
#include <vector>

/** \namespace cfr
 * \brief The numerical core of CurveFiducialRegistration: fiducial curves, patterns and
 * their files, the forward model and the pose solvers. It owes nothing to images.
 * \ingroup CurveFiducialRegistration
 */
namespace cfr
{
using Vector2 = Eigen::Vector2d;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Matrix4 = Eigen::Matrix4d;
using Matrix6 = Eigen::Matrix<double, 6, 6>;
using VectorX = Eigen::VectorXd;
using MatrixX = Eigen::MatrixXd;

/** matr(n): the skew-symmetric matrix with matr(n) x = n × x (the paper's operator). */
Matrix3
Skew(const Vector3 & n);

/** vect(N): the inverse of Skew for a skew-symmetric N. */
Vector3
Unskew(const Matrix3 & N);

/** exp(matr(w)): the rotation by |w| radians about w (Rodrigues). */
Matrix3
RotationFromVector(const Vector3 & w);

/** The rotation vector of R (inverse of RotationFromVector), angle in [0, π]. */
Vector3
VectorFromRotation(const Matrix3 & R);

/** v / |v| without overflow or underflow: the same bits as Eigen's normalized() for ordinary
 * vectors, and a unit vector too when |v| would overflow (components near 1e308) or underflow
 * (subnormal components). A zero vector, or one with a non-finite component, comes back as it is:
 * check for those before. */
Vector3
UnitVector(const Vector3 & v);

/** The nearest rotation (Frobenius) to a 3×3 matrix, through its SVD. */
Matrix3
NearestRotation(const Matrix3 & M);

/** \class RigidTransform
 * \brief x_to = R x_from + b. Name every instance for its direction, e.g. deviceFromImage.
 * \ingroup CurveFiducialRegistration
 */
struct RigidTransform
{
  Matrix3 R = Matrix3::Identity();
  Vector3 b = Vector3::Zero();

  Vector3
  operator()(const Vector3 & x) const
  {
    return R * x + b;
  }
  RigidTransform
  Inverse() const;
  /** (this ∘ other)(x) = this(other(x)). */
  RigidTransform
  operator*(const RigidTransform & other) const;
  /** The homogeneous 4×4 matrix. */
  Matrix4
  Matrix() const;
  static RigidTransform
  FromMatrix(const Matrix4 & m);
};

/** \class ImagePlane
 * \brief One image slice as a plane in image (LPS) space: an origin and two orthonormal
 * in-plane axes (the image's row and column directions). The normal is u × v.
 * \ingroup CurveFiducialRegistration
 */
struct ImagePlane
{
  Vector3 origin = Vector3::Zero();
  Vector3 u = Vector3::UnitX();
  Vector3 v = Vector3::UnitY();

  Vector3
  Normal() const
  {
    return u.cross(v);
  }
  /** In-plane coordinates of a point (its projection onto the plane). */
  Vector2
  ToPlane(const Vector3 & p) const
  {
    const Vector3 d = p - origin;
    return { d.dot(u), d.dot(v) };
  }
  Vector3
  FromPlane(const Vector2 & q) const
  {
    return origin + q.x() * u + q.y() * v;
  }
  /** A plane through origin with the given normal; u, v an arbitrary orthonormal pair. */
  static ImagePlane
  FromNormal(const Vector3 & origin, const Vector3 & normal);
};

/** \class ObservedPoint
 * \brief One candidate fiducial cross-section in a slice: its centroid in image space (mm),
 * a weight (1 for an ordinary centroid), its area in mm² if known, and the index of the
 * pattern fiducial it belongs to, or -1 when correspondence is unknown.
 * \ingroup CurveFiducialRegistration
 */
struct ObservedPoint
{
  Vector3 position = Vector3::Zero();
  double  weight = 1.0;
  double  area = 0.0;
  int     label = -1;
};

/** \class SliceObservation
 * \brief What one image slice gives the solvers: its plane and its observed points, in
 * physical (image) coordinates; points measured in the plane's own 2D coordinates enter as
 * plane.FromPlane(q).
 * \ingroup CurveFiducialRegistration
 */
struct SliceObservation
{
  ImagePlane                 plane;
  std::vector<ObservedPoint> points;
  /** The part of the plane that was imaged, in plane coordinates (mm): a crossing outside it
   * cannot show. Unbounded unless set (the ITK layer sets the image's extent or the region). */
  Vector2 fieldMin = Vector2::Constant(-std::numeric_limits<double>::infinity());
  Vector2 fieldMax = Vector2::Constant(std::numeric_limits<double>::infinity());

  bool
  HasField() const
  {
    return std::isfinite(fieldMin.x()) && std::isfinite(fieldMin.y()) && std::isfinite(fieldMax.x()) &&
           std::isfinite(fieldMax.y());
  }
  /** True if the plane point q (plane coordinates) lies in the imaged field. */
  bool
  InField(const Vector2 & q) const
  {
    return q.x() >= fieldMin.x() && q.y() >= fieldMin.y() && q.x() <= fieldMax.x() && q.y() <= fieldMax.y();
  }
};

/** The number of observed points in all `slices`. */
inline int
CountPoints(const std::vector<SliceObservation> & slices)
{
  int n = 0;
  for (const SliceObservation & s : slices)
  {
    n += static_cast<int>(s.points.size());
  }
  return n;
}

} // namespace cfr

#endif
