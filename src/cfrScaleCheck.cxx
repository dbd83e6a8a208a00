/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrScaleCheck.h"

#include ITK_EIGEN(Eigenvalues)

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>

namespace cfr
{
namespace
{
constexpr double EffectOverTRE = 2.0; // a scale is named when its effect passes this many predicted TREs

constexpr double Step = 1e-6; // relative scale step of the finite differences

// Where the image is scaled about: the centroid of the points used, and the slices' common
// normal (zero when they are not parallel: then only an isotropic scale is defined).
struct ScaleFrame
{
  Vector3 centre = Vector3::Zero();
  Vector3 normal = Vector3::Zero();
  int     heights = 0; // distinct slice positions along the normal
};

ScaleFrame
MakeFrame(const std::vector<SliceObservation> & slices, const std::vector<LabelledPoint> & points)
{
  ScaleFrame f;
  for (const LabelledPoint & p : points)
  {
    f.centre += slices[p.slice].points[p.point].position / static_cast<double>(points.size());
  }
  const Vector3  n = slices[points.front().slice].plane.Normal();
  std::set<long> heights;
  for (const LabelledPoint & p : points)
  {
    const ImagePlane & plane = slices[p.slice].plane;
    if (plane.Normal().cross(n).norm() > 1e-3)
    {
      return f;
    }
    heights.insert(std::lround(plane.origin.dot(n) / 1e-3));
  }
  f.normal = n;
  f.heights = static_cast<int>(heights.size());
  return f;
}

// The slices as they are if the image is s times too large: planes moved to c + (o − c) / s,
// in-plane by sIn and along the normal by sThrough (isotropic when the frame has no normal).
std::vector<SliceObservation>
Rescaled(const std::vector<SliceObservation> & slices, const ScaleFrame & f, double sIn, double sThrough)
{
  std::vector<SliceObservation> out = slices;
  const auto                    move = [&](const Vector3 & y) -> Vector3 {
    const Vector3 d = y - f.centre;
    const Vector3 along = f.normal * f.normal.dot(d);
    return f.centre + (d - along) / sIn + along / sThrough;
  };
  for (SliceObservation & s : out)
  {
    s.plane.origin = move(s.plane.origin);
    for (ObservedPoint & p : s.points)
    {
      p.position = move(p.position);
    }
  }
  return out;
}

// The stacked in-plane residuals (2N) and their Jacobian in the pose (2N × 6).
bool
Linearise(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const RigidTransform & pose,
          const std::vector<LabelledPoint> & points, VectorX & r, MatrixX & J)
{
  r.resize(2 * points.size());
  J.resize(2 * points.size(), 6);
  for (std::size_t i = 0; i < points.size(); ++i)
  {
    const LabelledPoint &    p = points[i];
    const SliceObservation & s = slices[p.slice];
    const CrossingFit fit = EvaluateCrossing(pattern.Curve(p.fiducial), pose, s.plane, s.points[p.point].position, p.s);
    if (!fit.valid)
    {
      return false;
    }
    r.segment<2>(2 * i) = fit.residual;
    J.block<2, 6>(2 * i, 0) = fit.jacobian;
  }
  return true;
}

// d r / d s for the scales (columns: in-plane, through-plane; or one isotropic) at `scales`.
bool
ScaleColumns(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const ScaleFrame & f,
             const RigidTransform & pose, const std::vector<LabelledPoint> & points, const Eigen::Vector2d & scales,
             bool separate, MatrixX & columns)
{
  columns.resize(2 * points.size(), separate ? 2 : 1);
  for (int c = 0; c < columns.cols(); ++c)
  {
    const Eigen::Vector2d d = separate ? Eigen::Vector2d(Eigen::Vector2d::Unit(c)) : Eigen::Vector2d(1, 1);
    VectorX               plus, minus;
    MatrixX               unused;
    const Eigen::Vector2d a = scales + Step * d, b = scales - Step * d;
    if (!Linearise(pattern, Rescaled(slices, f, a(0), a(1)), pose, points, plus, unused) ||
        !Linearise(pattern, Rescaled(slices, f, b(0), b(1)), pose, points, minus, unused))
    {
      return false;
    }
    columns.col(c) = (plus - minus) / (2 * Step);
  }
  return true;
}

// Symmetric positive definite inverse, or nothing when (equilibrated) it is nearly singular.
bool
Invert(const MatrixX & information, MatrixX & inverse)
{
  const VectorX d = information.diagonal().cwiseMax(0.0).cwiseSqrt();
  if (!(d.minCoeff() > 0))
  {
    return false;
  }
  const MatrixX scaled = d.cwiseInverse().asDiagonal() * information * d.cwiseInverse().asDiagonal();
  Eigen::SelfAdjointEigenSolver<MatrixX> eig(scaled);
  if (!(eig.eigenvalues()(0) > 1e-10 * eig.eigenvalues().maxCoeff()))
  {
    return false;
  }
  inverse = d.cwiseInverse().asDiagonal() * eig.eigenvectors() * eig.eigenvalues().cwiseInverse().asDiagonal() *
            eig.eigenvectors().transpose() * d.cwiseInverse().asDiagonal();
  return true;
}

// Pose and scales jointly by Gauss–Newton; the scales' estimates and standard deviations.
bool
FitScale(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const ScaleFrame & f,
         RigidTransform pose, const std::vector<LabelledPoint> & points, double sigma, bool separate,
         Eigen::Vector2d & scales, Eigen::Vector2d & sd, double * fittedRms = nullptr)
{
  const int k = separate ? 2 : 1;
  scales = Eigen::Vector2d(1, 1);
  MatrixX J(2 * points.size(), 6 + k), Jpose, Js;
  VectorX r;
  for (int it = 0; it < 30; ++it)
  {
    const std::vector<SliceObservation> now = Rescaled(slices, f, scales(0), scales(1));
    if (!Linearise(pattern, now, pose, points, r, Jpose) ||
        !ScaleColumns(pattern, slices, f, pose, points, scales, separate, Js))
    {
      return false;
    }
    J << Jpose, Js;
    const VectorX step = (J.transpose() * J).ldlt().solve(-J.transpose() * r);
    if (!step.allFinite())
    {
      return false;
    }
    pose = PerturbPose(pose, step.head<6>());
    scales += separate ? Eigen::Vector2d(step(6), step(7)) : Eigen::Vector2d(step(6), step(6));
    if (step.tail(k).cwiseAbs().maxCoeff() < 1e-10 && step.head<6>().norm() < 1e-10)
    {
      break;
    }
  }
  MatrixX   inverse;
  const int dof = static_cast<int>(r.size()) - 6 - k;
  if (dof <= 0 || !Invert(J.transpose() * J, inverse))
  {
    return false;
  }
  const double variance = sigma > 0 ? sigma * sigma : r.squaredNorm() / dof;
  if (fittedRms)
  {
    *fittedRms = std::sqrt(2 * r.squaredNorm() / r.size()); // per point, as the rigid fit's rms
  }
  sd = separate ? Eigen::Vector2d(std::sqrt(variance * inverse(6, 6)), std::sqrt(variance * inverse(7, 7)))
                : Eigen::Vector2d::Constant(std::sqrt(variance * inverse(6, 6)));
  return true;
}

bool
Departs(double s, double sd, double tolerance)
{
  return std::abs(s - 1) > 3 * sd && std::abs(s - 1) > tolerance;
}

std::string
Percent(double s)
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << std::abs(s - 1) * 100 << "% " << (s > 1 ? "larger" : "smaller");
  return out.str();
}
} // namespace

