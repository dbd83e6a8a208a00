/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrDistanceTriangle_h
#define cfrDistanceTriangle_h

#include "cfrFiducialPattern.h"

#include <array>
#include <memory>

namespace cfr
{
/** \class DistanceTriangleSolver
 * \brief The paper's distance equations for three points, against any triple of a pattern's
 * fiducials: every (s_i, s_j, s_k) on fiducials i, j, k whose points are d_ab, d_ac, d_bc apart.
 *
 * Sweeps s_i along fiducial i, finds the s_j and s_k at the right distances from x_i(s_i) on the
 * others, brackets the sign changes of the third distance's error and polishes each by
 * Levenberg–Marquardt on the 3 × 3 system. With a near-miss tolerance > 0 (mm) also the
 * least-squares points of near misses — small local minima of the error along the sweep, and
 * tangencies — whose distances are all within it of the given ones: noisy distances often have
 * no exact solution (e.g. near an extremum of a distance between two helices). The points need
 * not be coplanar, and two may lie on one fiducial (i = j: two slices crossing one rod).
 *
 * One solver serves one search: the fiducials are sampled once, with bounds on the distances
 * between every pair (CanHold rejects a triple without solving); the spheres swept for a
 * triangle's sides are shared by every triple it is tried against (SetTriangle starts anew).
 * Limits: a solution at a tangency of the sweep (two roots of one equation merging between
 * samples) may be missed; the caller tries other triangles.
 * \ingroup CurveFiducialRegistration
 */
class DistanceTriangleSolver
{
public:
  explicit DistanceTriangleSolver(const FiducialPattern & pattern);
  ~DistanceTriangleSolver();
  DistanceTriangleSolver(const DistanceTriangleSolver &) = delete;
  DistanceTriangleSolver &
  operator=(const DistanceTriangleSolver &) = delete;

  /** The triangle to solve next: its sides d_ab, d_ac, d_bc (mm) and the near-miss tolerance. */
  void
  SetTriangle(double dab, double dac, double dbc, double nearMiss);

  /** False when fiducials (i, j, k) cannot hold the triangle at all: a side outside the bounds
   * of the distances between its two fiducials (widened by the near-miss tolerance). */
  bool
  CanHold(int i, int j, int k) const;

  /** The same for one side (0: d_ab on fiducials f, g; 1: d_ac; 2: d_bc), so that a search can
   * reject a pair before it tries its third fiducials. */
  bool
  CanHoldSide(int side, int f, int g) const;

  /** The solutions (s_i, s_j, s_k), each within the fiducials' ranges (2% slack). */
  std::vector<std::array<double, 3>>
  Solve(int i, int j, int k);

private:
  struct Impl;
  std::unique_ptr<Impl> m_Impl;
};

/** One triangle against one triple: DistanceTriangleSolver for a single use. */
std::vector<std::array<double, 3>>
SolveDistanceTriangle(const FiducialPattern & pattern, int i, int j, int k, double dij, double dik, double djk,
                      double nearMiss = 0.0);

} // namespace cfr

#endif
