/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrCorrespondenceSearch_h
#define cfrCorrespondenceSearch_h

#include "cfrPoseRefinement.h"
#include "cfrSearchBudget.h"
#include "cfrTracks.h"

namespace cfr
{
/** \class PoseHypothesis
 * \brief A pose from three hypothesised correspondences, verified on the slices searched.
 * \ingroup CurveFiducialRegistration
 */
struct PoseHypothesis
{
  RigidTransform             deviceFromImage;
  int                        inliers = 0;   ///< points within the gate of a predicted crossing (one to one per slice)
  int                        predicted = 0; ///< the crossings predicted in the slices
  double                     sumSquares = 0.0; ///< of the inliers' distances (mm²)
  double                     cost = 0.0; ///< MSAC: Σ over the points of min(d², T²), T = gate / 2, unmatched T²
  std::vector<LabelledPoint> labels; ///< the matched points (slice: index in the slices searched), by slice and point
};

/** \class SearchStop
 * \brief When a triangle search may end before it has tried every triangle.
 * \ingroup CurveFiducialRegistration
 */
struct SearchStop
{
  double sigma = 0.0;    ///< the noise if known (mm): a complete fit within it ends the search
  double expected = 0.0; ///< else the noise the image allows, if known (mm): the same, for the fit that ends it
  int    firstRound = 0; ///< the first round of triangles among this many leading points (the likeliest), 0: 12
  bool   quick = false;  ///< end at a complete fit found from two triangles (others will check it)
};

/** Every pose that places three of the slice's points on three fiducials (DistanceTriangleSolver,
 * to within 3√2σ, or half a tube when σ is unknown), verified by predicting the slice's crossings
 * and matching its points one to one within `searchGate` (mm); those matching ≥ 4 points are
 * refined on the slice (RefinePose) and re-verified within `gate`, their crossings continued past
 * the fiducials' ends by their own covariance as AssignLabels will (a noisy single slice's fit can
 * put a crossing past an end). Triangles are tried largest first among the first 12 points, then
 * among the first 24, 48, … (so the budget, not the number of points, bounds the work: order the
 * points likeliest first) — within a round, triangles that more than 512 triples can hold after the
 * others, fewest first — each against every ordered triple of distinct fiducials that can hold
 * it (given labels restrict them); such a dear triangle tries first the triples the complete
 * hypotheses found so far give its corners, and ends at its first complete hypothesis. A hypothesis is complete when it
 * explains every crossing it predicts inside the slices' fields, or every point, and ≥ min(points, fiducials) points;
 * the search stops at a complete one that two triangles produced and that fits within the noise (σ given, or else the σ
 * the image allows: a generous χ² bound; unknown: a tenth of a tube per point) or, if `stop.quick`, at any such one; or
 * when `budget` is spent (one hypothesis per triangle solved against a triple); else after every triangle. If no
 * triangle gives a complete hypothesis with an rms residual within a quarter of `gate` (or 2σ), a second pass verifies
 * within twice `searchGate` (a triangle's exact fit can mispredict the other points of a noisy single slice by more).
 * Sorted best first by MSAC cost (so that a loose fit of every point does not beat a tight fit of all but one),
 * duplicate poses removed. Limits: needs 3 points of the slice on 3 distinct fiducials, not collinear. */
std::vector<PoseHypothesis>
SearchSlice(const FiducialPattern & pattern, const SliceObservation & slice, double searchGate, double gate,
            const SearchStop & stop, SearchBudget & budget);

/** The same search with triangles whose corners lie in different slices, for sparse data (no
 * slice with the 4 points SearchSlice needs, e.g. slices through a frame's ends). The corners are
 * taken from `pool` (likeliest first: points on long tracks); `poolTrack` gives each one's track
 * (-1: none). Two corners on one track are placed on one fiducial, corners on two tracks or in
 * one slice on two; an untracked corner in another slice may share a fiducial (two slices
 * crossing one rod). Every hypothesis is verified on all `slices`, the empty ones too (crossings
 * predicted where nothing was seen count against it). With `pairsOfTracks`, only triangles
 * with two corners on one track (a fiducial's direction) and the third on another: quadratic,
 * not cubic, in the tracks. */
std::vector<PoseHypothesis>
SearchAcrossSlices(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                   const std::vector<PointRef> & pool, const std::vector<int> & poolTrack, double searchGate,
                   double gate, const SearchStop & stop, SearchBudget & budget, bool pairsOfTracks = false);

/** Assign the points of every slice to the crossings predicted at `deviceFromImage`, one to
 * one, nearest first, within `gate` mm — widened to 3 standard deviations of the predicted
 * crossing when the pose `covariance` (may be null) and noise `sigma` are given. Given
 * labels (≥ 0) are honoured. Crossings count past a fiducial's ends by 6σ and 3 standard
 * deviations of the end's position under the covariance (not at all when neither is
 * known), at most two tube diameters. Points left over are stray (not returned). */
std::vector<LabelledPoint>
AssignLabels(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
             const RigidTransform & deviceFromImage, double gate, const Matrix6 * covariance, double sigma);

/** How far crossings continue past the fiducials' ends when assigning points: 6σ and 3 standard
 * deviations of an end under `covariance` (may be null), at most two tube diameters. */
double
EndMargin(const FiducialPattern & pattern, const Matrix6 * covariance, double sigma);

/** True if the slice's points lie on one line (to 1e-6 of their spread) or are fewer than 3. */
bool
PointsCollinear(const SliceObservation & slice);

} // namespace cfr

#endif
