/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrSplitTest.h"

#include "cfrCramerRao.h"

#include ITK_EIGEN(Eigenvalues)

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <sstream>

namespace cfr
{
namespace
{
// The slices used, by height along the first one's normal (by index when they are not parallel).
std::vector<int>
UsedSlicesInOrder(const std::vector<SliceObservation> & slices, const std::vector<LabelledPoint> & points)
{
  std::vector<int> used;
  for (const LabelledPoint & p : points)
  {
    used.push_back(p.slice);
  }
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  const Vector3 n = slices[used.front()].plane.Normal();
  const bool    parallel =
    std::all_of(used.begin(), used.end(), [&](int k) { return slices[k].plane.Normal().cross(n).norm() < 1e-3; });
  if (parallel)
  {
    std::stable_sort(used.begin(), used.end(), [&](int a, int b) {
      return slices[a].plane.origin.dot(n) < slices[b].plane.origin.dot(n);
    });
  }
  return used;
}

// One half: its refined pose, the noise's (JᵀJ)⁻¹ and the model's response at the full pose.
struct Half
{
  bool                       valid = false;
  std::vector<LabelledPoint> points;
  RigidTransform             pose;
  Matrix6                    inverse = Matrix6::Zero();
  MatrixX                    response;
};

Half
FitHalf(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, const RigidTransform & pose,
        std::vector<LabelledPoint> points, const ModelTerms & terms)
{
  Half    h;
  MatrixX J;
  if (points.size() < 4 || !StackedJacobian(pattern, slices, pose, points, J) ||
      !CovarianceFromInformation(J.transpose() * J, 1.0, h.inverse))
  {
    return h;
  }
  h.response = ModelResponse(h.inverse * J.transpose(), points, terms, pattern.size());
  const RefinementResult r = RefinePose(pattern, slices, pose, points, RefinementOptions{});
  h.valid = r.valid;
  h.pose = r.deviceFromImage;
  h.points = points;
  return h;
}

// √(δᵀ C⁻¹ δ / 6), C equilibrated and its null directions left out.
double
Ratio(const Eigen::Matrix<double, 6, 1> & delta, const Matrix6 & C)
{
  const Eigen::Matrix<double, 6, 1>      d = C.diagonal().cwiseMax(1e-300).cwiseSqrt();
  const Matrix6                          scaled = d.cwiseInverse().asDiagonal() * C * d.cwiseInverse().asDiagonal();
  const Eigen::Matrix<double, 6, 1>      x = delta.cwiseQuotient(d);
  Eigen::SelfAdjointEigenSolver<Matrix6> eig(scaled);
  double                                 chi = 0.0;
  for (int k = 0; k < 6; ++k)
  {
    const double e = eig.eigenvalues()(k);
    if (e > 1e-12 * eig.eigenvalues().maxCoeff())
    {
      const double c = eig.eigenvectors().col(k).dot(x);
      chi += c * c / e;
    }
  }
  return std::sqrt(chi / 6.0);
}

// The pair's difference against the predicted errors, and its largest distance at the box.
SplitHalves
Compare(const std::string & name, const Half & a, const Half & b, const ModelTerms & terms, double fitSigma,
        const std::vector<Vector3> & corners)
{
  SplitHalves out;
  out.name = name;
  out.points[0] = static_cast<int>(a.points.size());
  out.points[1] = static_cast<int>(b.points.size());
  if (!a.valid || !b.valid)
  {
    return out;
  }
  const Matrix3               dR = b.pose.R * a.pose.R.transpose();
  Eigen::Matrix<double, 6, 1> delta;
  delta << VectorFromRotation(dR), b.pose.b - dR * a.pose.b;
  const Matrix6 sum = a.inverse + b.inverse;
  const MatrixX m = a.response - b.response;
  out.ratio = Ratio(delta, terms.noiseSigma * terms.noiseSigma * sum + Matrix6(m * m.transpose()));
  out.whiteRatio = fitSigma > 0 ? Ratio(delta, fitSigma * fitSigma * sum) : 0.0;
  const RigidTransform imageFromA = a.pose.Inverse();
  for (const Vector3 & x : corners)
  {
    out.boxDifference = std::max(out.boxDifference, (b.pose(imageFromA(x)) - x).norm());
  }
  out.computed = true;
  return out;
}

std::string
Describe(const SplitTest & t)
{
  std::ostringstream out;
  out << std::setprecision(3) << "split test:";
  const char * separator = " ";
  for (const SplitHalves & s : t.splits)
  {
    out << separator << s.name << " ";
    if (s.computed)
    {
      out << s.boxDifference << " mm apart at the frame's box, " << s.ratio << " x the predicted";
    }
    else
    {
      out << "not computed (a half does not fix the pose)";
    }
    separator = "; ";
  }
  if (t.warning)
  {
    out << ": the pose depends on which slices are used beyond what noise and the model's error predict (over "
        << SplitTest::Limit << "): the frame, or the scanner's geometry, is not as the pattern says";
  }
  return out.str();
}
} // namespace

std::vector<Vector3>
PatternBoxCorners(const FiducialPattern & pattern)
{
  Vector3 lo = Vector3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t i = 0; i < pattern.size(); ++i)
  {
    const FiducialCurve & c = pattern.Curve(i);
    for (int k = 0; k <= 64; ++k)
    {
      const Vector3 x = c.Position(c.GetS0() + (c.GetS1() - c.GetS0()) * k / 64.0);
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  }
  std::vector<Vector3> corners;
  for (int k = 0; k < 8 && pattern.size() > 0; ++k)
  {
    corners.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  }
  return corners;
}

SplitTest
RunSplitTest(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
             const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points,
             const ModelTerms & terms, double fitSigma)
{
  SplitTest t;
  if (points.empty() || !(terms.noiseSigma > 0))
  {
    return t;
  }
  const std::vector<int> order = UsedSlicesInOrder(slices, points);
  if (order.size() < 2)
  {
    return t;
  }
  std::map<int, int> rank;
  for (std::size_t i = 0; i < order.size(); ++i)
  {
    rank[order[i]] = static_cast<int>(i);
  }
  std::vector<LabelledPoint> odd, even, lower, upper;
  for (const LabelledPoint & p : points)
  {
    const int r = rank[p.slice];
    (r % 2 ? odd : even).push_back(p);
    (2 * r < static_cast<int>(order.size()) ? lower : upper).push_back(p);
  }
  const std::vector<Vector3> corners = PatternBoxCorners(pattern);
  const auto                 fit = [&](const std::vector<LabelledPoint> & half) {
    return FitHalf(pattern, slices, deviceFromImage, half, terms);
  };
  t.splits.push_back(Compare("odd-even", fit(odd), fit(even), terms, fitSigma, corners));
  t.splits.push_back(Compare("lower-upper", fit(lower), fit(upper), terms, fitSigma, corners));
  for (const SplitHalves & s : t.splits)
  {
    t.computed = t.computed || s.computed;
    t.maxRatio = std::max(t.maxRatio, s.ratio);
    t.maxWhiteRatio = std::max(t.maxWhiteRatio, s.whiteRatio);
    t.maxBoxDifference = std::max(t.maxBoxDifference, s.boxDifference);
  }
  t.warning = t.maxRatio > SplitTest::Limit;
  t.message = t.computed ? Describe(t) : "split test: not computed (no two halves of the slices fix the pose)";
  return t;
}

} // namespace cfr