ScaleCheck
CheckScale(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
           const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points, double sigma,
           double tolerance)
{
  ScaleCheck check;
  check.tolerance = tolerance;
  if (points.size() < 5)
  {
    check.message = "not estimated: too few points";
    return check;
  }
  const ScaleFrame f = MakeFrame(slices, points);
  Eigen::Vector2d  s, sd;
  if (!FitScale(pattern, slices, f, deviceFromImage, points, sigma, false, s, sd, &check.fittedRms))
  {
    check.message = "not estimated: the points do not fix a scale";
    return check;
  }
  check.estimated = true;
  check.scale = s(0);
  check.sigma = sd(0);
  if (f.normal.squaredNorm() > 0 && f.heights >= 2 &&
      FitScale(pattern, slices, f, deviceFromImage, points, sigma, true, s, sd))
  {
    check.separate = true;
    check.inPlane = s(0);
    check.inPlaneSigma = sd(0);
    check.throughPlane = s(1);
    check.throughPlaneSigma = sd(1);
  }
  std::ostringstream out;
  out << std::setprecision(5) << "image scale " << check.scale << " ± " << check.sigma;
  if (check.separate)
  {
    out << " (in-plane " << check.inPlane << " ± " << check.inPlaneSigma << ", through-plane " << check.throughPlane
        << " ± " << check.throughPlaneSigma << ")";
  }
  const bool inPlane = check.separate && Departs(check.inPlane, check.inPlaneSigma, tolerance);
  const bool through = check.separate && Departs(check.throughPlane, check.throughPlaneSigma, tolerance);
  check.warning = Departs(check.scale, check.sigma, tolerance) || inPlane || through;
  if (check.warning)
  {
    out << ": the image shows the frame ";
    if (inPlane || through)
    {
      out << (inPlane ? Percent(check.inPlane) + " in-plane" : "") << (inPlane && through ? " and " : "")
          << (through ? Percent(check.throughPlane) + " through-plane" : "");
    }
    else
    {
      out << Percent(check.scale);
    }
    out << " than it is (beyond 3σ and the " << 100 * tolerance << "% tolerance): check the scanner's "
        << (inPlane && !through   ? "pixel spacing"
            : through && !inPlane ? "slice spacing"
                                  : "pixel and slice spacing")
        << " calibration, or the pattern's dimensions";
  }
  check.message = out.str();
  return check;
}

