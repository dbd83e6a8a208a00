/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrErrorModel.h"

#include "cfrCramerRao.h"
#include "cfrVerdict.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cfr
{
namespace
{
constexpr double ThirdDifferenceVariance = 20.0;           // Σ (1, −3, 3, −1)²
constexpr double EffectiveFraction = 400.0 / 924.0;        // see NoiseEstimate
constexpr double EvenSpacing = 0.01;                       // relative: steps this equal count as even
const double     MedianOfChiSquare2 = 2.0 * std::log(2.0); // the median of a χ² with 2 degrees of freedom

// The squared third differences (summed over both in-plane axes) of one track's evenly spaced runs.
void
ThirdDifferences(const std::vector<SliceObservation> & slices, const Track & track, std::vector<double> & out)
{
  if (track.points.size() < 4)
  {
    return;
  }
  const ImagePlane & first = slices[track.points.front().slice].plane;
  const Vector3      n = first.Normal();
  const auto         height = [&](const PointRef & p) { return slices[p.slice].plane.origin.dot(n); };
  const auto         inPlane = [&](const PointRef & p) {
    const Vector3 & y = slices[p.slice].points[p.point].position;
    return Vector2(y.dot(first.u), y.dot(first.v));
  };
  for (std::size_t i = 0; i + 3 < track.points.size(); ++i)
  {
    const double h0 = height(track.points[i]), h1 = height(track.points[i + 1]), h2 = height(track.points[i + 2]),
                 h3 = height(track.points[i + 3]);
    const double step = h1 - h0;
    if (!(std::abs(step) > 0) || std::abs(h2 - h1 - step) > EvenSpacing * std::abs(step) ||
        std::abs(h3 - h2 - step) > EvenSpacing * std::abs(step))
    {
      continue;
    }
    const Vector2 d = inPlane(track.points[i + 3]) - 3 * inPlane(track.points[i + 2]) +
                      3 * inPlane(track.points[i + 1]) - inPlane(track.points[i]);
    out.push_back(d.squaredNorm());
  }
}

// |dx/ds| of fiducial f at s: trends are taken per mm along the curve, since a line's parameter
// is in mm and a helix's in radians (pooling them per unit of s mixes units).
double
CurveSpeed(const FiducialPattern & pattern, std::size_t f, double s)
{
  const double speed = std::isfinite(s) ? pattern.Curve(f).Tangent(s).norm() : 0.0;
  return speed > 0 ? speed : 1.0;
}

// The in-plane residual's per-fiducial mean offset and trend along the fiducial's length.
struct FiducialFit
{
  int     n = 0;
  double  centre = 0.0; // s̄
  double  speed = 1.0;  // |dx/ds| at s̄
  double  spread = 0.0; // Σ (ℓ − ℓ̄)², ℓ the length along the curve (mm²)
  Vector2 offset = Vector2::Zero();
  Vector2 trend = Vector2::Zero();
};

std::vector<FiducialFit>
FitFiducials(const FiducialPattern & pattern, const std::vector<LabelledPoint> & points, const std::vector<double> & s,
             const std::vector<Vector2> & residuals)
{
  std::vector<FiducialFit> fit(pattern.size());
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    FiducialFit & f = fit[points[i].fiducial];
    ++f.n;
    f.centre += s[i];
    f.offset += residuals[i];
  }
  for (std::size_t k = 0; k < fit.size(); ++k)
  {
    FiducialFit & f = fit[k];
    f.centre /= std::max(1, f.n);
    f.offset /= std::max(1, f.n);
    f.speed = f.n ? CurveSpeed(pattern, k, f.centre) : 1.0;
  }
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    FiducialFit & f = fit[points[i].fiducial];
    const double  ds = (s[i] - f.centre) * f.speed;
    f.spread += ds * ds;
    f.trend += ds * residuals[i];
  }
  for (FiducialFit & f : fit)
  {
    f.trend = f.spread > 1e-12 ? Vector2(f.trend / f.spread) : Vector2::Zero();
  }
  return fit;
}

// The part of `observed` beyond what noise of variance `noise` gives it, scaled by `absorbed`.
Vector2
BeyondNoise(const Vector2 & observed, double noise, double absorbed)
{
  const double size = observed.squaredNorm();
  return size > noise ? Vector2(std::sqrt(absorbed * (size - noise) / size) * observed) : Vector2::Zero();
}

