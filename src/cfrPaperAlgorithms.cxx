/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPaperAlgorithms.h"

#include "cfrAbsoluteOrientation.h"

#include <cmath>
#include <limits>

namespace cfr
{
namespace
{
constexpr double Eps = std::numeric_limits<double>::epsilon();

// The labelled points of one slice, as the paper's y_i with their fiducials.
struct LabelledSlice
{
  int                  slice;
  std::vector<int>     point;    // index in the slice's points
  std::vector<int>     fiducial; // pattern index
  std::vector<Vector3> y;
};

// Labelled points per slice; fills `result.slices` with what was found and who is used.
std::vector<LabelledSlice>
CollectLabelled(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, PoseResult & result)
{
  std::vector<LabelledSlice> out;
  result.slices.assign(slices.size(), SliceResult());
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    SliceResult & sr = result.slices[k];
    sr.index = static_cast<int>(k);
    sr.pointsFound = static_cast<int>(slices[k].points.size());
    sr.labels.assign(slices[k].points.size(), -1);
    LabelledSlice ls{ static_cast<int>(k), {}, {}, {} };
    for (std::size_t p = 0; p < slices[k].points.size(); ++p)
    {
      const int label = slices[k].points[p].label;
      if (label >= 0 && label < static_cast<int>(pattern.size()))
      {
        ls.point.push_back(static_cast<int>(p));
        ls.fiducial.push_back(label);
        ls.y.push_back(slices[k].points[p].position);
      }
    }
    if (ls.y.size() < 3)
    {
      sr.status = "dropped: fewer than 3 labelled points (the paper's algorithms need known correspondence)";
      continue;
    }
    sr.used = true;
    sr.status = "used";
    for (std::size_t i = 0; i < ls.point.size(); ++i)
    {
      sr.labels[ls.point[i]] = ls.fiducial[i];
    }
    out.push_back(std::move(ls));
  }
  return out;
}

// The starting parameter of one labelled point: mid-range, or its crossing at the given pose.
double
StartParameter(const FiducialCurve & curve, const ImagePlane & plane, const Vector3 & y, const SolverOptions & options)
{
  if (options.start == StartingPoint::Given)
  {
    const RigidTransform & T = options.initialDeviceFromImage;
    const Vector3          target = T(y);
    double                 best = curve.MidParameter(), bestDistance = std::numeric_limits<double>::infinity();
    for (double s : curve.PlaneCrossings(T(plane.origin), T.R * plane.Normal()))
    {
      const double d = (curve.Position(s) - target).norm();
      if (d < bestDistance)
      {
        best = s;
        bestDistance = d;
      }
    }
    return best;
  }
  return curve.MidParameter();
}

// Every s must lie on its physical fiducial, or the answer is not a crossing of the frame. A
// tube shows in a slice up to a tube diameter past its end, so noisy data may overshoot that much.
bool
ParametersOnFiducials(const FiducialPattern & pattern, const std::vector<int> & fiducial, const VectorX & s)
{
  for (Eigen::Index i = 0; i < s.size(); ++i)
  {
    const FiducialCurve & c = pattern.Curve(fiducial[i]);
    if (!std::isfinite(s(i)))
    {
      return false;
    }
    const double end = s(i) < c.GetS0() ? c.GetS0() : (s(i) > c.GetS1() ? c.GetS1() : s(i));
    if ((c.Position(s(i)) - c.Position(end)).norm() > pattern.GetTubeDiameter())
    {
      return false;
    }
  }
  return true;
}

// The verdict, judged as the robust solver's fit is: by the in-plane distance from every used
// point to its fiducial's crossing at the found pose.
PoseResult
Finish(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, PoseResult result, bool converged,
       bool onFiducials, const SolverOptions & options)
{
  ComputeResiduals(pattern, slices, result);
  double worst = 0.0;
  int    missing = 0;
  for (const SliceResult & sr : result.slices)
  {
    for (std::size_t p = 0; p < sr.labels.size(); ++p)
    {
      if (sr.used && sr.labels[p] >= 0)
      {
        std::isfinite(sr.residuals[p]) ? void(worst = std::max(worst, sr.residuals[p])) : void(++missing);
      }
    }
  }
  const double tolerance = options.residualTolerance > 0 ? options.residualTolerance : pattern.GetTubeDiameter() / 3;
  if (!onFiducials)
  {
    result.status = PoseStatus::Failed;
    result.message = "the iteration left the fiducials' parameter ranges (a wrong local solution); try another start";
  }
  else if (!converged)
  {
    result.status = PoseStatus::NotConverged;
    result.message = "stopped at the iteration limit (" + std::to_string(options.maxIterations) +
                     ") with a largest residual of " + std::to_string(worst) + " mm";
  }
  else if (missing > 0 || !(worst <= tolerance))
  {
    result.status = PoseStatus::Failed;
    result.message =
      missing > 0 ? std::to_string(missing) + " labelled points have no crossing of their fiducial at the found pose"
                  : "converged to a largest residual of " + std::to_string(worst) + " mm (tolerance " +
                      std::to_string(tolerance) + " mm): a local minimum, or the data do not fit the pattern";
  }
  else
  {
    result.status = PoseStatus::Converged;
  }
  return result;
}

using Vector6 = Eigen::Matrix<double, 6, 1>;

// One step of algorithm 2: the least-squares solution of M r = −α δ, with block row i of M
// [0 … h_i … 0, matr(R y_i), −I] and r = [ṡ, ω, ḃ]. Each ṡ_i appears in block row i only,
// so the normal equations are eliminated per point (ṡ_i = −h_iᵀ(C_i p + α δ_i)/‖h_i‖², C_i =
// [matr(R y_i), −I], p = [ω, ḃ]) and what is left is the 6×6 Schur complement
// Σ C_iᵀ P_i C_i p = −α Σ C_iᵀ P_i δ_i, P_i = I − h_i h_iᵀ/‖h_i‖²: linear in the points where
// the dense M (3n × (n + 6)) was quadratic. Solved rank-revealing, as M was. False if not finite.
bool
SolveJointStep(const Matrix3 & R, const std::vector<Vector3> & y, const std::vector<Vector3> & tangent,
               const std::vector<Vector3> & delta, double gain, VectorX & sDot, Vector6 & pose)
{
  const std::size_t                        n = y.size();
  Matrix6                                  S = Matrix6::Zero();
  Vector6                                  g = Vector6::Zero();
  std::vector<Eigen::Matrix<double, 3, 6>> C(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    C[i] << Skew(R * y[i]), -Matrix3::Identity();
    const Vector3 &                   h = tangent[i];
    const Matrix3                     P = Matrix3::Identity() - h * h.transpose() / h.squaredNorm();
    const Eigen::Matrix<double, 6, 3> CtP = C[i].transpose() * P;
    S.noalias() += CtP * C[i];
    g.noalias() -= gain * (CtP * delta[i]);
  }
  pose = S.completeOrthogonalDecomposition().solve(g);
  sDot.resize(Eigen::Index(n));
  for (std::size_t i = 0; i < n; ++i)
  {
    const Vector3 & h = tangent[i];
    sDot(Eigen::Index(i)) = -h.dot(C[i] * pose + gain * delta[i]) / h.squaredNorm();
  }
  return pose.allFinite() && sDot.allFinite();
}

// Algorithm 1, stage 1, on one slice: the distance equations ‖x_i(s_i) − x_j(s_j)‖² = d_ij²,
// i < j, d_ij = ‖y_i − y_j‖ (eq. 1), rows in the order (0,1), (0,2), …, (n−2,n−1).
struct DistanceEquations
{
  const FiducialPattern & pattern;
  const LabelledSlice &   ls;
  int                     n, m;
  VectorX                 d2;          // d_ij²
  double                  scale = 0.0; // the largest d_ij²

