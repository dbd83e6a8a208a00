/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrAbsoluteOrientation.h"

#include ITK_EIGEN(Eigenvalues)

namespace cfr
{
std::optional<RigidTransform>
AbsoluteOrientation(const std::vector<Vector3> & from, const std::vector<Vector3> & to,
                    const std::vector<double> & weights)
{
  const std::size_t n = from.size();
  if (n < 3 || to.size() != n || (!weights.empty() && weights.size() != n))
  {
    return std::nullopt;
  }
  const auto w = [&](std::size_t i) { return weights.empty() ? 1.0 : weights[i]; };
  double     wsum = 0;
  Vector3    cf = Vector3::Zero(), ct = Vector3::Zero();
  for (std::size_t i = 0; i < n; ++i)
  {
    wsum += w(i);
    cf += w(i) * from[i];
    ct += w(i) * to[i];
  }
  if (!(wsum > 0))
  {
    return std::nullopt;
  }
  cf /= wsum;
  ct /= wsum;

  Matrix3 S = Matrix3::Zero(), spread = Matrix3::Zero();
  for (std::size_t i = 0; i < n; ++i)
  {
    S += w(i) * (from[i] - cf) * (to[i] - ct).transpose();
    spread += w(i) * (from[i] - cf) * (from[i] - cf).transpose();
  }
  // Collinear points leave the rotation about their line free.
  Eigen::SelfAdjointEigenSolver<Matrix3> spreadEig(spread);
  if (!(spreadEig.eigenvalues()(1) > 1e-14 * spreadEig.eigenvalues()(2)) || !(spreadEig.eigenvalues()(2) > 0))
  {
    return std::nullopt;
  }

  // Horn's symmetric 4×4 matrix N; the rotation is its top eigenvector (Horn 1987, §4).
  Eigen::Matrix4d N;
  N << S(0, 0) + S(1, 1) + S(2, 2), S(1, 2) - S(2, 1), S(2, 0) - S(0, 2), S(0, 1) - S(1, 0), //
    S(1, 2) - S(2, 1), S(0, 0) - S(1, 1) - S(2, 2), S(0, 1) + S(1, 0), S(2, 0) + S(0, 2),    //
    S(2, 0) - S(0, 2), S(0, 1) + S(1, 0), -S(0, 0) + S(1, 1) - S(2, 2), S(1, 2) + S(2, 1),   //
    S(0, 1) - S(1, 0), S(2, 0) + S(0, 2), S(1, 2) + S(2, 1), -S(0, 0) - S(1, 1) + S(2, 2);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(N);
  const Eigen::Vector4d                          q = eig.eigenvectors().col(3);

  RigidTransform t;
  t.R = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix();
  t.b = ct - t.R * cf;
  return t;
}

} // namespace cfr
