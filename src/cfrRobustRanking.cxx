/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobustRanking.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace cfr
{
namespace robust
{
namespace
{
// With σ unknown, is `more` (a superset count of points) a plausible explanation next to
// `fewer`? Its extra sum of squares per extra coordinate against the noise `fewer` shows:
// F = (ΔSS / 2Δn) / (SS_fewer / dof_fewer) within the 99.9% quantile of F(2, dof_fewer)
// (closed form for 2 numerator degrees of freedom). Noise-free strays never pass (SS → 0).
bool
PlausiblyMore(const Explanation & more, const Explanation & fewer)
{
  const int extra = static_cast<int>(more.points.size()) - static_cast<int>(fewer.points.size());
  const int dof = 2 * static_cast<int>(fewer.points.size()) - 6;
  if (extra <= 0 || dof <= 0 || !more.refinement.converged)
  {
    return false;
  }
  const double quantile = 0.5 * dof * (std::pow(0.001, -2.0 / dof) - 1);
  const double F =
    (more.refinement.sumSquares - fewer.refinement.sumSquares) / (2.0 * extra) / (fewer.refinement.sumSquares / dof);
  return F <= quantile;
}

// With σ unknown, is `more` (more points, a different pose or strays taken in) implausibly loose
// next to `fewer`? Its residual variance against the one `fewer` shows, beyond the 99.9% quantile
// of F(dof_more, dof_fewer); `fewer` needs 5 points (4 degrees of freedom). Variances are floored
// at (1e-4 tube)², below which noise-free fits differ only by rounding.
bool
ImplausiblyLoose(const Explanation & more, const Explanation & fewer, double tube)
{
  const int dofMore = 2 * static_cast<int>(more.points.size()) - 6,
            dofFewer = 2 * static_cast<int>(fewer.points.size()) - 6;
  if (more.points.size() <= fewer.points.size() || dofFewer < 4 || !fewer.refinement.converged)
  {
    return false;
  }
  const double floor = std::pow(1e-4 * tube, 2);
  const double ratio =
    std::max(more.refinement.sumSquares / dofMore, floor) / std::max(fewer.refinement.sumSquares / dofFewer, floor);
  return ratio > FQuantile(dofMore, dofFewer, 1e-3);
}

// The noise the verdict expects: given, else what the image allows, else a quarter of a tube.
std::pair<double, std::string>
ExpectedNoise(const FiducialPattern & pattern, const SolverOptions & options)
{
  if (options.noiseSigma > 0)
  {
    return { options.noiseSigma, "given" };
  }
  if (options.expectedNoiseSigma > 0)
  {
    return { options.expectedNoiseSigma, "image" };
  }
  return { 0.25 * pattern.GetTubeDiameter(), "default" };
}
} // namespace

const Verdict &
Judge(const SearchData & s, const Explanation & e)
{
  if (!e.judged)
  {
    const auto [sigma, source] = ExpectedNoise(s.pattern, s.options);
    e.verdict = JudgePose(s.pattern,
                          s.slices,
                          e.deviceFromImage,
                          e.points,
                          e.refinement.residuals,
                          s.tracks,
                          s.gate,
                          sigma,
                          source,
                          s.options.verdict);
    e.judged = true;
  }
  return e.verdict;
}

namespace
{
// With σ unknown: promote the best-ranked explanation of more points that the leaner one's own
// noise makes plausible; conversely, a lean explanation whose tight fit shows the noise to be far
// below what the winner's extra points need: the winner has taken in strays, or is another pose.
void
PromoteByNoise(const SearchData & s, std::vector<Explanation> & e)
{
  for (std::size_t i = 1; i < e.size(); ++i)
  {
    if (PlausiblyMore(e[i], e.front()))
    {
      std::rotate(e.begin(), e.begin() + i, e.begin() + i + 1);
    }
  }
  for (std::size_t i = 1; i < e.size(); ++i)
  {
    if (ImplausiblyLoose(e.front(), e[i], s.pattern.GetTubeDiameter()))
    {
      std::rotate(e.begin(), e.begin() + i, e.begin() + i + 1);
      break;
    }
  }
}

// The same test against the winner without its worst point: a stray just past a fiducial's
// end, taken for its crossing, inflates σ, which widens the end margin that admits it (noise-
// free sparse sets with strays were Converged 0.7–3.4 mm off so, every true point right).
void
PromoteLeanWinner(const SearchData & s, Ranking & ranking)
{
  std::vector<Explanation> & e = ranking.explanations;
  if (e.empty() || e.front().points.size() < 6)
  {
    return;
  }
  const Explanation &          winner = e.front();
  const std::vector<Vector2> & r = winner.refinement.residuals;
  const auto                   worst = std::max_element(
    r.begin(), r.end(), [](const Vector2 & x, const Vector2 & z) { return x.squaredNorm() < z.squaredNorm(); });
  PoseHypothesis lean;
  lean.deviceFromImage = winner.deviceFromImage;
  lean.labels = winner.points;
  lean.labels.erase(lean.labels.begin() + (worst - r.begin()));
  if (!ranking.lean || !SameHypothesis(ranking.lean->first, lean))
  {
    ranking.lean.emplace(lean, Explain(s.pattern, s.slices, lean, s.options, s.gate));
  }
  Explanation x = ranking.lean->second;
  if (x.refinement.valid && ImplausiblyLoose(winner, x, s.pattern.GetTubeDiameter()))
  {
    x.sources = winner.sources;
    e.insert(e.begin(), std::move(x));
  }
}
} // namespace

// Best first by MSAC cost; with σ unknown the MSAC cap (half a tube) may drop a genuine
// crossing for a tighter fit of fewer points at high noise (PromoteByNoise, PromoteLeanWinner).
void
Rank(const SearchData & s, Ranking & ranking)
{
  std::vector<Explanation> & e = ranking.explanations;
  std::stable_sort(e.begin(), e.end(), Better);
  if (!(s.options.noiseSigma > 0))
  {
    PromoteByNoise(s, e);
    PromoteLeanWinner(s, ranking);
  }
  // A pose that predicts crossings where the slices show nothing explains less than its cost
  // says: those that explain the frame (Verdict (b)) go first.
  for (const Explanation & x : e)
  {
    Judge(s, x);
  }
  std::stable_partition(e.begin(), e.end(), [](const Explanation & x) { return x.verdict.explainsFrame; });
}

} // namespace robust
} // namespace cfr
