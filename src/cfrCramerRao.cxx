/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrCramerRao.h"

#include ITK_EIGEN(Eigenvalues)

#include <cmath>

namespace cfr
{
bool
CovarianceFromInformation(const Matrix6 & information, double sigma, Matrix6 & covariance)
{
  // Rotations (rad) and translations (mm) differ in scale: equilibrate before judging rank.
  Eigen::Matrix<double, 6, 1> d = information.diagonal().cwiseMax(0.0).cwiseSqrt();
  if (!(d.minCoeff() > 0))
  {
    return false;
  }
  const Matrix6 scaled = d.cwiseInverse().asDiagonal() * information * d.cwiseInverse().asDiagonal();
  Eigen::SelfAdjointEigenSolver<Matrix6> eig(scaled);
  const auto &                           ev = eig.eigenvalues();
  if (!(ev(0) > 1e-12 * ev(5)))
  {
    return false;
  }
  const Matrix6 inverse = eig.eigenvectors() * ev.cwiseInverse().asDiagonal() * eig.eigenvectors().transpose();
  covariance = sigma * sigma * (d.cwiseInverse().asDiagonal() * inverse * d.cwiseInverse().asDiagonal());
  return true;
}

CramerRaoResult
CramerRaoBound(const FiducialPattern & pattern, const std::vector<ImagePlane> & planes,
               const RigidTransform & deviceFromImage, double sigma, const std::vector<Vector3> & targets)
{
  CramerRaoResult out;
  Matrix6         information = Matrix6::Zero();
  for (const ImagePlane & plane : planes)
  {
    for (const Crossing & c : ComputeCrossings(pattern, deviceFromImage, plane))
    {
      const CrossingFit fit =
        EvaluateCrossing(pattern.Curve(c.fiducial), deviceFromImage, plane, c.imagePoint, c.parameter);
      if (fit.valid)
      {
        information += fit.jacobian.transpose() * fit.jacobian;
        ++out.crossings;
      }
    }
  }
  out.determined = CovarianceFromInformation(information, sigma, out.covariance);
  if (!out.determined)
  {
    return out;
  }
  double sum = 0.0;
  for (const Vector3 & x : targets)
  {
    out.targetError.push_back(TargetErrorRMS(out.covariance, x));
    sum += out.targetError.back() * out.targetError.back();
  }
  out.rmsTargetError = targets.empty() ? 0.0 : std::sqrt(sum / targets.size());
  return out;
}

} // namespace cfr
