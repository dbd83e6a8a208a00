/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobustTwins.h"

#include "cfrAbsoluteOrientation.h"
#include "cfrFiducialPattern.h"
#include "cfrCramerRao.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <unordered_map>

namespace cfr
{
namespace robust
{
namespace
{
// The motion (device frame) that best carries fiducial i onto fiducial j of the same kind,
// sampled at equal fractions of their parameter ranges, either way along; where the samples lie
// on a line, the pattern's centre kept in place fixes the turn about it. The paper frame's
// half-turn about its axis so carries helix 2 onto 4 and 3 onto 5 (their pitches differ by 5%).
std::optional<RigidTransform>
FiducialMotion(const FiducialPattern & pattern, std::size_t i, std::size_t j, bool reversed, const Vector3 & centre)
{
  constexpr int samples = 32;
  const auto    sample = [&](std::size_t f, bool back) {
    const FiducialCurve & c = pattern.Curve(f);
    std::vector<Vector3>  x;
    for (int n = 0; n < samples; ++n)
    {
      const double t = (back ? samples - 1 - n : n) / double(samples - 1);
      x.push_back(c.Position(c.GetS0() + t * (c.GetS1() - c.GetS0())));
    }
    return x;
  };
  std::vector<Vector3>          from = sample(i, false), to = sample(j, reversed);
  std::optional<RigidTransform> m = AbsoluteOrientation(from, to);
  if (!m)
  {
    from.push_back(centre);
    to.push_back(centre);
    m = AbsoluteOrientation(from, to);
  }
  return m;
}

// The pattern's fiducials as points a quarter of a gate apart, each filed in every cell (a
// gate wide) within a gate of it: whether a device point lies within a gate of some fiducial
// takes one lookup of its own cell.
class PatternProximity
{
public:
  PatternProximity(const FiducialPattern & pattern, double gate)
    : m_Cell(gate)
  {
    for (std::size_t i = 0; i < pattern.size(); ++i)
    {
      const FiducialCurve & c = pattern.Curve(i);
      const auto            at = [&](double t) { return c.Position(c.GetS0() + t * (c.GetS1() - c.GetS0())); };
      double                length = 0.0;
      for (int n = 1; n <= 64; ++n)
      {
        length += (at(n / 64.0) - at((n - 1) / 64.0)).norm();
      }
      const int steps = std::max(1, static_cast<int>(std::ceil(4 * length / gate)));
      for (int n = 0; n <= steps; ++n)
      {
        const Vector3 x = at(n / double(steps));
        for (int a = -1; a <= 1; ++a)
          for (int b = -1; b <= 1; ++b)
            for (int d = -1; d <= 1; ++d)
            {
              m_Cells[Key(x, a, b, d)].push_back(x);
            }
      }
    }
  }

  bool
  Near(const Vector3 & x) const
  {
    const auto it = m_Cells.find(Key(x, 0, 0, 0));
    return it != m_Cells.end() && std::any_of(it->second.begin(), it->second.end(), [&](const Vector3 & y) {
             return (x - y).squaredNorm() <= m_Cell * m_Cell;
           });
  }

private:
  std::uint64_t
  Key(const Vector3 & x, int a, int b, int c) const
  {
    const auto cell = [&](double v, int o) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / m_Cell)) + o) & 0x1fffff;
    };
    return cell(x.x(), a) << 42 | cell(x.y(), b) << 21 | cell(x.z(), c);
  }

  double                                                  m_Cell;
  std::unordered_map<std::uint64_t, std::vector<Vector3>> m_Cells;
};

// Whether `m` carries at least half of `device` within a gate of the pattern (PatternProximity);
// it stops as soon as the answer is known.
bool
CarriesHalfNear(const PatternProximity & near, const RigidTransform & m, const std::vector<Vector3> & device)
{
  const std::size_t need = (device.size() + 1) / 2;
  std::size_t       hits = 0, misses = 0;
  for (const Vector3 & x : device)
  {
    (near.Near(m(x)) ? hits : misses) += 1;
    if (hits >= need || misses > device.size() - need)
    {
      break;
    }
  }
  return hits >= need;
}

// One twin of the winner `front`, explained from scratch; kept as a rival unless its points do
// not fix the pose, or it explains fewer points than the winner (the twins look for a truth the
// search missed, which explains at least as much; a partial twin's tighter fit would otherwise
// outrank the whole frame, as on a Leksell box), or it is a pose already ranked.
void
ExplainTwin(const SearchData & s, const Explanation & front, const RigidTransform & pose,
            std::vector<Explanation> & explanations)
{
  PoseHypothesis twin;
  twin.deviceFromImage = pose;
  Explanation e = Explain(s.pattern, s.slices, twin, s.options, s.gate);
  Matrix6     unit;
  if (!e.refinement.valid || e.points.size() < std::max<std::size_t>(4, front.points.size()) ||
      !CovarianceFromInformation(e.refinement.information, 1.0, unit) ||
      std::any_of(explanations.begin(), explanations.end(), [&](const Explanation & x) {
        return SamePose(x.deviceFromImage, e.deviceFromImage) || WithinUncertainty(x, e.deviceFromImage);
      }))
  {
    return;
  }
  e.sources = front.sources;
  explanations.push_back(std::move(e));
}
} // namespace

