/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrCrossingBias_h
#define cfrCrossingBias_h

#include "cfrCrossingModel.h"
#include "cfrPoseSolver.h"

#include <vector>

namespace cfr
{
/** The variance (mm²) along the slice normal of a slice profile of full width `thickness` that
 * is flat between the slice's faces (what a slab of that thickness integrates): T²/12. */
inline double
BoxProfileVariance(double thickness)
{
  return thickness * thickness / 12.0;
}

/** The offset, in the slice's (u, v) axes (mm), of the centroid of a tube of radius r in a slab
 * from the crossing of its centre line with the slab's mid-plane, to first order in the curve's
 * curvature: σ² (a₁ p₁ + ½ p₂), what the slab integrates, plus a term in r² from the tube's own
 * width. p₁, p₂ are the in-plane first and second derivatives of the centre line's crossing with
 * the plane at height z over the mid-plane, a₁ the derivative of the logarithm of the
 * cross-section's area (∝ 1 / cos of the tube's tilt) with z. For a line every term vanishes:
 * the slab is centrally symmetric about the crossing. `device` is the plane at the pose
 * (PlaneInDevice), `s` the crossing's parameter (EvaluateCrossing), `profileVariance` σ² of the
 * slice profile (BoxProfileVariance). Zero if the curve runs (nearly) parallel to the plane. */
Vector2
CrossingCentroidOffset(const FiducialCurve & curve, const PlaneAtPose & device, double s, double profileVariance,
                       double tubeRadius);

/** The length (mm) of a tube's cross-section in a plane along its longest axis: the diameter
 * over the cosine of the angle between the tangent `h` and the normal `N`. */
double
CrossSectionLength(double tubeDiameter, const Vector3 & h, const Vector3 & N);

/** \class CrossingBiasCorrection
 * \brief What biases each labelled point of a pose result, in image space: the centroid offset
 * CrossingCentroidOffset predicts (the slab's centroid is the crossing plus it, so
 * `observed − offset` is an unbiased estimate of the crossing), and whether another fiducial's
 * crossing lies so near that the two cross-sections touch (a merged blob's centroid lies between
 * the two, up to a tube diameter off either: no offset corrects it).
 * \ingroup CurveFiducialRegistration
 */
struct CrossingBiasCorrection
{
  /** Per slice and point, as `slices`: the offset (image frame, mm); zero for a point with no
   * label or no crossing. */
  std::vector<std::vector<Vector3>> offsets;
  /** Per slice and point: its cross-section touches another fiducial's (see `crowdingMargin`). */
  std::vector<std::vector<bool>> crowded;
  double                         largest = 0.0; ///< the largest offset's length (mm)
  int                            corrected = 0; ///< points with a nonzero offset
  int                            crowdedPoints = 0;
};

/** The offsets of every point `result` labels (result.slices[k].labels, as `slices`), at its
 * pose, for slices of profile variance `profileVariance` (mm², BoxProfileVariance); a point is
 * crowded when another fiducial crosses its slice (up to a tube diameter past its ends) nearer
 * than the half-lengths of the two cross-sections (CrossSectionLength) and `crowdingMargin`
 * (mm: how far a detector grows a blob on either side, e.g. two pixels each) together. */
CrossingBiasCorrection
PredictCrossingBias(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                    const PoseResult & result, double profileVariance, double crowdingMargin);

} // namespace cfr

#endif