namespace
{
double
MostOf(const std::vector<double> & x)
{
  return x.empty() ? 0.0 : *std::max_element(x.begin(), x.end());
}

std::string
Millimetres(double x)
{
  std::ostringstream out;
  out << std::setprecision(2) << std::fixed << x << " mm";
  return out.str();
}

// The warning's text: which scale, by how much, what it moves, and what to check.
std::string
ScaleWarning(const ScaleCheck & c, bool inPlane, bool through)
{
  std::ostringstream out;
  out << ": the image shows the frame ";
  if (inPlane || through)
  {
    out << (inPlane ? Percent(c.inPlane) + " in-plane" : "") << (inPlane && through ? " and " : "")
        << (through ? Percent(c.throughPlane) + " through-plane" : "");
  }
  else
  {
    out << Percent(c.scale);
  }
  const double moved =
    inPlane || through ? std::max(inPlane ? c.inPlaneEffect : 0.0, through ? c.throughPlaneEffect : 0.0) : c.boxEffect;
  out << " than it is, which moves the frame's box by up to " << Millimetres(moved) << " (predicted TRE there "
      << Millimetres(c.referenceTRE) << "): check the scanner's calibration / the slice positions"
      << (inPlane && !through   ? " (the pixel spacing is in question)"
          : through && !inPlane ? " (the slice spacing is in question)"
                                : "")
      << ", or the pattern's dimensions";
  return out.str();
}
} // namespace

void
JudgeScaleInMillimetres(ScaleCheck & check, const FiducialPattern & pattern,
                        const std::vector<SliceObservation> & slices, const RigidTransform & deviceFromImage,
                        const std::vector<LabelledPoint> & points, const std::vector<Vector3> & where,
                        double referenceTRE)
{
  if (!check.estimated)
  {
    return;
  }
  check.inMillimetres = true;
  check.referenceTRE = referenceTRE;
  const double d = std::abs(check.scale - 1);
  check.boxEffect = MostOf(CalibrationTargetError(pattern, slices, deviceFromImage, points, where, d, d));
  if (check.separate)
  {
    check.inPlaneEffect =
      MostOf(CalibrationTargetError(pattern, slices, deviceFromImage, points, where, std::abs(check.inPlane - 1), 0.0));
    check.throughPlaneEffect = MostOf(
      CalibrationTargetError(pattern, slices, deviceFromImage, points, where, 0.0, std::abs(check.throughPlane - 1)));
  }
  // An effect is the most over the box's corners and the targets, a TRE an RMS at one point: the
  // effect must pass twice it, and the pattern's tolerance (a frame built that much off in size
  // would show the same), before the scale is named.
  const double bar = std::max(EffectOverTRE * referenceTRE, pattern.GetTolerance());
  const bool   isotropic = Departs(check.scale, check.sigma, 0.0) && check.boxEffect > bar;
  const bool   inPlane = check.separate && Departs(check.inPlane, check.inPlaneSigma, 0.0) && check.inPlaneEffect > bar;
  const bool   through =
    check.separate && Departs(check.throughPlane, check.throughPlaneSigma, 0.0) && check.throughPlaneEffect > bar;
  check.warning = isotropic || inPlane || through;
  const std::size_t cut = check.message.find(": the image shows");
  check.message = check.message.substr(0, cut);
  if (check.warning)
  {
    check.message += ScaleWarning(check, inPlane, through);
  }
}

std::vector<double>
CalibrationTargetError(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                       const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points,
                       const std::vector<Vector3> & targets, double inPlaneScale, double throughPlaneScale)
{
  std::vector<double> out(targets.size(), 0.0);
  if (points.size() < 4 || (!(inPlaneScale > 0) && !(throughPlaneScale > 0)))
  {
    return out;
  }
  const ScaleFrame f = MakeFrame(slices, points);
  const bool       separate = f.normal.squaredNorm() > 0;
  VectorX          r;
  MatrixX          Jpose, Js;
  if (!Linearise(pattern, slices, deviceFromImage, points, r, Jpose) ||
      !ScaleColumns(pattern, slices, f, deviceFromImage, points, Eigen::Vector2d(1, 1), separate, Js))
  {
    return out;
  }
  const MatrixX         G = -(Jpose.transpose() * Jpose).ldlt().solve(Jpose.transpose() * Js); // 6 × kinds
  const Eigen::Vector2d sd = separate ? Eigen::Vector2d(inPlaneScale, throughPlaneScale)
                                      : Eigen::Vector2d(std::max(inPlaneScale, throughPlaneScale), 0.0);
  const RigidTransform  imageFromDevice = deviceFromImage.Inverse();
  for (std::size_t t = 0; t < targets.size(); ++t)
  {
    const Vector3               x = targets[t], d = imageFromDevice(x) - f.centre;
    Eigen::Matrix<double, 3, 6> A;
    A.leftCols<3>() = -Skew(x);
    A.rightCols<3>() = Matrix3::Identity();
    double sum = 0.0;
    for (int c = 0; c < G.cols(); ++c)
    {
      const Vector3 along = f.normal * f.normal.dot(d);
      const Vector3 moved = !separate ? d : c == 0 ? Vector3(d - along) : along;
      const Vector3 e = deviceFromImage.R * moved - A * G.col(c);
      sum += e.squaredNorm() * sd(c) * sd(c);
    }
    out[t] = std::sqrt(sum);
  }
  return out;
}

} // namespace cfr