  DistanceEquations(const FiducialPattern & p, const LabelledSlice & slice)
    : pattern(p)
    , ls(slice)
    , n(static_cast<int>(slice.y.size()))
    , m(n * (n - 1) / 2)
    , d2(m)
  {
    for (int i = 0, row = 0; i < n; ++i)
    {
      for (int j = i + 1; j < n; ++j, ++row)
      {
        d2(row) = (ls.y[i] - ls.y[j]).squaredNorm();
        scale = std::max(scale, d2(row));
      }
    }
  }
  std::vector<Vector3>
  Positions(const VectorX & s) const
  {
    std::vector<Vector3> x(n);
    for (int i = 0; i < n; ++i)
    {
      x[i] = pattern.Curve(ls.fiducial[i]).Position(s(i));
    }
    return x;
  }
  // ‖x_i − x_j‖² − d_ij².
  VectorX
  Errors(const std::vector<Vector3> & x) const
  {
    VectorX e(m);
    for (int i = 0, row = 0; i < n; ++i)
    {
      for (int j = i + 1; j < n; ++j, ++row)
      {
        e(row) = (x[i] - x[j]).squaredNorm() - d2(row);
      }
    }
    return e;
  }
  // J(s) of eq. 2: row (i,j) holds (x_i − x_j)·h_i in column i and −(x_i − x_j)·h_j in column j.
  MatrixX
  Jacobian(const std::vector<Vector3> & x, const VectorX & s) const
  {
    MatrixX J = MatrixX::Zero(m, n);
    for (int i = 0, row = 0; i < n; ++i)
    {
      for (int j = i + 1; j < n; ++j, ++row)
      {
        const Vector3 dx = x[i] - x[j];
        J(row, i) = dx.dot(pattern.Curve(ls.fiducial[i]).Tangent(s(i)));
        J(row, j) = -dx.dot(pattern.Curve(ls.fiducial[j]).Tangent(s(j)));
      }
    }
    return J;
  }
};

// Algorithm 1, stage 1: s(t+Δt) = s(t) + Δt (JᵀJ)⁻¹ Jᵀ w(t) (eq. 3), with w = −½ α e driving the
// squared-distance errors to zero. True if it converged; `it` counts the iterations.
bool
IterateDistances(const DistanceEquations & equations, const SolverOptions & options, VectorX & s, int & it)
{
  for (it = 0; it < options.maxIterations; ++it)
  {
    const std::vector<Vector3> x = equations.Positions(s);
    const VectorX              e = equations.Errors(x);
    // Rounding floor of ‖x_i − x_j‖²: nothing smaller is a real error.
    if (e.cwiseAbs().maxCoeff() <= 64 * Eps * equations.scale)
    {
      return true;
    }
    const MatrixX J = equations.Jacobian(x, s);
    const VectorX w = -0.5 * options.gain * e;
    const VectorX step = options.timeStep * J.completeOrthogonalDecomposition().solve(w);
    s += step;
    if (!step.allFinite())
    {
      return false;
    }
    if (step.cwiseAbs().maxCoeff() <= options.stepTolerance * std::max(1.0, s.cwiseAbs().maxCoeff()))
    {
      ++it;
      return true;
    }
  }
  return false;
}

// Algorithm 2's data: every used slice's labelled points y_i, with their fiducials and planes.
struct JointPoints
{
  const FiducialPattern &         pattern;
  std::vector<int>                fiducial;
  std::vector<Vector3>            y;
  std::vector<const ImagePlane *> plane;

