/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrPoseAssessment_h
#define cfrPoseAssessment_h

#include "cfrPoseSolver.h"

namespace cfr
{
/** How far to trust a posed result, after its status is decided: the noise and the model's
 * error apart (ModelError: the tracks' noise `noise`, the fit's σ `fitSigma`), the split test
 * (SplitTest) and the image's scale judged in millimetres (JudgeScaleInMillimetres) against
 * the predicted TRE at the frame's box and the targets.
 *
 * When the residual shows more than the noise (ModelError::noiseExplainsResidual false) the
 * pose's covariance and predicted TRE become the noise's plus the model error's; otherwise
 * they stay the fit's. The verdict gets the tolerance and split findings and a warning for
 * each of them and for the scale; a result refused as PatternMismatch whose residual the scale
 * explains has a message naming the scale as the cause. The status is never changed. */
void
AssessPose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
           const std::vector<LabelledPoint> & points, const std::vector<Vector2> & residuals,
           const NoiseEstimate & noise, double fitSigma, const SolverOptions & options, PoseResult & result);

} // namespace cfr

#endif
