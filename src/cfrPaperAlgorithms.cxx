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

  std::vector<Vector3> ys, xs;
  bool                 converged = true, onFiducials = true;
  for (const LabelledSlice & ls : labelled)
  {
    const int n = static_cast<int>(ls.y.size());
    const int m = n * (n - 1) / 2;
    VectorX   s(n);
    for (int i = 0; i < n; ++i)
    {
      s(i) = StartParameter(pattern.Curve(ls.fiducial[i]), slices[ls.slice].plane, ls.y[i], options);
    }
    VectorX d2(m);
    double  scale = 0.0;
    for (int i = 0, row = 0; i < n; ++i)
    {
      for (int j = i + 1; j < n; ++j, ++row)
      {
        d2(row) = (ls.y[i] - ls.y[j]).squaredNorm();
        scale = std::max(scale, d2(row));
      }
    }
    const auto positions = [&](const VectorX & sv) {
      std::vector<Vector3> x(n);
      for (int i = 0; i < n; ++i)
      {
        x[i] = pattern.Curve(ls.fiducial[i]).Position(sv(i));
      }
      return x;
    };
    const auto errors = [&](const std::vector<Vector3> & x) {
      VectorX e(m);
      for (int i = 0, row = 0; i < n; ++i)
      {
        for (int j = i + 1; j < n; ++j, ++row)
        {
          e(row) = (x[i] - x[j]).squaredNorm() - d2(row);
        }
      }
      return e;
    };

    bool sliceConverged = false;
    int  it = 0;
    for (; it < options.maxIterations; ++it)
    {
      const std::vector<Vector3> x = positions(s);
      const VectorX              e = errors(x);
      // Rounding floor of ‖x_i − x_j‖²: nothing smaller is a real error.
      if (e.cwiseAbs().maxCoeff() <= 64 * Eps * scale)
      {
        sliceConverged = true;
        break;
      }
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
      const VectorX w = -0.5 * options.gain * e;
      const VectorX step = options.timeStep * J.completeOrthogonalDecomposition().solve(w);
      s += step;
      if (!step.allFinite())
      {
        break;
      }
      if (step.cwiseAbs().maxCoeff() <= options.stepTolerance * std::max(1.0, s.cwiseAbs().maxCoeff()))
      {
        sliceConverged = true;
        ++it;
        break;
      }
    }
    result.iterations = std::max(result.iterations, it);
    converged = converged && sliceConverged;
    onFiducials = onFiducials && ParametersOnFiducials(pattern, ls.fiducial, s);
    const std::vector<Vector3> x = positions(s);
    for (int i = 0; i < n; ++i)
    {
      ys.push_back(ls.y[i]);
      xs.push_back(x[i]);
    }
  }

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
  const std::vector<LabelledSlice> labelled = CollectLabelled(pattern, slices, result);
  std::vector<int>                 fiducial;
  std::vector<Vector3>             y;
  std::vector<const ImagePlane *>  plane;
  for (const LabelledSlice & ls : labelled)
  {
    for (std::size_t i = 0; i < ls.y.size(); ++i)
    {
      fiducial.push_back(ls.fiducial[i]);
      y.push_back(ls.y[i]);
      plane.push_back(&slices[ls.slice].plane);
    }
  }
  const int n = static_cast<int>(y.size());
  if (n < 3)
  {
    result.status = PoseStatus::UnderDetermined;
    result.message = "fewer than 3 labelled points in slices that have 3 or more";
    return result;
  }

  VectorX s(n);
  for (int i = 0; i < n; ++i)
  {
    s(i) = StartParameter(pattern.Curve(fiducial[i]), *plane[i], y[i], options);
  }
  const auto positions = [&]() {
    std::vector<Vector3> x(n);
    for (int i = 0; i < n; ++i)
    {
      x[i] = pattern.Curve(fiducial[i]).Position(s(i));
    }
    return x;
  };
  Matrix3 R = Matrix3::Identity();
  Vector3 b = Vector3::Zero();
  if (options.start == StartingPoint::Given)
  {
    R = options.initialDeviceFromImage.R;
    b = options.initialDeviceFromImage.b;
  }
  else
  {
    const std::vector<Vector3> x = positions();
    Vector3                    cx = Vector3::Zero(), cy = Vector3::Zero();
    for (int i = 0; i < n; ++i)
    {
      cx += x[i] / n;
      cy += y[i] / n;
    }
    b = cx - cy; // R = I
    if (options.start == StartingPoint::MidLengthHorn)
    {
      if (const std::optional<RigidTransform> T = AbsoluteOrientation(y, x))
      {
        R = T->R;
        b = T->b;
      }
    }
  }

  double scale = 1.0;
  for (int i = 0; i < n; ++i)
  {
    scale = std::max(scale, y[i].norm());
  }
  bool    converged = false;
  int     it = 0;
  VectorX sDot(n);
  for (; it < options.maxIterations; ++it)
  {
    const std::vector<Vector3> x = positions();
    std::vector<Vector3>       delta(n), tangent(n);
    double                     residual = 0.0;
    for (int i = 0; i < n; ++i)
    {
      delta[i] = x[i] - (R * y[i] + b);
      tangent[i] = pattern.Curve(fiducial[i]).Tangent(s(i));
      residual = std::max(residual, delta[i].norm());
    }
    if (residual <= 64 * Eps * scale)
    {
      converged = true; // at the rounding floor of R y + b
      break;
    }
    Vector6 pose;
    if (!SolveJointStep(R, y, tangent, delta, options.gain, sDot, pose))
    {
      break;
    }
    sDot *= options.timeStep;
    pose *= options.timeStep;
    s += sDot;
    R = RotationFromVector(pose.head<3>()) * R;
    b += pose.tail<3>();
    if (std::max(sDot.cwiseAbs().maxCoeff(), pose.cwiseAbs().maxCoeff()) <=
        options.stepTolerance * std::max(1.0, s.cwiseAbs().maxCoeff()))
    {
      converged = true;
      ++it;
      break;
    }
  }
  result.iterations = it;
  result.deviceFromImage.R = R;
  result.deviceFromImage.b = b;
  return Finish(pattern, slices, std::move(result), converged, ParametersOnFiducials(pattern, fiducial, s), options);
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
