/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobustSearch.h"

#include "cfrRobustRanking.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <tuple>

namespace cfr
{
namespace robust
{
namespace
{
int
TrackedPoints(const SearchData & s, int k)
{
  return static_cast<int>(std::count_if(s.member[k].begin(), s.member[k].end(), [](int t) { return t >= 0; }));
}

// Seeds by fit, not by blob count: slices whose points join tracks, as many as the pattern has
// fiducials, on the longest tracks, with the fewest blobs that join none (a slice full of streaks
// is the worst seed; with dozens of strays per slice, chance tracks join many of them);
// then nearest the middle of the tracked slices (their hypotheses reach all slices best).
// Without tracks, slices with as many points as the pattern has fiducials, the cleanest first.
// A slice needs 4 points (3 fix a pose, one verifies it) and 3 off one line.
std::vector<int>
SeedOrder(const SearchData & s)
{
  const int        m = static_cast<int>(s.pattern.size());
  const bool       tracked = !s.tracks.empty();
  std::vector<int> order;
  int              low = static_cast<int>(s.slices.size()), high = -1;
  for (int k = 0; k < static_cast<int>(s.slices.size()); ++k)
  {
    if (s.slices[k].points.size() >= 4 && !PointsCollinear(s.slices[k]))
    {
      order.push_back(k);
    }
    if (!tracked || TrackedPoints(s, k) > 0)
    {
      low = std::min(low, k);
      high = std::max(high, k);
    }
  }
  const double middle = 0.5 * (low + high);
  // How long the slice's m longest tracks are: a fiducial's track runs through every slice
  // that cuts it, a chance track of strays through a few.
  const auto strength = [&](int k) {
    std::vector<int> lengths;
    for (const int t : s.member[k])
    {
      lengths.push_back(t >= 0 ? static_cast<int>(s.tracks[t].points.size()) : 0);
    }
    std::sort(lengths.rbegin(), lengths.rend());
    return std::accumulate(lengths.begin(), lengths.begin() + std::min<std::size_t>(m, lengths.size()), 0);
  };
  const auto key = [&](int k) {
    const int n = static_cast<int>(s.slices[k].points.size()), t = tracked ? TrackedPoints(s, k) : n;
    return std::make_tuple(-std::min(t, m), -strength(k), n - t, tracked ? 0 : n, std::abs(k - middle));
  };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return key(a) < key(b); });
  return order;
}

// The slice a seed is searched in: its tracked points alone when at least 4 of its points join
// tracks and some do not (blobs that join no track are unlikely fiducials), else all of it; the
// points on the longest tracks first (the triangle search takes its first rounds among the first
// points: a fiducial's track runs through many slices, a stray's chance track through few, so
// with dozens of blobs per slice the frame's triangles come first); `map` takes its points back
// to the slice's.
SliceObservation
SeedSlice(const SearchData & s, int k, bool tracksOnly, std::vector<int> & map)
{
  SliceObservation seed = s.slices[k];
  map.clear();
  seed.points.clear();
  const auto length = [&](int p) {
    return s.member[k][p] >= 0 ? static_cast<int>(s.tracks[s.member[k][p]].points.size()) : 0;
  };
  for (int p = 0; p < static_cast<int>(s.slices[k].points.size()); ++p)
  {
    if (!tracksOnly || s.member[k][p] >= 0)
    {
      map.push_back(p);
    }
  }
  std::stable_sort(map.begin(), map.end(), [&](int a, int b) { return length(a) > length(b); });
  for (const int p : map)
  {
    seed.points.push_back(s.slices[k].points[p]);
  }
  return seed;
}

// The strongest few hypotheses compete over all slices: those that fit their slices about as
// well as the best (cost within 25 × the best's own noise estimate, floored at 1% of a tube; or
// within one point's cap, so that a hypothesis missing a point still runs), and the best 4 that
// explain more points than the best — one correspondence of a noisy single slice can have two
// minima, and the worse one's triangle may rank first (a set where only the first was explained
// converged 86 mm from the truth while the true minimum fitted better).
void
ExplainStrongest(const SearchData & s, const std::vector<PoseHypothesis> & found, int source,
                 std::vector<Explanation> & explanations)
{
  const double gate = s.gate, sigma = s.options.noiseSigma;
  const int    dof = std::max(1, 2 * found.front().inliers - 6);
  const double variance = std::max(found.front().sumSquares / dof, std::pow(0.01 * s.pattern.GetTubeDiameter(), 2));
  const double slack = std::max(25 * std::max(variance, sigma * sigma), 0.25 * gate * gate);
  int          richer = 0; // hypotheses with more inliers than the best that have run
  for (std::size_t h = 0; h < found.size(); ++h)
  {
    const bool strong = h < 4 && found[h].cost <= found.front().cost + slack;
    const bool more = richer < 4 && found[h].inliers > found.front().inliers;
    if (!strong && !more)
    {
      continue;
    }
    richer += more;
    Explanation e = Explain(s.pattern, s.slices, found[h], s.options, gate);
    if (!e.refinement.valid)
    {
      continue;
    }
    // Seeds that lead to one pose (to within its uncertainty) confirm each other.
    e.sources.insert(source);
    bool duplicate = false;
    for (Explanation & x : explanations)
    {
      if (SamePose(x.deviceFromImage, e.deviceFromImage) || WithinUncertainty(x, e.deviceFromImage))
      {
        x.sources.insert(source);
        e.sources.insert(x.sources.begin(), x.sources.end());
        duplicate = duplicate || SamePose(x.deviceFromImage, e.deviceFromImage);
      }
    }
    if (!duplicate)
    {
      explanations.push_back(std::move(e));
    }
  }
}

// True if the explanation finds (nearly) every crossing it predicts where a blob must show.
bool
Covers(const SearchData & s, const Explanation & e)
{
  const Verdict & v = Judge(s, e);
  return v.crossingsFound >= 0.95 * v.crossingsPredicted;
}

// Slices with points: from this many on, a frame in the slices shows as tracks.
constexpr int MinStackForTracks = 8;
} // namespace