// τ_a and τ_g from the fits beyond what noise σ gives them, with the structured fit's `systematic` rms.
void
RandomEffects(const std::vector<FiducialFit> & fit, double sigma, int points, double sumSquares, ModelError & m)
{
  double offsets = 0.0, trends = 0.0, explained = 0.0;
  int    used = 0, trended = 0;
  for (const FiducialFit & f : fit)
  {
    if (f.n < 3)
    {
      continue;
    }
    ++used;
    offsets += f.offset.squaredNorm() - 2 * sigma * sigma / f.n;
    explained += f.n * f.offset.squaredNorm() + f.spread * f.trend.squaredNorm();
    if (f.spread > 1e-12)
    {
      ++trended;
      trends += f.trend.squaredNorm() - 2 * sigma * sigma / f.spread;
    }
  }
  m.fiducials = used;
  const double absorbed = 4.0 * used > 6 ? 4.0 * used / (4.0 * used - 6) : 1.0; // the pose takes 6 of 4F
  m.fiducialOffsets.assign(fit.size(), Vector2::Zero());
  m.fiducialTrends.assign(fit.size(), Vector2::Zero());
  for (std::size_t f = 0; f < fit.size(); ++f)
  {
    if (fit[f].n >= 3)
    {
      m.fiducialOffsets[f] = BeyondNoise(fit[f].offset, 2 * sigma * sigma / fit[f].n, absorbed);
      m.fiducialTrends[f] = fit[f].spread > 1e-12
                              ? BeyondNoise(fit[f].trend, 2 * sigma * sigma / fit[f].spread, absorbed)
                              : Vector2::Zero();
    }
  }
  m.offsetSigma = used ? std::sqrt(std::max(0.0, absorbed * offsets / (2 * used))) : 0.0;
  m.trendSigma = trended ? std::sqrt(std::max(0.0, absorbed * trends / (2 * trended))) : 0.0;
  m.systematicRms = points ? std::sqrt(explained / (2 * points)) : 0.0;
  const int rest = 2 * points - 6 - 2 * used - 2 * trended;
  m.unstructuredSigma = rest > 0 ? std::sqrt(std::max(0.0, sumSquares - explained) / rest) : 0.0;
  m.randomSigma = std::max(m.noiseSigma, m.unstructuredSigma);
}

// The residual against noise alone (F) and against noise plus the pattern's tolerance (χ²).
void
TestResidual(const FiducialPattern & pattern, const std::vector<LabelledPoint> & points,
             const std::vector<Vector2> & residuals, double falseRejection, ModelError & m)
{
  double sumSquares = 0.0, chi = 0.0, tolerance = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const double t = pattern.ToleranceOf(points[i].fiducial);
    sumSquares += residuals[i].squaredNorm();
    chi += residuals[i].squaredNorm() / (m.noiseSigma * m.noiseSigma + t * t);
    tolerance += t * t;
  }
  const int dof = 2 * static_cast<int>(points.size()) - 6;
  m.residualRms = std::sqrt(sumSquares / (2.0 * points.size()));
  m.toleranceRms = std::sqrt(tolerance / points.size());
  m.toleranceChiSquare = chi;
  m.toleranceDof = dof;
  m.toleranceBound = ChiSquareQuantile(dof, falseRejection);
  m.withinTolerance = dof <= 0 || chi <= m.toleranceBound;
  if (m.noiseSource == "tracks" && dof > 0)
  {
    const double ratio = sumSquares / dof / (m.noiseSigma * m.noiseSigma);
    m.noiseExplainsResidual =
      ratio <= FQuantile(dof, std::max(1, static_cast<int>(std::floor(m.tracks.dof))), falseRejection);
  }
}

// Per point: its crossing parameter at the pose (the refinement's, or the nearest crossing's).
bool
CrossingParameters(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                   const RigidTransform & pose, const std::vector<LabelledPoint> & points, std::vector<double> & s)
{
  s.clear();
  for (const LabelledPoint & p : points)
  {
    const SliceObservation & slice = slices[p.slice];
    const CrossingFit        fit =
      EvaluateCrossing(pattern.Curve(p.fiducial), pose, slice.plane, slice.points[p.point].position, p.s);
    if (!fit.valid)
    {
      return false;
    }
    s.push_back(fit.s);
  }
  return true;
}
} // namespace

NoiseEstimate
EstimateTrackNoise(const std::vector<SliceObservation> & slices, const std::vector<Track> & tracks)
{
  NoiseEstimate       out;
  std::vector<double> squares;
  for (const Track & t : tracks)
  {
    const std::size_t before = squares.size();
    ThirdDifferences(slices, t, squares);
    out.tracks += squares.size() > before;
  }
  if (squares.empty())
  {
    return out;
  }
  std::vector<double> sorted = squares;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double robust = sorted[sorted.size() / 2] / (ThirdDifferenceVariance * MedianOfChiSquare2); // σ² per axis
  double       sum = 0.0;
  for (const double q : squares)
  {
    if (q <= 25.0 * ThirdDifferenceVariance * robust || !(robust > 0))
    {
      sum += q;
      ++out.differences;
    }
  }
  out.sigma = std::sqrt(sum / (2.0 * ThirdDifferenceVariance * out.differences));
  out.dof = 2.0 * EffectiveFraction * out.differences;
  out.estimated = out.sigma > 0;
  return out;
}

