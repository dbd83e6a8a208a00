/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrOrientationChoice_h
#define cfrOrientationChoice_h

#include "cfrPoseSolver.h"

namespace cfr
{
/** \class OrientationHint
 * \brief Which way a direction of the frame faces in the patient: `deviceAxis` (device frame)
 * within 60° of `imageDirection` (image LPS).
 * \ingroup CurveFiducialRegistration
 */
struct OrientationHint
{
  Vector3 deviceAxis = Vector3::UnitZ();
  Vector3 imageDirection = Vector3::UnitZ();
};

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

/** As above with several hints, all of which the pose kept must meet: a frame with more
 * symmetries than a half turn (BRW: three turns about its axis, each with a flip) needs its axis
 * and one more direction (e.g. which way one of its plates faces). Without a hint, unchanged. */
PoseResult
ChooseOrientation(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                  const PoseResult & result, const std::vector<OrientationHint> & hints,
                  const SolverOptions & options = {});

/** The hint "`name`=`direction`": the device axis `x`, `y` or `z` (a sign allowed: `-x`), or the
 * direction from the pattern's centre (the mean of its fiducials' midpoints) to the midpoint of
 * the fiducial named `name`, faces the anatomical `direction` (AnatomicalDirection). Throws
 * std::invalid_argument naming what is wrong and the fiducials' names. */
OrientationHint
FacingHint(const FiducialPattern & pattern, const std::string & text);

/** The LPS direction of an anatomical name: "left" (+x), "right", "posterior" (+y),
 * "anterior", "superior" (+z), "inferior"; throws std::invalid_argument otherwise. */
Vector3
AnatomicalDirection(const std::string & name);

} // namespace cfr

#endif