  std::vector<Vector3>
  Positions(const VectorX & s) const
  {
    std::vector<Vector3> x(y.size());
    for (int i = 0; i < static_cast<int>(y.size()); ++i)
    {
      x[i] = pattern.Curve(fiducial[i]).Position(s(i));
    }
    return x;
  }
};

JointPoints
GatherJointPoints(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                  const std::vector<LabelledSlice> & labelled)
{
  JointPoints points{ pattern, {}, {}, {} };
  for (const LabelledSlice & ls : labelled)
  {
    for (std::size_t i = 0; i < ls.y.size(); ++i)
    {
      points.fiducial.push_back(ls.fiducial[i]);
      points.y.push_back(ls.y[i]);
      points.plane.push_back(&slices[ls.slice].plane);
    }
  }
  return points;
}

// Algorithm 2's starting R and b: the given pose, or R = I (Horn's rotation with MidLengthHorn)
// and b moving the centroid of the y_i onto that of the x_i(s_i).
void
StartingPose(const JointPoints & points, const VectorX & s, const SolverOptions & options, Matrix3 & R, Vector3 & b)
{
  R = Matrix3::Identity();
  b = Vector3::Zero();
  if (options.start == StartingPoint::Given)
  {
    R = options.initialDeviceFromImage.R;
    b = options.initialDeviceFromImage.b;
    return;
  }
  const int                  n = static_cast<int>(points.y.size());
  const std::vector<Vector3> x = points.Positions(s);
  Vector3                    cx = Vector3::Zero(), cy = Vector3::Zero();
  for (int i = 0; i < n; ++i)
  {
    cx += x[i] / n;
    cy += points.y[i] / n;
  }
  b = cx - cy; // R = I
  if (options.start == StartingPoint::MidLengthHorn)
  {
    if (const std::optional<RigidTransform> T = AbsoluteOrientation(points.y, x))
    {
      R = T->R;
      b = T->b;
    }
  }
}

// Algorithm 2's iteration: δ_i = x_i − (R y_i + b) (eq. 4) driven to zero by M r = −α δ (eq. 5),
// then the updates of s, R and b. True if it converged; `it` counts the iterations.
bool
IterateJoint(const JointPoints & points, const SolverOptions & options, VectorX & s, Matrix3 & R, Vector3 & b, int & it)
{
  const int n = static_cast<int>(points.y.size());
  double    scale = 1.0;
  for (int i = 0; i < n; ++i)
  {
    scale = std::max(scale, points.y[i].norm());
  }
  VectorX sDot(n);
  for (it = 0; it < options.maxIterations; ++it)
  {
    const std::vector<Vector3> x = points.Positions(s);
    std::vector<Vector3>       delta(n), tangent(n);
    double                     residual = 0.0;
    for (int i = 0; i < n; ++i)
    {
      delta[i] = x[i] - (R * points.y[i] + b);
      tangent[i] = points.pattern.Curve(points.fiducial[i]).Tangent(s(i));
      residual = std::max(residual, delta[i].norm());
    }
    if (residual <= 64 * Eps * scale)
    {
      return true; // at the rounding floor of R y + b
    }
    Vector6 pose;
    if (!SolveJointStep(R, points.y, tangent, delta, options.gain, sDot, pose))
    {
      return false;
    }
    sDot *= options.timeStep;
    pose *= options.timeStep;
    s += sDot;
    R = RotationFromVector(pose.head<3>()) * R;
    b += pose.tail<3>();
    if (std::max(sDot.cwiseAbs().maxCoeff(), pose.cwiseAbs().maxCoeff()) <=
        options.stepTolerance * std::max(1.0, s.cwiseAbs().maxCoeff()))
    {
      ++it;
      return true;
    }
  }
  return false;
}
} // namespace