// Step 2: the winner's twins. A pose carried by one of the pattern's near-symmetries labels the
// same points with swapped fiducials, and its triangles may never be tried (a sparse set through
// the paper frame's end, noise-free, was Converged 120 mm off at rms 0.11 mm: the half-turn of
// the truth, which fits exactly). Each twin is one hypothesis of the budget (a 200-fiducial
// pattern has 80,000); one that leaves more than half of the winner's points farther than two
// gates from every fiducial cannot gain them back in a refinement that starts from the points it
// assigns, and is dropped there. The others are explained from scratch and compete in the
// ranking: the better one wins, equally good ones make the result Ambiguous.
void
ExplainTwins(const SearchData & s, SearchBudget & budget, std::vector<Explanation> & explanations)
{
  const Explanation      front = explanations.front();
  const PatternProximity near(s.pattern, 2 * s.gate);
  std::vector<Vector3>   device; // the winner's points in the device frame
  for (const LabelledPoint & p : front.points)
  {
    device.push_back(front.deviceFromImage(s.slices[p.slice].points[p.point].position));
  }
  Vector3 centre = Vector3::Zero();
  for (std::size_t i = 0; i < s.pattern.size(); ++i)
  {
    centre += s.pattern.Curve(i).Position(s.pattern.Curve(i).MidParameter()) / static_cast<double>(s.pattern.size());
  }
  std::vector<RigidTransform> tried;
  for (std::size_t i = 0; i < s.pattern.size(); ++i)
  {
    for (std::size_t j = 0; j < s.pattern.size(); ++j)
    {
      for (const bool reversed : { false, true })
      {
        if (i == j || s.pattern.Curve(i).GetKind() != s.pattern.Curve(j).GetKind())
        {
          continue;
        }
        if (!budget.Spend())
        {
          return;
        }
        const std::optional<RigidTransform> m = FiducialMotion(s.pattern, i, j, reversed, centre);
        if (!m || !CarriesHalfNear(near, *m, device) ||
            std::any_of(tried.begin(), tried.end(), [&](const RigidTransform & x) { return SamePose(x, *m); }))
        {
          continue;
        }
        tried.push_back(*m);
        ExplainTwin(s, front, *m * front.deviceFromImage, explanations);
      }
    }
  }
}

bool
PlaceFiducialsAlike(const FiducialPattern & pattern, const RigidTransform & a, const RigidTransform & b,
                    double distance)
{
  const RigidTransform imageFromA = a.Inverse(), imageFromB = b.Inverse();
  for (std::size_t i = 0; i < pattern.size(); ++i)
  {
    const Vector3 x = pattern.Curve(i).Position(pattern.Curve(i).MidParameter());
    if ((imageFromA(x) - imageFromB(x)).norm() > distance)
    {
      return false;
    }
  }
  return true;
}

// A symmetry's twins need no budget: there are at most as many as the group (6 for BRW), and
// leaving one out would let a turned pose converge.
std::vector<Explanation>
SymmetryTwins(const SearchData & s, const std::vector<Explanation> & explanations)
{
  std::vector<Explanation>             twins;
  const Explanation &                  front = explanations.front();
  const std::vector<PatternSymmetry> & group = s.pattern.Symmetries();
  for (std::size_t g = 1; g < group.size(); ++g)
  {
    const RigidTransform pose = group[g].motion * front.deviceFromImage;
    const auto           known = std::find_if(explanations.begin() + 1, explanations.end(), [&](const Explanation & e) {
      return e.points.size() == front.points.size() &&
             PlaceFiducialsAlike(s.pattern, e.deviceFromImage, pose, s.pattern.GetTubeDiameter());
    });
    if (known != explanations.end())
    {
      twins.push_back(*known);
      continue;
    }
    PoseHypothesis twin;
    twin.deviceFromImage = pose;
    Explanation e = Explain(s.pattern, s.slices, twin, s.options, s.gate);
    if (!e.refinement.valid)
    {
      e.deviceFromImage = pose; // the turned pose fits as the winner does: listed even unrefined
    }
    e.verdict = front.verdict; // judged alike: the symmetry carries the frame's crossings onto themselves
    e.judged = true;
    e.sources = front.sources;
    twins.push_back(std::move(e));
  }
  return twins;
}

} // namespace robust
} // namespace cfr
