/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrCramerRao_h
#define cfrCramerRao_h

#include "cfrCrossingModel.h"

namespace cfr
{
/** \class CramerRaoResult
 * \brief The best accuracy any unbiased estimator can reach for a pattern, a set of slices
 * and a pose: the inverse Fisher information of the in-plane centroid model.
 * \ingroup CurveFiducialRegistration
 */
struct CramerRaoResult
{
  bool                determined = false;           ///< the crossings fix all six pose parameters
  int                 crossings = 0;                ///< crossings of the slices with the fiducials
  Matrix6             covariance = Matrix6::Zero(); ///< in the parameters of PoseResult::covariance
  std::vector<double> targetError;                  ///< per target: the RMS error bound (mm)
  double              rmsTargetError = 0.0;         ///< RMS over the targets (mm)
};

/** The Cramér–Rao bound of the pose for a pattern cut by `planes` (image space) at the true
 * `deviceFromImage`, with every crossing observed with isotropic in-plane noise `sigma` (mm
 * per axis), and the TRE bound at `targets` (device frame). Uses the solver's own
 * measurement model (CrossingFit), so it is the bound the robust solver's ML refinement
 * should reach. Limits: a local (small-noise) bound; it ignores the correspondence problem
 * and the curves' ends. */
CramerRaoResult
CramerRaoBound(const FiducialPattern & pattern, const std::vector<ImagePlane> & planes,
               const RigidTransform & deviceFromImage, double sigma, const std::vector<Vector3> & targets);

/** The covariance σ² (information)⁻¹, or nothing when the information is singular (the pose
 * is not determined; relative eigenvalue threshold 1e-12). */
bool
CovarianceFromInformation(const Matrix6 & information, double sigma, Matrix6 & covariance);

} // namespace cfr

#endif
