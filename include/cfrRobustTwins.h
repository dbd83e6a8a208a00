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

} // namespace robust
} // namespace cfr

#endif
