/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrScaleCheck_h
#define cfrScaleCheck_h

#include "cfrPoseRefinement.h"

#include <string>

namespace cfr
{
/** \class ScaleCheck
 * \brief The image's scale against the frame's known dimensions: a check of the scanner's
 * pixel spacing and slice positions.
 *
 * The model: the true position of an image point y is c + (y − c) / s, c the centroid of the
 * points used; s > 1 means the image shows the frame larger than it is (a pixel spacing or slice
 * spacing too large by s − 1). Fitted jointly with the pose by Gauss–Newton on the same in-plane
 * residuals as the pose; σ from the inverse information, with the noise given or estimated (2N − 7
 * degrees of freedom; 2N − 8 apart). In-plane and through-plane scales are estimated apart where
 * the slices allow (parallel slices at two or more heights whose points fix both).
 *
 * CheckScale alone warns when the scale departs from 1 by more than 3σ and by more than
 * `tolerance`. JudgeScaleInMillimetres judges it by what it does instead: the largest distance
 * the departure moves a corner of the frame's box or a target once the pose has absorbed what it
 * can (CalibrationTargetError with the departure as its size), and warns when the departure is
 * beyond 3σ and that distance beyond twice the predicted TRE there (a distance at the worst
 * corner against an RMS at one point) and beyond the pattern's tolerance (a frame built that much
 * off in size would show the same): a scale too small to move the
 * needle beyond its error bar is not reported, whatever its per cent.
 * \ingroup CurveFiducialRegistration
 */
struct ScaleCheck
{
  bool        estimated = false; ///< false: too few points, or the scale is not determined
  double      scale = 1.0;       ///< isotropic
  double      sigma = 0.0;
  bool        separate = false; ///< in-plane and through-plane estimated apart
  double      inPlane = 1.0;
  double      inPlaneSigma = 0.0;
  double      throughPlane = 1.0;
  double      throughPlaneSigma = 0.0;
  double      tolerance = 0.0;          ///< the relative departure below which no warning is given (CheckScale alone)
  double      fittedRms = 0.0;          ///< mm: the in-plane rms residual with the scale fitted (isotropic)
  bool        inMillimetres = false;    ///< judged by JudgeScaleInMillimetres
  double      boxEffect = 0.0;          ///< mm: the most the departure moves a box corner or target (isotropic)
  double      inPlaneEffect = 0.0;      ///< mm: the same for the in-plane departure alone
  double      throughPlaneEffect = 0.0; ///< mm: the same for the through-plane departure alone
  double      referenceTRE = 0.0;       ///< mm: the predicted TRE the effect is held against
  bool        warning = false;
  std::string message; ///< what was found, and with a warning what to check
};

/** Check the scale of the image at the pose `deviceFromImage` with the labelled `points`, noise
 * `sigma` (> 0: given; 0: estimated from the fit). */
ScaleCheck
CheckScale(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
           const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points, double sigma,
           double tolerance);

/** Judge `check` (from CheckScale with the same arguments) by its effect in millimetres at
 * `points` of the device frame (the frame's box corners and the targets) against
 * `referenceTRE`, the largest predicted TRE there (see ScaleCheck); rewrites its warning and
 * message. */
void
JudgeScaleInMillimetres(ScaleCheck & check, const FiducialPattern & pattern,
                        const std::vector<SliceObservation> & slices, const RigidTransform & deviceFromImage,
                        const std::vector<LabelledPoint> & points, const std::vector<Vector3> & where,
                        double referenceTRE);

/** Per device-frame target: the RMS error (mm) that calibration uncertainty adds to a
 * registration — a relative 1σ error `inPlaneScale` of the pixel spacing and `throughPlaneScale`
 * of the slice spacing — after the pose has absorbed what it can: |R (y − c) − A G| σ_s for each,
 * G the pose's response to the scale (−(JᵀJ)⁻¹ Jᵀ J_s), A the target's Jacobian. Add it in
 * quadrature to the noise's predicted TRE. Slices that are not parallel take both as one. */
std::vector<double>
CalibrationTargetError(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                       const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points,
                       const std::vector<Vector3> & targets, double inPlaneScale, double throughPlaneScale);

} // namespace cfr

#endif
