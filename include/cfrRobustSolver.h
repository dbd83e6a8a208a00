/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRobustSolver_h
#define cfrRobustSolver_h

#include "cfrPoseSolver.h"

namespace cfr
{
/** The robust solver behind Algorithm::Robust: no labels, no initial guess, stray points
 * rejected, all slices jointly, with covariance and predicted TRE. Prefer SolvePose.
 *
 * Works for any pattern of lines and helices (FiducialCurve), in four steps:
 * 1. Start (cfrCorrespondenceSearch.h, SearchSlice): in up to three of the richest slices
 *    (spread over the set), every triangle of observed points, largest first, is matched
 *    against every ordered triple of fiducials by solving the paper's distance equations
 *    for three points (SolveDistanceTriangle: a sweep along one fiducial with root
 *    bracketing on the other two, then Levenberg–Marquardt; noisy triangles that no points
 *    of the curves fit exactly are taken at their near misses). Each solution gives a pose
 *    by Horn; the pose predicts the slice's crossings, which are matched one to one to its
 *    points within twice the gate; hypotheses matching ≥ 4 points are refined on the slice and re-matched within
 *    the gate, and ranked by their MSAC cost (each point min(d², T²), T = gate / 2). The
 *    search ends once two triangles have produced a hypothesis that explains every crossing
 *    it predicts and fits within the noise (SolverOptions::noiseSigma, or 5% of a tube
 *    diameter per point when unknown) — with several slices, one that two triangles produced
 *    is enough, the other slices judge it — else after every triangle; if nothing fit
 *    tightly, a second pass verifies within twice the search gate.
 * 2. Correspondence (AssignLabels): the best hypotheses of each seed predict the crossings
 *    of every slice; points are matched one to one, nearest first, within the gate
 *    (SolverOptions::outlierDistance, default max(tube diameter, 6σ)) widened to 3 standard
 *    deviations of the predicted crossing under the current pose covariance; the rest are
 *    stray (label −1). Given labels (≥ 0) are honoured.
 * 3. Refinement (cfrPoseRefinement.h, RefinePose): maximum likelihood over all slices —
 *    Levenberg–Marquardt on the six pose parameters minimising the in-plane distances between
 *    observed points and the predicted crossings of their fiducials, s eliminated by the
 *    implicit function theorem (cfrCrossingModel.h); then, with robustLoss, Huber at 3σ.
 *    Steps 2–3 repeat until the labels settle. Stops on step, gradient (MINPACK gtol) or
 *    no-decrease; the iteration limit (SolverOptions::maxIterations) gives NotConverged.
 * 4. Verdict: the explanation with the lowest MSAC cost over all points wins; with σ given
 *    the cap T² is at least the likelihood-ratio value 2σ² ln(A / 2πσ²), A the area a stray
 *    may fall in, so a loose fit of every point beats a tight fit of fewer; with σ unknown an
 *    explanation of more points replaces the winner when its extra sum of squares passes an
 *    F-test (99.9%) against the winner's own noise (noise-free strays never pass). Another
 *    explanation with as many points, a pose outside the winner's 3σ region and a sum of
 *    squares within Δχ² = 9 (σ given; with σ estimated from ν degrees of freedom the same
 *    tail of F(2, ν): ν (e^(9/ν) − 1), 34 for a single slice of 5 points) makes the result
 *    Ambiguous (`alternatives`): e.g. the Z-frame's exact half-turn symmetry about its y axis,
 *    or a noisy single slice with two minima. The covariance is
 *    σ² (JᵀJ)⁻¹ with σ given or estimated with 2N − 6 degrees of freedom; predictedTRE at
 *    SolverOptions::targets is sqrt(trace(A Σ Aᵀ)) (cfrCramerRao.h, TargetErrorRMS).
 *
 * Statuses: Converged; Ambiguous (alternatives filled); NotConverged (iteration limit);
 * UnderDetermined — fewer than 4 points in all, no slice with 3 points off one line (e.g.
 * slices parallel to a line frame's rods, or collinear points), or points that leave a
 * pose direction unfixed (singular information); Failed — no placement of the pattern
 * explains any slice. A slice none of whose points matches is dropped (SliceResult::used
 * false, status says why).
 *
 * Limits: needs one slice with ≥ 3 non-collinear points on 3 distinct fiducials, plus a
 * 4th point anywhere to verify; cost grows as n³ in a slice's points and m³ in the pattern's
 * fiducials (single slice of the paper's frame: 5–25 ms; 60 slices: tens of ms). Single
 * slices fix the out-of-plane pose weakly: with noise, distinct local minima of nearly
 * equal fit can exist and the error can exceed the (local) Cramér–Rao bound; use several
 * slices. A solution at a tangency of the triangle sweep can be missed in one triangle and
 * is then found from another (in single near-axial slices of the Z-frame, whose parallel
 * rods make the triangle equations ill-conditioned, the mirror pose is missed in ~0.5% of
 * cases; several slices find it). Crossings are continued past a fiducial's ends by what
 * noise and pose uncertainty allow (at most two tube diameters). Symmetric patterns are
 * reported Ambiguous, never resolved by guessing: the caller must know which way the frame
 * faces.
 */
PoseResult
SolveRobust(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
            const SolverOptions & options);

} // namespace cfr

#endif
