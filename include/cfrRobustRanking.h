/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRobustRanking_h
#define cfrRobustRanking_h

#include "cfrRobustSearch.h"

#include <optional>
#include <utility>

namespace cfr
{
namespace robust
{
/** \class Ranking
 * \brief The explanations found, best first once ranked (Rank), and the last lean explanation
 * Rank tried with its hypothesis: Explain depends on nothing else, so a winner that stays the
 * winner is judged by the same lean explanation in each Rank.
 * \ingroup CurveFiducialRegistration
 */
struct Ranking
{
  std::vector<Explanation>                              explanations;
  std::optional<std::pair<PoseHypothesis, Explanation>> lean;
};

/** The absolute verdict on an explanation (JudgePose, cfrVerdict.h) against the noise the
 * verdict expects (given, else what the image allows, else a quarter of a tube); judged once
 * and kept in the explanation. */
const Verdict &
Judge(const SearchData & s, const Explanation & e);

/** Best first by MSAC cost (Better); with σ unknown the MSAC cap (half a tube) may drop a
 * genuine crossing for a tighter fit of fewer points at high noise: the best-ranked explanation
 * of more points that the leaner one's own noise makes plausible is promoted, and a lean one
 * whose tight fit shows the winner's extra points implausible goes first. Then those that
 * explain the frame (Verdict (b)) go first. */
void
Rank(const SearchData & s, Ranking & ranking);

} // namespace robust
} // namespace cfr

#endif
