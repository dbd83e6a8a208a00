/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrCrossingBias.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cfr
{
Vector2
CrossingCentroidOffset(const FiducialCurve & curve, const PlaneAtPose & device, double s, double profileVariance,
                       double tubeRadius)
{
  Vector3 h, k;
  curve.TangentAndSecondDerivative(s, h, k);
  const double hn = h.dot(device.N), kn = k.dot(device.N), hh = h.squaredNorm();
  // Within a degree of parallel to the plane the tube is no blob, and 1/hn blows up.
  if (!(std::abs(hn) > 0.02 * std::sqrt(hh)))
  {
    return Vector2::Zero();
  }
  // The centre line at height z over the mid-plane: s(z) = s + z / hn − ½ kn z² / hn³ + O(z³).
  const Vector2 p1 = device.P * h / hn;
  const Vector2 p2 = device.P * (k - h * (kn / hn)) / (hn * hn);
  // log area = log|h| − log|h·N| along s; d/dz = (1 / hn) d/ds.
  const double  a1 = (h.dot(k) / hh - kn / hn) / hn;
  const Vector2 slab = profileVariance * (a1 * p1 + 0.5 * p2);
  // The tube's own width: over a disc of radius r about the centre line (unit tangent t, cosine
  // of the tilt c, curvature vector K), ½ (1 − c²) / c² K − (K·N) (1 / c + 3 (1 − c²) / (2 c³)) t,
  // times r² / 4 — zero for a cut square to the tube.
  const Vector3 t = h / std::sqrt(hh);
  const Vector3 K = (k - k.dot(t) * t) / hh;
  const double  c = std::abs(t.dot(device.N)) / 1.0, sign = t.dot(device.N) > 0 ? 1.0 : -1.0;
  const double  KN = K.dot(device.N) * sign; // the tangent turned to face N, as c is
  const Vector3 width = 0.5 * (1 - c * c) / (c * c) * K - KN * (1 / c + 1.5 * (1 - c * c) / (c * c * c)) * (sign * t);
  return slab + 0.25 * tubeRadius * tubeRadius * (device.P * width);
}

double
CrossSectionLength(double tubeDiameter, const Vector3 & h, const Vector3 & N)
{
  const double c = std::abs(h.dot(N)) / h.norm();
  return c > 0.02 ? tubeDiameter / c : tubeDiameter / 0.02;
}

namespace
{
/** Whether the cross-section of `fiducial` at image point x (plane at the pose `device`) touches
 * another fiducial's among `crossings`. */
bool
Crowded(const FiducialPattern & pattern, const PlaneAtPose & device, const ImagePlane & plane,
        const std::vector<Crossing> & crossings, int fiducial, double s, const Vector3 & x, double margin)
{
  const double D = pattern.GetTubeDiameter();
  const double own = CrossSectionLength(D, pattern.Curve(std::size_t(fiducial)).Tangent(s), device.N);
  for (const Crossing & c : crossings)
  {
    if (c.fiducial == fiducial)
    {
      continue;
    }
    const double other = CrossSectionLength(D, pattern.Curve(std::size_t(c.fiducial)).Tangent(c.parameter), device.N);
    if ((plane.ToPlane(c.imagePoint) - plane.ToPlane(x)).norm() < 0.5 * (own + other) + margin)
    {
      return true;
    }
  }
  return false;
}
} // namespace

CrossingBiasCorrection
PredictCrossingBias(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                    const PoseResult & result, double profileVariance, double crowdingMargin)
{
  CrossingBiasCorrection out;
  out.offsets.resize(slices.size());
  out.crowded.resize(slices.size());
  const RigidTransform & pose = result.deviceFromImage;
  for (std::size_t k = 0; k < slices.size(); ++k)
  {
    const SliceObservation & slice = slices[k];
    out.offsets[k].assign(slice.points.size(), Vector3::Zero());
    out.crowded[k].assign(slice.points.size(), false);
    if (k >= result.slices.size())
    {
      continue;
    }
    const std::vector<int> &    labels = result.slices[k].labels;
    const PlaneAtPose           device = PlaneInDevice(pose, slice.plane);
    const std::vector<Crossing> crossings = PredictCrossings(pattern, pose, slice.plane, pattern.GetTubeDiameter());
    for (std::size_t i = 0; i < slice.points.size() && i < labels.size(); ++i)
    {
      if (labels[i] < 0 || labels[i] >= static_cast<int>(pattern.size()))
      {
        continue;
      }
      const FiducialCurve & curve = pattern.Curve(std::size_t(labels[i]));
      const CrossingFit     fit =
        EvaluateCrossing(curve, pose, slice.plane, slice.points[i].position, std::numeric_limits<double>::quiet_NaN());
      if (!fit.valid)
      {
        continue;
      }
      if (Crowded(pattern, device, slice.plane, crossings, labels[i], fit.s, fit.imagePoint, crowdingMargin))
      {
        out.crowded[k][i] = true;
        ++out.crowdedPoints;
        continue;
      }
      const Vector2 d =
        profileVariance > 0
          ? CrossingCentroidOffset(curve, device, fit.s, profileVariance, 0.5 * pattern.GetTubeDiameter())
          : Vector2::Zero();
      const Vector3 offset = d.x() * slice.plane.u + d.y() * slice.plane.v;
      out.offsets[k][i] = offset;
      if (offset.squaredNorm() > 0)
      {
        ++out.corrected;
        out.largest = std::max(out.largest, offset.norm());
      }
    }
  }
  return out;
}

} // namespace cfr
