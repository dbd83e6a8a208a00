/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrOrientationChoice_h
#define cfrOrientationChoice_h

#include "cfrPoseSolver.h"

namespace cfr
{
/** Resolve a symmetric pattern's ambiguity by which way the frame faces. A frame such as the
 * Z-frame maps onto itself under a rotation, so an image cannot tell its poses apart
 * (PoseStatus::Ambiguous, the others in `alternatives`); the user knows how it was mounted
 * (e.g. the frame's +z toward the patient's head). Among the result's pose and its
 * alternatives, keep those whose `deviceAxis` (device frame) points within 60° of
 * `imageDirection` (image LPS). If exactly one does, return it as the result: the points are
 * relabelled by their nearest crossings at that pose, the pose refined by maximum likelihood
 * over them (RefinePose), residuals, noise, covariance and predicted TRE (at
 * `options.targets`) recomputed, and the status Converged — for the robust solver's results
 * only if that pose passes the absolute verdict too (JudgePose, with the tracks as the solver
 * judged them there; else PatternMismatch), its scale checked. Otherwise the result is returned
 * unchanged, with a message saying why. Results that are not Ambiguous are returned as they are. */
PoseResult
ChooseOrientation(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                  const PoseResult & result, const Vector3 & deviceAxis, const Vector3 & imageDirection,
                  const SolverOptions & options = {});

/** The LPS direction of an anatomical name: "left" (+x), "right", "posterior" (+y),
 * "anterior", "superior" (+z), "inferior"; throws std::invalid_argument otherwise. */
Vector3
AnatomicalDirection(const std::string & name);

} // namespace cfr

#endif
