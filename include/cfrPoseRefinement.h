/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrPoseRefinement_h
#define cfrPoseRefinement_h

#include "cfrCrossingModel.h"

#include <limits>

namespace cfr
{
/** \class LabelledPoint
 * \brief One observed point with the fiducial it is assigned to (for the refinement).
 * \ingroup CurveFiducialRegistration
 */
struct LabelledPoint
{
  int    slice = 0;
  int    point = 0; ///< index in the slice's points
  int    fiducial = 0;
  double s = std::numeric_limits<double>::quiet_NaN(); ///< the crossing parameter (NaN: nearest crossing)
};

/** \class RefinementOptions
 * \brief Stopping rules and loss of RefinePose.
 * \ingroup CurveFiducialRegistration
 */
struct RefinementOptions
{
  int    maxIterations = 100;
  double stepTolerance =
    1e-13; ///< stop when the step (mm, rotations times the point spread) is below this times the spread
  double gradientTolerance =
    1e-12;                     ///< stop when the residual is this orthogonal to the Jacobian's columns (MINPACK's gtol)
  double huberThreshold = 0.0; ///< mm; residuals longer than this count linearly (0: plain least squares)
};

/** \class RefinementResult
 * \brief The refined pose, its residuals and its information matrix.
 * \ingroup CurveFiducialRegistration
 */
struct RefinementResult
{
  bool                 valid = false;     ///< every point had a crossing at the start
  bool                 converged = false; ///< a stopping rule was met before the iteration limit
  int                  iterations = 0;
  RigidTransform       deviceFromImage;
  double               cost = 0.0;                    ///< Σ w ρ(|r|) (½|r|² for plain least squares)
  double               sumSquares = 0.0;              ///< Σ w |r|²
  std::vector<Vector2> residuals;                     ///< per labelled point
  Matrix6              information = Matrix6::Zero(); ///< Σ w JᵀJ at the solution (no σ)
};

/** Maximum likelihood refinement of deviceFromImage over all slices jointly: minimises
 * Σ w_p ρ(|r_p|) over the six pose parameters, r_p the in-plane distance between observed
 * point p and the crossing of its fiducial (CrossingFit), w_p the point's weight, ρ Huber's
 * loss or the square. Levenberg–Marquardt with the crossing parameters eliminated (implicit
 * function theorem); the s of each point is continued from the last solution and written
 * back. Limits: local — it needs a start within the basin of the right minimum and the
 * correct labels (the robust solver supplies both); a point whose fiducial stops crossing
 * its plane makes the step fail and is rejected by the damping. */
RefinementResult
RefinePose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const RigidTransform & start,
           std::vector<LabelledPoint> & points, const RefinementOptions & options = {});

} // namespace cfr

#endif
