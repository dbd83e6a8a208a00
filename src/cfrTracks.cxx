/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrTracks.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <unordered_map>

namespace cfr
{
namespace
{
// The slices holding points, in order of height along their common normal, and every point in
// the stack's common in-plane coordinates; empty when the slices are not parallel.
struct Stack
{
  std::vector<int>      order;  // slice indices by height
  std::vector<double>   height; // per entry of order
  std::vector<int>      first;  // per entry of order: the global id of its first point
  std::vector<PointRef> refs;   // per global id
  std::vector<Vector2>  q;      // per global id
};

Stack
MakeStack(const std::vector<SliceObservation> & slices)
{
  Stack      stack;
  const auto withPoints = [&](int k) { return !slices[k].points.empty(); };
  int        reference = -1;
  for (int k = 0; k < static_cast<int>(slices.size()) && reference < 0; ++k)
  {
    reference = withPoints(k) ? k : -1;
  }
  if (reference < 0)
  {
    return stack;
  }
  const Vector3 n = slices[reference].plane.Normal();
  const Vector3 u = slices[reference].plane.u, v = slices[reference].plane.v;
  for (int k = 0; k < static_cast<int>(slices.size()); ++k)
  {
    if (!withPoints(k))
    {
      continue;
    }
    if (slices[k].plane.Normal().cross(n).norm() > 1e-3)
    {
      return Stack(); // oblique slices: no neighbours to link
    }
    stack.order.push_back(k);
  }
  std::stable_sort(stack.order.begin(), stack.order.end(), [&](int a, int b) {
    return slices[a].plane.origin.dot(n) < slices[b].plane.origin.dot(n);
  });
  for (int k : stack.order)
  {
    stack.height.push_back(slices[k].plane.origin.dot(n));
    stack.first.push_back(static_cast<int>(stack.refs.size()));
    for (int p = 0; p < static_cast<int>(slices[k].points.size()); ++p)
    {
      const Vector3 & y = slices[k].points[p].position;
      stack.refs.push_back({ k, p });
      stack.q.emplace_back(y.dot(u), y.dot(v));
    }
  }
  stack.first.push_back(static_cast<int>(stack.refs.size()));
  return stack;
}

// The points of one slice hashed into square cells: the nearest within a radius in O(1).
class PlaneGrid
{
public:
  PlaneGrid(const std::vector<Vector2> & q, int begin, int end, double cell)
    : m_Q(q)
    , m_Cell(cell)
  {
    for (int id = begin; id < end; ++id)
    {
      m_Cells[Key(Cell(q[id].x()), Cell(q[id].y()))].push_back(id);
    }
  }

