/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrVerdict.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

double
LogChoose(int n, int k)
{
  return std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0);
}

// The area (mm²) over which a slice's blobs may fall by chance: its field if known, else the
// disc spanned by its points, at least the disc of the pattern's bounding sphere.
double
ChanceArea(const SliceObservation & slice, double patternRadius)
{
  if (slice.HasField())
  {
    const Vector2 size = (slice.fieldMax - slice.fieldMin).cwiseMax(0.0);
    return std::max(size.x() * size.y(), 1e-6);
  }
  Vector2 centre = Vector2::Zero();
  for (const ObservedPoint & p : slice.points)
  {
    centre += slice.plane.ToPlane(p.position) / static_cast<double>(slice.points.size());
  }
  double radius = patternRadius;
  for (const ObservedPoint & p : slice.points)
  {
    radius = std::max(radius, (slice.plane.ToPlane(p.position) - centre).norm());
  }
  return Pi * radius * radius;
}

// True if the crossing lies more than a tube diameter inside its fiducial, where a blob must show.
bool
WellInside(const FiducialPattern & pattern, const Crossing & c)
{
  const FiducialCurve & curve = pattern.Curve(c.fiducial);
  const Vector3         x = curve.Position(c.parameter);
  return (x - curve.Position(curve.GetS0())).norm() > pattern.GetTubeDiameter() &&
         (x - curve.Position(curve.GetS1())).norm() > pattern.GetTubeDiameter();
}

double
NormalQuantile(double tail)
{
  // z with P(Z > z) = tail, by bisection on erfc.
  double lo = -10.0, hi = 40.0;
  for (int it = 0; it < 200; ++it)
  {
    const double z = 0.5 * (lo + hi);
    (0.5 * std::erfc(z / std::sqrt(2.0)) > tail ? lo : hi) = z;
  }
  return 0.5 * (lo + hi);
}
} // namespace

double
ChiSquareQuantile(int dof, double tail)
{
  const double z = NormalQuantile(tail), c = 2.0 / (9.0 * std::max(1, dof));
  return std::max(0.0, std::max(1, dof) * std::pow(1 - c + z * std::sqrt(c), 3));
}

double
FQuantile(int d1, int d2, double tail)
{
  // Paulson: z = ((1 − b) x − (1 − a)) / sqrt(b x² + a), x = F^(1/3), a = 2/(9 d1), b = 2/(9 d2);
  // solved for the larger root of the quadratic in x.
  const double z = NormalQuantile(tail), a = 2.0 / (9.0 * std::max(1, d1)), b = 2.0 / (9.0 * std::max(1, d2));
  const double A = (1 - b) * (1 - b) - z * z * b, B = -2 * (1 - a) * (1 - b), C = (1 - a) * (1 - a) - z * z * a;
  if (!(A > 0))
  {
    return std::numeric_limits<double>::infinity();
  }
  const double x = (-B + std::sqrt(std::max(0.0, B * B - 4 * A * C))) / (2 * A);
  return x * x * x;
}

double
Log10FalseAlarms(int points, int explained, int fiducials, double t)
{
  const int q = explained - 3;
  if (q < 1 || points < explained)
  {
    return std::numeric_limits<double>::infinity(); // three points fit some pose exactly: no evidence
  }
  const double m = std::max(1, fiducials);
  const double tests = std::log(std::max(1, points - 3)) + LogChoose(points, explained) + LogChoose(explained, 3) +
                       std::log(8 * m * m * m);
  const double chance = std::min(0.0, q * std::log(std::max(t, 1e-300)) - std::lgamma(q + 1.0));
  return (tests + chance) / std::log(10.0);
}

double
PatternRadius(const FiducialPattern & pattern)
{
  std::vector<Vector3> x;
  for (std::size_t i = 0; i < pattern.size(); ++i)
  {
    const FiducialCurve & c = pattern.Curve(i);
    for (int k = 0; k <= 64; ++k)
    {
      x.push_back(c.Position(c.GetS0() + (c.GetS1() - c.GetS0()) * k / 64.0));
    }
  }
  Vector3 lo = Vector3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vector3 & p : x)
  {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vector3 centre = 0.5 * (lo + hi);
  double        radius = 0.0;
  for (const Vector3 & p : x)
  {
    radius = std::max(radius, (p - centre).norm());
  }
  return radius;
}

