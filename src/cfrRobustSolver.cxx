/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobustSolver.h"

#include "cfrEnumNames.h"
#include "cfrRobustRanking.h"
#include "cfrRobustResult.h"
#include "cfrRobustSearch.h"
#include "cfrRobustTwins.h"
#include "cfrPoseAssessment.h"
#include "cfrScaleCheck.h"

#include <string>

namespace cfr
{
namespace
{
constexpr EnumNames<SearchEnd, 4> SearchEndNames{ { { SearchEnd::NotRun, "not-run" },
                                                    { SearchEnd::Finished, "finished" },
                                                    { SearchEnd::HypothesisBudget, "hypothesis-budget" },
                                                    { SearchEnd::TimeLimit, "time-limit" } } };

using robust::Ranking;
using robust::SearchCounts;
using robust::SearchData;

// Steps 1 and 2 (cfrRobustSearch.h, cfrRobustTwins.h), each followed by a ranking.
void
SearchExplanations(const SearchData & s, SearchBudget & budget, SearchCounts & counts, Ranking & ranking)
{
  robust::ExplainFromSlices(s, budget, counts, ranking.explanations);
  robust::Rank(s, ranking);
  // Triangles across slices when no two seeds agree — unless two seeds were clean (all their
  // blobs on tracks) and still found nothing that agrees: then the pattern is not these tracks'.
  if (robust::StackedSlices(s.slices) > 1 && !budget.Spent() && counts.cleanSeeds < 2 &&
      (ranking.explanations.empty() || !robust::Confirmed(s, ranking.explanations.front())))
  {
    robust::ExplainAcrossSlices(s, budget, counts, ranking.explanations);
    robust::Rank(s, ranking);
  }
  if (!ranking.explanations.empty())
  {
    robust::ExplainTwins(s, budget, ranking.explanations);
    robust::Rank(s, ranking);
  }
}

// Why nothing explains the points: the search ended unfinished, the points are collinear, or no
// frame is there.
PoseResult
RefuseUnexplained(const std::vector<SliceObservation> & slices, const SearchBudget & budget)
{
  if (budget.Spent())
  {
    return robust::Refuse(PoseStatus::BudgetSpent,
                          "the search stopped on " + budget.Why() +
                            " before any placement of the pattern explained the points",
                          slices);
  }
  if (robust::OnOneLine(slices))
  {
    return robust::Refuse(
      PoseStatus::UnderDetermined, "all points lie on one line (collinear): no pose can be fixed from them", slices);
  }
  return robust::Refuse(PoseStatus::NoFrame, "no frame found: no placement of the pattern explains the points", slices);
}

// The winner as the result, its status decided (steps 3 and 4); a posed result's scale checked.
PoseResult
ReportWinner(const SearchData & s, const SearchBudget & budget, const Ranking & ranking)
{
  PoseResult result = robust::Report(s, ranking.explanations);
  robust::Decide(s, budget, ranking.explanations.front(), result);
  const bool posed = result.status != PoseStatus::UnderDetermined && result.status != PoseStatus::NoFrame &&
                     result.status != PoseStatus::BudgetSpent;
  if (posed)
  {
    const robust::Explanation & best = ranking.explanations.front();
    AssessPose(s.pattern,
               s.slices,
               best.points,
               best.refinement.residuals,
               EstimateTrackNoise(s.slices, s.tracks),
               best.sigma,
               s.options,
               result);
  }
  return result;
}

SearchEnd
EndOf(const SearchBudget & budget)
{
  if (!budget.Spent())
  {
    return SearchEnd::Finished;
  }
  return budget.TimedOut() ? SearchEnd::TimeLimit : SearchEnd::HypothesisBudget;
}

SearchSummary
Summarize(const SearchBudget & budget, const SearchData & s, const SearchCounts & counts)
{
  SearchSummary summary;
  summary.hypotheses = budget.Used();
  summary.budget = s.options.limits.maxHypotheses;
  summary.seconds = budget.Seconds();
  summary.budgetSpent = budget.Spent();
  summary.end = EndOf(budget);
  summary.spent = budget.Why();
  summary.tracks = static_cast<int>(s.tracks.size());
  summary.seeds = counts.seeds;
  summary.acrossSlices = counts.across;
  return summary;
}
} // namespace

const char *
ToString(SearchEnd end)
{
  return NameOf(SearchEndNames, end, "not-run");
}

PoseResult
SolveRobust(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
            const SolverOptions & options)
{
  if (pattern.size() < 3)
  {
    return robust::Refuse(PoseStatus::Failed, "the pattern has fewer than 3 fiducials", slices);
  }
  const int total = CountPoints(slices);
  if (total < 4)
  {
    return robust::Refuse(
      PoseStatus::UnderDetermined,
      "only " + std::to_string(total) +
        " point(s) in all slices: at least 4 are needed to fix a pose and verify its correspondence",
      slices);
  }
  SearchBudget     budget(options.limits.maxHypotheses, options.limits.timeLimit);
  const SearchData s = robust::PrepareSearch(pattern, slices, options);
  SearchCounts     counts;
  Ranking          ranking;
  SearchExplanations(s, budget, counts, ranking);
  PoseResult result =
    ranking.explanations.empty() ? RefuseUnexplained(slices, budget) : ReportWinner(s, budget, ranking);
  result.search = Summarize(budget, s, counts);
  return result;
}

} // namespace cfr
