/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrAbsoluteOrientation_h
#define cfrAbsoluteOrientation_h

#include "cfrGeometry.h"

#include <optional>

namespace cfr
{
/** Horn's closed-form absolute orientation with unit quaternions (Horn 1987, J. Opt. Soc.
 * Am. A 4(4):629): the rigid T minimising Σ w_i |to_i − T(from_i)|². Needs n ≥ 3 pairs not
 * all on one line (coplanar sets are fine); returns nothing for fewer or collinear points.
 * `weights` may be empty (all 1). */
std::optional<RigidTransform>
AbsoluteOrientation(const std::vector<Vector3> & from, const std::vector<Vector3> & to,
                    const std::vector<double> & weights = {});

} // namespace cfr

#endif
