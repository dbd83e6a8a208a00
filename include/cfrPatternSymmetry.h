/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrPatternSymmetry_h
#define cfrPatternSymmetry_h

#include "cfrGeometry.h"

#include <vector>

namespace cfr
{
class FiducialPattern;

/** \class PatternSymmetry
 * \brief One rigid motion of the device frame that maps a pattern onto itself: `motion` carries
 * fiducial i onto fiducial `permutation[i]` (its samples within the tolerance, `reversed[i]`
 * if it runs the other way along it). For a pose P (device_from_image) of an image, motion ∘ P
 * explains the same image as well as P does.
 * \ingroup CurveFiducialRegistration
 */
struct PatternSymmetry
{
  RigidTransform    motion;
  std::vector<int>  permutation;
  std::vector<char> reversed;
  double            deviation = 0.0; ///< mm: the largest distance of a mapped sample from its image
};

/** The symmetry group of `pattern`: every rigid motion that maps each fiducial, as a curve over
 * its range, onto a fiducial of the same kind and tube diameter, each of 17 samples at equal
 * fractions of its range within a quarter of the thinner tube of its image's sample (the curves
 * then image as the same tubes). Candidates come from two base fiducials (the first, and the
 * first whose samples with it span a plane) mapped onto every pair of fiducials that match their
 * kinds, diameters, lengths and the distance between their midpoints, each either way along:
 * at most 4 n² candidates, each checked against every fiducial. The identity comes first, the
 * others in candidate order: deterministic. FiducialPattern::Symmetries caches it. */
std::vector<PatternSymmetry>
FindPatternSymmetries(const FiducialPattern & pattern);

/** The rotation angle of a motion, in degrees (0 for the identity, 180 for a half turn). */
double
RotationAngleDegrees(const RigidTransform & motion);

} // namespace cfr

#endif
