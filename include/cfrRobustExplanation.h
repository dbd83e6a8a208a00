/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRobustExplanation_h
#define cfrRobustExplanation_h

#include "cfrCorrespondenceSearch.h"
#include "cfrPoseSolver.h"

#include <set>

namespace cfr
{
/** The pieces of the robust solver (cfrRobustSolver.h): an explanation of the slices
 * (cfrRobustExplanation.h), the hypothesis search that finds them (cfrRobustSearch.h), the
 * winner's near-symmetric twins (cfrRobustTwins.h), their ranking (cfrRobustRanking.h) and the
 * result with its status (cfrRobustResult.h). Internal: SolveRobust is the entry. */
namespace robust
{
/** \class Explanation
 * \brief A pose with its correspondence, refined over every slice.
 * \ingroup CurveFiducialRegistration
 */
struct Explanation
{
  RigidTransform             deviceFromImage;
  std::vector<LabelledPoint> points;
  RefinementResult           refinement;
  double                     sigma = 0.0;  ///< the σ of its gates and covariance (given or estimated)
  int                        sigmaDof = 0; ///< the degrees of freedom σ was estimated with (0: given)
  bool                       hasCovariance = false;
  Matrix6                    covariance = Matrix6::Zero();
  double                     cost = 0.0; ///< MSAC, see Better
  std::set<int>              sources;    ///< the seeds whose hypotheses led to it (-1: triangles across slices)
  /** Judge's answer (cfrRobustRanking.h), a function of the pose, points and residuals above
   * (fixed once explained) and of the search: kept, so each Rank and Covers judges a new
   * explanation only. */
  mutable Verdict verdict;
  mutable bool    judged = false;
};

/** From a hypothesis to a refined explanation of all slices: assign the points to the predicted
 * crossings (gates widened by the pose's uncertainty), refine, repeat until the labels settle.
 * The slices the hypothesis was verified on start from its own labels, which its search judged
 * by the hypothesis' covariance (a fresh assignment knows none yet and could drop a crossing
 * past an end). Its cost is MSAC over every point of the slices. */
Explanation
Explain(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
        const PoseHypothesis & hypothesis, const SolverOptions & options, double gate);

/** The lower MSAC cost over all points (each min(r², T²), T² for each point left out,
 * T = gate / 2): more points explained wins unless their fit is loose. */
bool
Better(const Explanation & a, const Explanation & b);

/** True if `pose` lies within 3σ of the explanation's pose (Mahalanobis, its information). */
bool
WithinUncertainty(const Explanation & e, const RigidTransform & pose);

/** The same pose to rounding (1e-6 in R, 1e-4 mm in b). */
bool
SamePose(const RigidTransform & a, const RigidTransform & b);

/** Whether two hypotheses are the same bits as far as Explain reads them (pose and labels). */
bool
SameHypothesis(const PoseHypothesis & a, const PoseHypothesis & b);

} // namespace robust
} // namespace cfr

#endif
