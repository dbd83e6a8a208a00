/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrPaperAlgorithms_h
#define cfrPaperAlgorithms_h

#include "cfrPoseSolver.h"

namespace cfr
{
/** The seed paper's algorithm 1 (section 2.1), over every slice with ≥ 3 labelled points.
 * Stage 1, per slice: J(s) ṡ = w (eq. 2) with row (i,j) of J holding (x_i − x_j)·h_i in
 * column i and −(x_i − x_j)·h_j in column j, and w_ij = −(α/2)(‖x_i − x_j‖² − d_ij²), so the
 * squared-distance error decays as exp(−α t); s ← s + Δt J⁺ w (eq. 3, J⁺ the least-squares
 * pseudo-inverse (JᵀJ)⁻¹Jᵀ, taken rank-revealing because J loses rank on perpendicular
 * slices). Stage 2: Horn on all pairs (y_i, x_i(s_i)). Prefer SolvePose. */
PoseResult
SolvePaperDistance(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                   const SolverOptions & options);

/** The seed paper's algorithm 2 (section 2.2), all labelled points of all slices jointly:
 * M r = −α δ (eq. 5), M's block row i = [0 … h_i … 0, matr(R y_i), −I], r = [ṡ, ω, ḃ];
 * s ← s + Δt ṡ, R ← exp(Δt matr(ω)) R (the paper's [I + Δt matr(ω)] R to first order, kept
 * a rotation), b ← b + Δt ḃ. Prefer SolvePose. */
PoseResult
SolvePaperJoint(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                const SolverOptions & options);

/** One experiment of the paper's section 4: the true pose of the image plane z = 0 (image
 * frame) relative to the device, i.e. the R_the, b_the that the algorithms must recover. */
struct PaperCase
{
  std::string    name;
  RigidTransform deviceFromImage;
};

/** Section 4's cases: the image plane translated along z from 1 to 7 cm in 1 cm steps, and
 * rotated about z by 90°, 180°, 270° (at z = 4 cm, mid-length: the paper gives no height). */
std::vector<PaperCase>
PaperSection4Cases();

} // namespace cfr

#endif