PoseResult
SolvePaperDistance(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                   const SolverOptions & options)
{
  PoseResult result;
  result.algorithm = Algorithm::PaperDistance;
  const std::vector<LabelledSlice> labelled = CollectLabelled(pattern, slices, result);
  if (labelled.empty())
  {
    result.status = PoseStatus::UnderDetermined;
    result.message = "no slice has 3 or more labelled points";
    return result;
  }

  // Stage 1, slice by slice: the parameters s_i from the distances alone.
  std::vector<Vector3> ys, xs;
  bool                 converged = true, onFiducials = true;
  for (const LabelledSlice & ls : labelled)
  {
    const DistanceEquations equations(pattern, ls);
    VectorX                 s(equations.n);
    for (int i = 0; i < equations.n; ++i)
    {
      s(i) = StartParameter(pattern.Curve(ls.fiducial[i]), slices[ls.slice].plane, ls.y[i], options);
    }
    int        it = 0;
    const bool sliceConverged = IterateDistances(equations, options, s, it);
    result.iterations = std::max(result.iterations, it);
    converged = converged && sliceConverged;
    onFiducials = onFiducials && ParametersOnFiducials(pattern, ls.fiducial, s);
    const std::vector<Vector3> x = equations.Positions(s);
    for (int i = 0; i < equations.n; ++i)
    {
      ys.push_back(ls.y[i]);
      xs.push_back(x[i]);
    }
  }

  // Stage 2: R and b from the points x_i(s_i) and y_i by Horn's absolute orientation.
  const std::optional<RigidTransform> T = AbsoluteOrientation(ys, xs);
  if (!T)
  {
    result.status = PoseStatus::UnderDetermined;
    result.message = "the labelled points are collinear: no rotation about their line can be found";
    return result;
  }
  result.deviceFromImage = *T;
  return Finish(pattern, slices, std::move(result), converged, onFiducials, options);
}

PoseResult
SolvePaperJoint(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                const SolverOptions & options)
{
  PoseResult result;
  result.algorithm = Algorithm::PaperJoint;
  const JointPoints points = GatherJointPoints(pattern, slices, CollectLabelled(pattern, slices, result));
  const int         n = static_cast<int>(points.y.size());
  if (n < 3)
  {
    result.status = PoseStatus::UnderDetermined;
    result.message = "fewer than 3 labelled points in slices that have 3 or more";
    return result;
  }

  VectorX s(n);
  for (int i = 0; i < n; ++i)
  {
    s(i) = StartParameter(pattern.Curve(points.fiducial[i]), *points.plane[i], points.y[i], options);
  }
  Matrix3 R;
  Vector3 b;
  StartingPose(points, s, options, R, b);
  int        it = 0;
  const bool converged = IterateJoint(points, options, s, R, b, it);
  result.iterations = it;
  result.deviceFromImage.R = R;
  result.deviceFromImage.b = b;
  return Finish(
    pattern, slices, std::move(result), converged, ParametersOnFiducials(pattern, points.fiducial, s), options);
}

std::vector<PaperCase>
PaperSection4Cases()
{
  std::vector<PaperCase> cases;
  for (int cm = 1; cm <= 7; ++cm)
  {
    RigidTransform t;
    t.b = Vector3(0, 0, 10.0 * cm);
    cases.push_back({ "z=" + std::to_string(cm) + "cm", t });
  }
  for (int degrees = 90; degrees <= 270; degrees += 90)
  {
    RigidTransform t;
    t.R = Eigen::AngleAxisd(degrees * 3.14159265358979323846 / 180, Vector3::UnitZ()).toRotationMatrix();
    t.b = Vector3(0, 0, 40.0);
    cases.push_back({ "rot=" + std::to_string(degrees), t });
  }
  return cases;
}

} // namespace cfr
