/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrCorrespondenceSearch_h
#define cfrCorrespondenceSearch_h

#include "cfrPoseRefinement.h"

#include <array>

namespace cfr
{
/** \class PoseHypothesis
 * \brief A pose from three hypothesised correspondences, verified on its slice.
 * \ingroup CurveFiducialRegistration
 */
struct PoseHypothesis
{
  RigidTransform deviceFromImage;
  int            inliers = 0;      ///< the slice's points within the gate of a predicted crossing (one to one)
  int            predicted = 0;    ///< the crossings predicted in the slice
  double         sumSquares = 0.0; ///< of the inliers' distances (mm²)
  double         cost = 0.0;       ///< MSAC: Σ over the slice's points of min(d², T²), T = gate / 2, unmatched T²
  std::vector<LabelledPoint> labels; ///< the matched points (slice index 0), point order
};

/** All (s_i, s_j, s_k) on fiducials i, j, k whose points are d_ij, d_ik, d_jk apart (the
 * paper's distance equations for three points). Sweeps s_i along the fiducial, finds the s_j
 * and s_k at the right distances from x_i(s_i) on the others, brackets the sign changes of
 * the third distance's error and polishes each by Levenberg–Marquardt on the 3 × 3 system.
 * With `nearMiss` > 0 (mm) also the least-squares points of near misses — small local minima
 * of the error along the sweep, and tangencies — whose distances are all within `nearMiss`
 * of the given ones: noisy distances often have no exact solution (e.g. near an extremum of
 * a distance between two helices). Limits: a solution at a tangency of the sweep (two roots
 * of the same equation merging between samples) may be missed; the caller tries other
 * triangles. */
std::vector<std::array<double, 3>>
SolveDistanceTriangle(const FiducialPattern & pattern, int i, int j, int k, double dij, double dik, double djk, double nearMiss = 0.0);

/** Every pose that places three of the slice's points on three fiducials (to within 3√2σ, or
 * half a tube when σ is unknown: see SolveDistanceTriangle's near misses), verified by
 * predicting the slice's crossings and matching its points one to one within `searchGate`
 * (mm); those matching ≥ 4 points are refined on the slice (RefinePose) and re-verified within `gate`, their crossings
 * continued past the fiducials' ends by their own covariance as AssignLabels will (a noisy
 * single slice's fit can put a crossing past an end). Triangles of points are tried largest first, each against every ordered
 * triple of fiducials (given labels restrict them). A hypothesis is complete when it explains
 * every crossing it predicts and ≥ min(points, fiducials) points; the search stops at a
 * complete one that fits within the noise (see SearchStop), or, if `stop.quick`, at one that
 * two triangles produced; otherwise it tries every triangle. If no triangle gives a complete
 * hypothesis with an rms residual within a quarter of `gate` (or 2σ), a second pass verifies
 * within twice `searchGate` (a triangle's exact fit can mispredict the other points of a noisy
 * single slice by more). Sorted best first by MSAC cost (so that a loose fit of every point
 * does not beat a tight fit of all but one), duplicate poses removed. Limits: needs 3 points of the slice on 3 distinct fiducials, not collinear; the
 * cost grows as n³ in the slice's points and as m³ in the pattern's fiducials. */
struct SearchStop
{
  double sigma = 0.0;  ///< the noise if known (mm): a complete fit within it ends the search
  bool   quick = false; ///< end at a complete fit found from two triangles (others will check it)
};
std::vector<PoseHypothesis>
SearchSlice(const FiducialPattern & pattern, const SliceObservation & slice, double searchGate, double gate, const SearchStop & stop);

/** Assign the points of every slice to the crossings predicted at `deviceFromImage`, one to
 * one, nearest first, within `gate` mm — widened to 3 standard deviations of the predicted
 * crossing when the pose `covariance` (may be null) and noise `sigma` are given. Given
 * labels (≥ 0) are honoured. Crossings count past a fiducial's ends by 6σ and 3 standard
 * deviations of the end's position under the covariance (not at all when neither is
 * known), at most two tube diameters. Points left over are stray (not returned). */
std::vector<LabelledPoint>
AssignLabels(const FiducialPattern &              pattern,
             const std::vector<SliceObservation> & slices,
             const RigidTransform &               deviceFromImage,
             double                               gate,
             const Matrix6 *                      covariance,
             double                               sigma);

/** True if the slice's points lie on one line (to 1e-6 of their spread) or are fewer than 3. */
bool
PointsCollinear(const SliceObservation & slice);

} // namespace cfr

#endif