namespace
{
// (a) The residual against the noise expected: its χ² within the quantile of false rejection.
void
JudgeResidual(const std::vector<Vector2> & residuals, double expectedSigma, const VerdictOptions & options, Verdict & v)
{
  double sumSquares = 0.0;
  for (const Vector2 & r : residuals)
  {
    sumSquares += r.squaredNorm();
  }
  v.residualDof = 2 * v.pointsExplained - 6;
  v.residualChiSquare = sumSquares / (expectedSigma * expectedSigma);
  v.residualBound = ChiSquareQuantile(v.residualDof, options.residualFalseRejection);
  v.residualConsistent = v.residualDof <= 0 || v.residualChiSquare <= v.residualBound;
}

// Per slice and point: its fiducial, or -1.
std::vector<std::vector<int>>
PointLabels(const std::vector<SliceObservation> & slices, const std::vector<LabelledPoint> & points)
{
  std::vector<std::vector<int>> label(slices.size());
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    label[k].assign(slices[k].points.size(), -1);
  }
  for (const LabelledPoint & p : points)
  {
    label[p.slice][p.point] = p.fiducial;
  }
  return label;
}

// (b) The crossings where a blob must show (well inside a fiducial, in the field) and those a
// point labelled with their fiducial lies within two gates of. Returns each slice's crossings
// at the pose, kept for the significance's count in (c).
std::vector<std::vector<Crossing>>
CountCrossings(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
               const RigidTransform & deviceFromImage, const std::vector<std::vector<int>> & label, double gate,
               Verdict & v)
{
  std::vector<std::vector<Crossing>> inRange(slices.size());
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    const SliceObservation & slice = slices[k];
    inRange[k] = ComputeCrossings(pattern, deviceFromImage, slice.plane);
    for (const Crossing & c : inRange[k])
    {
      if (!WellInside(pattern, c) || !slice.InField(slice.plane.ToPlane(c.imagePoint)))
      {
        continue;
      }
      ++v.crossingsPredicted;
      for (std::size_t p = 0; p < slice.points.size(); ++p)
      {
        if (label[k][p] == c.fiducial && (slice.points[p].position - c.imagePoint).norm() <= 2 * gate)
        {
          ++v.crossingsFound;
          break;
        }
      }
    }
  }
  return inRange;
}

// (b) The tracks through the slices: frame-like ones none of whose points is explained, and
// those explained only in part.
void
JudgeTracks(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
            const std::vector<Track> & tracks, const std::vector<std::vector<int>> & label, Verdict & v)
{
  for (const Track & t : tracks)
  {
    const int size = static_cast<int>(t.points.size());
    const int explained = static_cast<int>(std::count_if(
      t.points.begin(), t.points.end(), [&](const PointRef & p) { return label[p.slice][p.point] >= 0; }));
    // A frame-like track: 4 points or more, rising more than four tube diameters through the
    // stack (a round blob seen in the 3–4 slices it spans is no tube, nor two such blobs one
    // above the other, nor a metal streak's band sweeping 10 mm across 5 slices 0.5 mm apart:
    // four such left a Leksell volume without rods "does not fit", not "no frame found").
    const SliceObservation & bottom = slices[t.points.front().slice];
    const SliceObservation & top = slices[t.points.back().slice];
    const double             rise = std::abs((top.plane.origin - bottom.plane.origin).dot(bottom.plane.Normal()));
    v.tracksUnexplained += explained == 0 && size >= 4 && rise > 4 * pattern.GetTubeDiameter();
    v.tracksSplit += explained > 0 && size - explained >= std::max(3, (size + 1) / 2);
  }
}

