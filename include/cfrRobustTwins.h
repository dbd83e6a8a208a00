/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRobustTwins_h
#define cfrRobustTwins_h

#include "cfrRobustSearch.h"

namespace cfr
{
namespace robust
{
/** Step 2: the twins of the winner (explanations.front()). A pose carried by one of the
 * pattern's near-symmetries (a motion carrying one fiducial onto another of its kind) labels
 * the same points with swapped fiducials, and its triangles may never be tried. Each twin is one
 * hypothesis of `budget`; one that leaves more than half of the winner's points farther than two
 * gates from every fiducial is dropped before it is explained (the pre-check); the others are
 * explained from scratch and added to `explanations` unless they explain fewer points than the
 * winner, leave the pose unfixed or repeat a pose already there. */
void
ExplainTwins(const SearchData & s, SearchBudget & budget, std::vector<Explanation> & explanations);

/** The twins of the winner (explanations.front()) under the pattern's exact symmetries
 * (FiducialPattern::Symmetries, the identity left out). Each labels the same points with the
 * fiducials the symmetry swaps and fits them as well (to a quarter of a tube), so the image cannot
 * tell it from the winner: each is an alternative, whatever the ranking made of it. A twin is the
 * explanation in `explanations` that places every fiducial within a tube of it, or else is
 * explained from the turned pose. */
std::vector<Explanation>
SymmetryTwins(const SearchData & s, const std::vector<Explanation> & explanations);

/** Whether the poses place every fiducial's midpoint within `distance` of each other. */
bool
PlaceFiducialsAlike(const FiducialPattern & pattern, const RigidTransform & a, const RigidTransform & b,
                    double distance);

} // namespace robust
} // namespace cfr

#endif