SearchData
PrepareSearch(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
              const SolverOptions & options)
{
  SearchData s{ pattern, slices, options };
  s.gate =
    options.outlierDistance > 0 ? options.outlierDistance : std::max(pattern.GetTubeDiameter(), 6 * options.noiseSigma);
  // A track may bend by half a tube between three slices (a helix seen through widely spaced
  // slices), plus what the noise moves three centroids.
  const double sigma = options.noiseSigma > 0           ? options.noiseSigma
                       : options.expectedNoiseSigma > 0 ? options.expectedNoiseSigma
                                                        : 0.05 * pattern.GetTubeDiameter();
  TrackOptions to;
  to.tolerance = 0.5 * pattern.GetTubeDiameter() + 3 * std::sqrt(6.0) * sigma;
  s.tracks = LinkTracks(slices, to);
  s.member = TrackMembership(slices, s.tracks);
  return s;
}

// Confirmed: two seeds led to the same pose, and it covers every slice. Short of that, another
// slice or a sparse set's points across slices may tell a better story.
bool
Confirmed(const SearchData & s, const Explanation & e)
{
  return e.sources.size() >= 2 && Covers(s, e);
}

// Step 1a: up to three seed slices, each searched on its own (SearchSlice), their strongest
// hypotheses explained over all slices. With several slices a seed's search may be quick, the
// other slices judge its hypotheses; once two seeds have run, an explanation that covers every
// slice ends the search.
void
ExplainFromSlices(const SearchData & s, SearchBudget & budget, SearchCounts & counts,
                  std::vector<Explanation> & explanations)
{
  SearchStop stop;
  stop.sigma = s.options.noiseSigma;
  stop.expected = s.options.expectedNoiseSigma;
  stop.quick = s.slices.size() > 1;
  for (const int k : SeedOrder(s))
  {
    if (counts.seeds >= 3 || budget.Spent())
    {
      break;
    }
    const int tracked = TrackedPoints(s, k);
    // The points on tracks lead (SeedSlice): the first triangles among them alone, lest a chance
    // fit of strays end the seed's search first (32 strays per slice did so in every seed).
    stop.firstRound = tracked >= 4 ? std::min({ tracked, static_cast<int>(s.pattern.size()), 12 }) : 0;
    std::vector<int>            map;
    std::vector<PoseHypothesis> found;
    for (const bool tracksOnly : { true, false })
    {
      if (tracksOnly && !(tracked >= 4 && tracked < static_cast<int>(s.slices[k].points.size())))
      {
        continue;
      }
      found = SearchSlice(s.pattern, SeedSlice(s, k, tracksOnly, map), 2 * s.gate, s.gate, stop, budget);
      if (!found.empty() && found.front().inliers >= 4)
      {
        break;
      }
    }
    if (found.empty() || found.front().inliers < 3)
    {
      continue;
    }
    for (PoseHypothesis & h : found)
    {
      for (LabelledPoint & p : h.labels)
      {
        p.slice = k;
        p.point = map[p.point];
      }
    }
    ++counts.seeds;
    counts.cleanSeeds += tracked == static_cast<int>(s.slices[k].points.size());
    ExplainStrongest(s, found, k, explanations);
    if (s.slices.size() > 1 && Confirmed(s, *std::min_element(explanations.begin(), explanations.end(), Better)))
    {
      break;
    }
  }
}


