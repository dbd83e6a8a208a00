/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRobustResult_h
#define cfrRobustResult_h

#include "cfrRobustSearch.h"

namespace cfr
{
namespace robust
{
/** Step 3: the best explanation (the first of the ranked `explanations`) as a result: its pose,
 * slices, covariance and predicted TRE, and the other explanations with as many points that fit
 * it about as well, or that fit the points better but were ranked behind it: the alternatives. */
PoseResult
Report(const SearchData & s, const std::vector<Explanation> & explanations);

/** Step 4: the verdict on `best` and the status with its message. Converged only for a pose
 * that fits within the expected noise, explains the frame and is significant against chance
 * (cfrVerdict.h), found by a search that ran to its end (`budget` not spent). */
void
Decide(const SearchData & s, const SearchBudget & budget, const Explanation & best, PoseResult & result);

/** A result without a pose: `status`, `message`, and every slice dropped for it. */
PoseResult
Refuse(PoseStatus status, const std::string & message, const std::vector<SliceObservation> & slices);

/** True if every point of every slice lies on one line (to 1e-6 of their spread). */
bool
OnOneLine(const std::vector<SliceObservation> & slices);

} // namespace robust
} // namespace cfr

#endif