// (c) The points that are independent evidence against chance: of all points, those outside a
// track and the two ends of each track; of the explained, the two ends of each run of one
// fiducial's points through successive slices (gaps of a slice without it allowed, as in a
// track), and a curved fiducial's middle one. The points between continue a smooth tube, and a
// pose fitting a tube at its ends (and bend) fits it between them: counted as chance events, two tubes matched over a
// few slices would look as significant as the whole frame.
std::pair<int, std::vector<std::size_t>>
IndependentPoints(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                  const std::vector<LabelledPoint> & points, const std::vector<Track> & tracks)
{
  int total = CountPoints(slices);
  for (const Track & t : tracks)
  {
    total -= static_cast<int>(t.points.size()) - std::min<int>(2, static_cast<int>(t.points.size()));
  }
  std::vector<std::size_t> order(points.size());
  for (std::size_t i = 0; i < order.size(); ++i)
  {
    order[i] = i;
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::make_pair(points[a].fiducial, points[a].slice) < std::make_pair(points[b].fiducial, points[b].slice);
  });
  const int                maxStep = TrackOptions{}.maxGap + 1;
  std::vector<std::size_t> kept;
  for (std::size_t begin = 0; begin < order.size();)
  {
    std::size_t end = begin + 1; // the run [begin, end)
    while (end < order.size() && points[order[end]].fiducial == points[order[begin]].fiducial &&
           points[order[end]].slice - points[order[end - 1]].slice <= maxStep)
    {
      ++end;
    }
    // A line's run is fixed by its ends; a curved one's also by its bend, seen at its middle.
    const bool        curved = pattern.Curve(points[order[begin]].fiducial).GetKind() != FiducialCurve::Kind::Line;
    const std::size_t middle = (begin + end - 1) / 2;
    kept.push_back(order[begin]);
    if (curved && middle != begin)
    {
      kept.push_back(order[middle]);
    }
    if (end - 1 != begin && end - 1 != middle)
    {
      kept.push_back(order[end - 1]);
    }
    begin = end;
  }
  return { std::max(total, static_cast<int>(kept.size())), kept };
}

// (c) Significance: how surprising so many independent points this close to the crossings are
// by chance.
void
JudgeSignificance(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                  const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points,
                  const std::vector<Vector2> & residuals, const std::vector<Track> & tracks,
                  const std::vector<std::vector<Crossing>> & inRange, const VerdictOptions & options, Verdict & v)
{
  const double        radius = PatternRadius(pattern);
  std::vector<double> area(slices.size(), 0.0);
  std::vector<int>    crossings(slices.size(), -1);
  double              t = 0.0;
  const auto [total, kept] = IndependentPoints(pattern, slices, points, tracks);
  int explained = 0;
  for (const std::size_t i : kept)
  {
    if (i >= residuals.size())
    {
      continue;
    }
    ++explained;
    const int k = points[i].slice;
    if (crossings[k] < 0)
    {
      area[k] = ChanceArea(slices[k], radius);
      std::vector<Crossing> predicted = inRange[k]; // PredictCrossings, its first half kept from (b)
      AddCrossingsPastEnds(pattern, deviceFromImage, slices[k].plane, pattern.GetTubeDiameter(), predicted);
      crossings[k] = std::max<int>(1, static_cast<int>(predicted.size()));
    }
    t += crossings[k] * Pi * residuals[i].squaredNorm() / area[k];
  }
  v.log10FalseAlarms = Log10FalseAlarms(total, explained, static_cast<int>(pattern.size()), t);
  v.significant = v.log10FalseAlarms < std::log10(options.maxFalseAlarms);
}
} // namespace

Verdict
JudgePose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
          const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points,
          const std::vector<Vector2> & residuals, const std::vector<Track> & tracks, double gate, double expectedSigma,
          const std::string & expectedSigmaSource, const VerdictOptions & options)
{
  Verdict v;
  v.judged = true;
  v.expectedSigma = expectedSigma;
  v.expectedSigmaSource = expectedSigmaSource;
  v.pointsExplained = static_cast<int>(points.size());
  v.pointsTotal = CountPoints(slices);
  JudgeResidual(residuals, expectedSigma, options, v);
  // (b) The crossings where a blob must show, found; no track split.
  const std::vector<std::vector<int>>      label = PointLabels(slices, points);
  const std::vector<std::vector<Crossing>> inRange = CountCrossings(pattern, slices, deviceFromImage, label, gate, v);
  JudgeTracks(pattern, slices, tracks, label, v);
  v.explainsFrame = v.crossingsFound >= options.minCrossingsFound * v.crossingsPredicted && v.tracksSplit == 0;
  JudgeSignificance(pattern, slices, deviceFromImage, points, residuals, tracks, inRange, options, v);
  return v;
}

} // namespace cfr