  // The id of the point nearest x within `radius` (≤ the cell size), or -1.
  int
  Nearest(const Vector2 & x, double radius, double & distance) const
  {
    int        best = -1;
    const long cx = Cell(x.x()), cy = Cell(x.y());
    distance = radius;
    for (long i = cx - 1; i <= cx + 1; ++i)
    {
      for (long j = cy - 1; j <= cy + 1; ++j)
      {
        const auto found = m_Cells.find(Key(i, j));
        for (std::size_t k = 0; found != m_Cells.end() && k < found->second.size(); ++k)
        {
          const double d = (m_Q[found->second[k]] - x).norm();
          if (d <= distance)
          {
            distance = d;
            best = found->second[k];
          }
        }
      }
    }
    return best;
  }

private:
  long
  Cell(double x) const
  {
    return static_cast<long>(std::floor(x / m_Cell));
  }
  // Shifted as unsigned: a negative cell index shifted left is undefined behaviour.
  static unsigned long long
  Key(long i, long j)
  {
    return (static_cast<unsigned long long>(static_cast<unsigned int>(i)) << 32) | static_cast<unsigned int>(j);
  }
  const std::vector<Vector2> &                             m_Q;
  double                                                   m_Cell;
  std::unordered_map<unsigned long long, std::vector<int>> m_Cells;
};

struct Triplet
{
  double cost; // how far the third point misses the continuation, plus the tolerance per skipped slice
  int    a, b, c;
};

// Every (a, b, c) in slices i < j < l of the stack, neighbours up to maxGap apart, whose c
// continues a → b straight to within the tolerance.
std::vector<Triplet>
FindTriplets(const Stack & stack, const TrackOptions & options)
{
  std::vector<Triplet>   triplets;
  const int              levels = static_cast<int>(stack.order.size());
  const double           tol = options.tolerance;
  std::vector<PlaneGrid> grids;
  for (int l = 0; l < levels; ++l)
  {
    grids.emplace_back(stack.q, stack.first[l], stack.first[l + 1], std::max(tol, 1e-6));
  }
  for (int j = 1; j + 1 < levels; ++j)
  {
    for (int i = std::max(0, j - 1 - options.maxGap); i < j; ++i)
    {
      const double below = stack.height[j] - stack.height[i];
      for (int l = j + 1; l <= std::min(levels - 1, j + 1 + options.maxGap); ++l)
      {
        const double above = stack.height[l] - stack.height[j];
        if (!(below > 1e-9 && above > 1e-9))
        {
          continue;
        }
        const int gaps = (j - i - 1) + (l - j - 1);
        for (int a = stack.first[i]; a < stack.first[i + 1]; ++a)
        {
          for (int b = stack.first[j]; b < stack.first[j + 1]; ++b)
          {
            const Vector2 step = stack.q[b] - stack.q[a];
            if (step.norm() > options.maxSlope * below + tol)
            {
              continue;
            }
            double    miss = 0.0;
            const int c = grids[l].Nearest(stack.q[b] + step * (above / below), tol, miss);
            if (c >= 0)
            {
              triplets.push_back({ miss + tol * gaps, a, b, c });
            }
          }
        }
      }
    }
  }
  return triplets;
}
} // namespace

std::vector<Track>
LinkTracks(const std::vector<SliceObservation> & slices, const TrackOptions & options)
{
  const Stack          stack = MakeStack(slices);
  const int            n = static_cast<int>(stack.refs.size());
  std::vector<Triplet> triplets = FindTriplets(stack, options);
  std::sort(triplets.begin(), triplets.end(), [](const Triplet & x, const Triplet & y) {
    return x.cost < y.cost || (x.cost == y.cost && std::tie(x.a, x.b, x.c) < std::tie(y.a, y.b, y.c));
  });
  // Best first; a triplet joins only if it agrees with the links already made.
  std::vector<int> next(n, -1), prev(n, -1);
  const auto       free = [](int link, int want) { return link < 0 || link == want; };
  for (const Triplet & t : triplets)
  {
    if (free(next[t.a], t.b) && free(prev[t.b], t.a) && free(next[t.b], t.c) && free(prev[t.c], t.b))
    {
      next[t.a] = t.b;
      prev[t.b] = t.a;
      next[t.b] = t.c;
      prev[t.c] = t.b;
    }
  }
  std::vector<Track> tracks;
  for (int start = 0; start < n; ++start)
  {
    if (prev[start] >= 0 || next[start] < 0)
    {
      continue;
    }
    Track            track;
    std::vector<int> ids;
    for (int id = start; id >= 0; id = next[id])
    {
      ids.push_back(id);
      track.points.push_back(stack.refs[id]);
    }
    double sum = 0.0;
    for (std::size_t k = 2; k < ids.size(); ++k)
    {
      const auto h = [&](int id) {
        return slices[stack.refs[id].slice].plane.origin.dot(slices[stack.refs[ids[0]].slice].plane.Normal());
      };
      const double  below = h(ids[k - 1]) - h(ids[k - 2]), above = h(ids[k]) - h(ids[k - 1]);
      const Vector2 predicted = stack.q[ids[k - 1]] + (stack.q[ids[k - 1]] - stack.q[ids[k - 2]]) * (above / below);
      sum += (stack.q[ids[k]] - predicted).squaredNorm();
    }
    track.roughness = std::sqrt(sum / static_cast<double>(ids.size() - 2));
    tracks.push_back(std::move(track));
  }
  return tracks;
}

std::vector<std::vector<int>>
TrackMembership(const std::vector<SliceObservation> & slices, const std::vector<Track> & tracks)
{
  std::vector<std::vector<int>> member(slices.size());
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    member[k].assign(slices[k].points.size(), -1);
  }
  for (std::size_t t = 0; t < tracks.size(); ++t)
  {
    for (const PointRef & p : tracks[t].points)
    {
      member[p.slice][p.point] = static_cast<int>(t);
    }
  }
  return member;
}

} // namespace cfr