bool
StackedJacobian(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points, MatrixX & J)
{
  J.resize(2 * points.size(), 6);
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const LabelledPoint &    p = points[i];
    const SliceObservation & s = slices[p.slice];
    const CrossingFit        fit =
      EvaluateCrossing(pattern.Curve(p.fiducial), deviceFromImage, s.plane, s.points[p.point].position, p.s);
    if (!fit.valid)
    {
      return false;
    }
    J.block<2, 6>(2 * i, 0) = fit.jacobian;
  }
  return true;
}

ModelTerms
TermsOf(const ModelError & model, const FiducialPattern & pattern, const std::vector<LabelledPoint> & points)
{
  ModelTerms terms;
  terms.noiseSigma = model.randomSigma;
  terms.offsetSigma = model.offsetSigma;
  terms.trendSigma = model.trendSigma;
  terms.offsets = model.fiducialOffsets;
  terms.trends = model.fiducialTrends;
  std::vector<int> n(pattern.size(), 0);
  terms.centre.assign(pattern.size(), 0.0);
  terms.speed.assign(pattern.size(), 1.0);
  for (const LabelledPoint & p : points)
  {
    terms.centre[p.fiducial] += p.s;
    ++n[p.fiducial];
  }
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    terms.centre[f] = n[f] ? terms.centre[f] / n[f] : std::numeric_limits<double>::quiet_NaN();
    terms.speed[f] = CurveSpeed(pattern, f, terms.centre[f]);
  }
  return terms;
}

MatrixX
ModelResponse(const MatrixX & A, const std::vector<LabelledPoint> & points, const ModelTerms & terms,
              std::size_t fiducials)
{
  MatrixX M = MatrixX::Zero(6, 2 * static_cast<Eigen::Index>(fiducials));
  if (terms.offsets.size() < fiducials || terms.trends.size() < fiducials)
  {
    return M;
  }
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const LabelledPoint & p = points[i];
    const double          ds =
      std::isfinite(terms.centre[p.fiducial]) ? (p.s - terms.centre[p.fiducial]) * terms.speed[p.fiducial] : 0.0;
    const auto block = A.block<6, 2>(0, 2 * static_cast<Eigen::Index>(i));
    M.col(2 * p.fiducial) += block * terms.offsets[p.fiducial];
    M.col(2 * p.fiducial + 1) += ds * block * terms.trends[p.fiducial];
  }
  return M;
}

ModelError
EstimateModelError(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                   const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points,
                   const std::vector<Vector2> & residuals, const NoiseEstimate & noise, double fitSigma,
                   const std::vector<Vector3> & targets, double falseRejection)
{
  ModelError          m;
  std::vector<double> s;
  if (points.size() < 4 || residuals.size() != points.size() ||
      !CrossingParameters(pattern, slices, deviceFromImage, points, s))
  {
    return m;
  }
  m.tracks = noise;
  m.noiseSigma = m.tracks.estimated ? m.tracks.sigma : fitSigma;
  m.noiseSource = m.tracks.estimated ? "tracks" : "fit";
  if (!(m.noiseSigma > 0))
  {
    return m;
  }
  m.estimated = true;
  double sumSquares = 0.0;
  for (const Vector2 & r : residuals)
  {
    sumSquares += r.squaredNorm();
  }
  RandomEffects(
    FitFiducials(pattern, points, s, residuals), m.noiseSigma, static_cast<int>(points.size()), sumSquares, m);
  TestResidual(pattern, points, residuals, falseRejection, m);
  std::vector<LabelledPoint> at = points; // with their crossing parameters at this pose
  for (std::size_t i = 0; i < at.size(); ++i)
  {
    at[i].s = s[i];
  }
  MatrixX J;
  if (!StackedJacobian(pattern, slices, deviceFromImage, at, J) ||
      !CovarianceFromInformation(J.transpose() * J, m.randomSigma, m.noiseCovariance))
  {
    return m;
  }
  m.hasCovariance = true;
  const MatrixX A = (m.noiseCovariance / (m.randomSigma * m.randomSigma)) * J.transpose();
  const MatrixX M = ModelResponse(A, at, TermsOf(m, pattern, at), pattern.size());
  m.modelCovariance = M * M.transpose();
  for (const Vector3 & x : targets)
  {
    m.noiseTRE.push_back(TargetErrorRMS(m.noiseCovariance, x));
    m.modelTRE.push_back(TargetErrorRMS(m.modelCovariance, x));
    m.predictedTRE.push_back(TargetErrorRMS(m.noiseCovariance + m.modelCovariance, x));
  }
  return m;
}

} // namespace cfr