int
StackedSlices(const std::vector<SliceObservation> & slices)
{
  return static_cast<int>(
    std::count_if(slices.begin(), slices.end(), [](const SliceObservation & x) { return !x.points.empty(); }));
}

// Step 1b, for sparse data (no seed slice, or none explained the set): triangles whose corners
// lie in different slices, taken first from the ends and then the middles of the longest
// tracks (a track is one fiducial's path: its two ends fix that fiducial's direction), then the
// points that join no track.
void
ExplainAcrossSlices(const SearchData & s, SearchBudget & budget, SearchCounts & counts,
                    std::vector<Explanation> & explanations)
{
  std::vector<int> order(s.tracks.size());
  for (std::size_t t = 0; t < order.size(); ++t)
  {
    order[t] = static_cast<int>(t);
  }
  std::stable_sort(
    order.begin(), order.end(), [&](int a, int b) { return s.tracks[a].points.size() > s.tracks[b].points.size(); });
  std::vector<PointRef> pool;
  std::vector<int>      poolTrack;
  // Through a stack of many slices a frame shows as tracks: pairs of them (two ends of one, an
  // end of another) fix every hypothesis worth trying; triangles of three tracks or of blobs
  // that join none (cubic in them) are left out. Frameless volumes of 15–40 blobs spent the
  // whole budget on those.
  const bool stack = !s.tracks.empty() && StackedSlices(s.slices) >= MinStackForTracks;
  for (const bool ends : { true, false })
  {
    for (int t : order)
    {
      if (stack && !ends)
      {
        break;
      }
      const std::vector<PointRef> & p = s.tracks[t].points;
      for (std::size_t i = 0; i < p.size(); ++i)
      {
        if ((i == 0 || i + 1 == p.size()) == ends)
        {
          pool.push_back(p[i]);
          poolTrack.push_back(t);
        }
      }
    }
  }
  for (int k = 0; k < static_cast<int>(s.slices.size()) && !stack; ++k)
  {
    for (int p = 0; p < static_cast<int>(s.slices[k].points.size()); ++p)
    {
      if (s.member[k][p] < 0)
      {
        pool.push_back({ k, p });
        poolTrack.push_back(-1);
      }
    }
  }
  SearchStop stop;
  stop.sigma = s.options.noiseSigma;
  stop.expected = s.options.expectedNoiseSigma;
  counts.across = true;
  const std::vector<PoseHypothesis> found =
    SearchAcrossSlices(s.pattern, s.slices, pool, poolTrack, 2 * s.gate, s.gate, stop, budget, stack);
  if (!found.empty() && found.front().inliers >= 4)
  {
    ExplainStrongest(s, found, -1, explanations);
  }
}

} // namespace robust
} // namespace cfr
