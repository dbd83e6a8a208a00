/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrOrientedBox_h
#define cfrOrientedBox_h

#include "cfrGeometry.h"

#include <vector>

namespace cfr
{
/** \class OrientedBox
 * \brief A box of any orientation in the image frame (LPS mm): its centre, its half-widths
 * along its own axes, and those axes as the orthonormal columns of `axes`. A 3D Slicer ROI
 * is such a box; an axis-aligned one has axes = identity.
 * \ingroup CurveFiducialRegistration
 */
struct OrientedBox
{
  Vector3 center = Vector3::Zero();
  Vector3 radius = Vector3::Zero(); ///< half-widths along axes.col(0), col(1), col(2)
  Matrix3 axes = Matrix3::Identity();

  /** Inside or on the boundary. */
  bool
  Contains(const Vector3 & point) const;
  /** The smallest axis-aligned box holding this one: its lower and upper corners. */
  void
  Bounds(Vector3 & lower, Vector3 & upper) const;
  bool
  IsAxisAligned() const;
  /** The axis-aligned box with these two opposite corners (in any order). */
  static OrientedBox
  FromCorners(const Vector3 & a, const Vector3 & b);
};

/** The box from the numbers a CLI region parameter carries: 6 (cx,cy,cz,rx,ry,rz: centre and
 * half-widths of an axis-aligned box) or 15 (the same, then the 3×3 axes matrix row by row,
 * its columns the box's axes: 3D Slicer's layout for a rotated ROI). The axes must be
 * orthonormal to within 1e-4 (Slicer prints six significant digits) and are then made exactly
 * so; the half-widths must be positive. Throws std::invalid_argument saying what the numbers
 * need ("needs positive half-widths rx,ry,rz", ...), for the caller to prefix with their name. */
OrientedBox
OrientedBoxFromNumbers(const std::vector<double> & numbers);

} // namespace cfr

#endif
