/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrVerdict_h
#define cfrVerdict_h

#include "cfrPoseRefinement.h"
#include "cfrTracks.h"

#include <string>
#include <vector>

namespace cfr
{
/** \class VerdictOptions
 * \brief The thresholds of the absolute verdict (see Verdict).
 * \ingroup CurveFiducialRegistration
 */
struct VerdictOptions
{
  /** (c) A pose is a detection only if the expected number of poses that would explain as many
   * points as well by chance (the number of false alarms) is below this: Moisan and Stival's ε. */
  double maxFalseAlarms = 1.0;
  /** (a) The size of the residual test: a right pose at the expected noise fails it this often. */
  double residualFalseRejection = 1e-4;
  /** (b) The fraction of the crossings predicted inside the imaged slices that must be found. */
  double minCrossingsFound = 0.5;
};

/** \class Verdict
 * \brief Whether a pose explains the data as a frame of the pattern would, and beyond chance.
 *
 * (a) Residual: Σ |r|² / σ² over the points used, against the χ² quantile with 2N − 6 degrees of
 * freedom at 1 − residualFalseRejection (Wilson–Hilferty), σ the expected centroid noise: the
 * given noise (SolverOptions::noiseSigma), else what the image allows
 * (SolverOptions::expectedNoiseSigma), else a quarter of the tube diameter (about the most a
 * detected tube's centroid can be off).
 * (b) The frame explained: the crossings the pose predicts inside the imaged slices (within each
 * slice's field, more than a tube diameter from a fiducial's end, where a blob must show) are
 * found — at least minCrossingsFound of them —, and no track of linked points (cfrTracks.h) is
 * split, the pose explaining part of it and leaving at least 3 and half of its points: those
 * are true points it cannot fit, not strays.
 * (c) Significance, a-contrario (Moisan & Stival, "A probabilistic criterion to detect rigid
 * point matches between two images", IJCV 2004, adapted to points on curves), counting only the
 * points that are independent evidence: n the points outside a track plus the two ends of each
 * track (cfrTracks.h), k the explained points at the two ends of each run of one fiducial's
 * points through successive slices (one slice's gap allowed), and a helix's run's middle point
 * (its bend). The points between continue a smooth tube that any pose fitting its ends fits
 * too: counted one by one, two tubes matched over a few slices would be as significant as the
 * whole frame. With m fiducials, the number of false alarms is
 *   NFA = (n − 3) · C(n, k) · C(k, 3) · 8 m³ · P,  P = min(1, t^(k−3) / (k−3)!),
 *   t = Σ_j c_j π r_j² / A_j,
 * the number of ways to pick the explained points and the three that fix a pose, the poses three
 * points give (m³ triples of fiducials, up to 8 solutions each: a triangle on three lines has 8),
 * times the probability that k − 3 points scattered at random over their slices fall as close to
 * the predicted crossings: r_j the residual of point j, c_j the crossings predicted in its slice,
 * A_j the area its blobs may fall in (the slice's field if given, else the disc spanned by its
 * points, at least the disc of the pattern's bounding sphere). P bounds the chance that k − 3
 * uniform variables sum to t or less. Significant when NFA < maxFalseAlarms.
 * \ingroup CurveFiducialRegistration
 */
struct Verdict
{
  bool judged = false; ///< false when the solver stopped before judging (too few points, singular)

  // (a) the residual against the expected noise
  double      expectedSigma = 0.0;     ///< mm
  std::string expectedSigmaSource;     ///< "given", "image" or "default"
  double      residualChiSquare = 0.0; ///< Σ |r|² / σ²
  int         residualDof = 0;         ///< 2N − 6
  double      residualBound = 0.0;     ///< the χ² quantile it is held against
  bool        residualConsistent = false;

  // (b) the frame explained
  int crossingsPredicted = 0; ///< inside the imaged slices, where a blob must show
  int crossingsFound = 0;
  int pointsExplained = 0; ///< all of them, the residual's; (c) counts the independent ones
  int pointsTotal = 0;
  int tracksSplit = 0;       ///< tracks the pose explains in part, leaving true points out
  int tracksUnexplained = 0; ///< tracks of ≥ 4 points, rising more than four tubes through the stack, the pose leaves
                             ///< out entirely (a frame it does not fit, or other objects)
  bool explainsFrame = false;

  // (c) significance against chance
  double log10FalseAlarms = 0.0;
  bool   significant = false;

  /** What the pose's assessment found beyond (a)–(c) (cfrPoseAssessment.h): they do not refuse
   * the pose, they say how far to trust it. The residual within noise plus the pattern's
   * tolerance (ModelError), the split test within its limit (SplitTest), and each warning. */
  bool                     withinTolerance = true;
  bool                     splitConsistent = true;
  std::vector<std::string> warnings;

  /** All three hold. */
  bool
  Passed() const
  {
    return judged && residualConsistent && explainsFrame && significant;
  }
};

/** The χ² quantile with `dof` degrees of freedom exceeded with probability `tail`
 * (Wilson–Hilferty; within a few % above the exact value for dof ≥ 1). */
double
ChiSquareQuantile(int dof, double tail);

/** The F(d1, d2) quantile exceeded with probability `tail` (Paulson's normal approximation:
 * within 5% for d1, d2 ≥ 20; too large, up to twice, for d2 near 4; infinite below). */
double
FQuantile(int d1, int d2, double tail);

/** log10 of the number of false alarms of a match (see Verdict): `points` in all, `explained` of
 * them matched, `fiducials` in the pattern, t = Σ_j c_j π r_j² / A_j. */
double
Log10FalseAlarms(int points, int explained, int fiducials, double t);

/** The radius of the pattern's bounding sphere about its centre (mm). */
double
PatternRadius(const FiducialPattern & pattern);

/** Judge the pose `deviceFromImage` with its `points` and their in-plane `residuals` (per
 * point, as RefinementResult gives them) on `slices`; `tracks` from LinkTracks; `gate` the
 * distance within which a point counts as a crossing's; `expectedSigma` and its source as the
 * Verdict says. */
Verdict
JudgePose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
          const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points,
          const std::vector<Vector2> & residuals, const std::vector<Track> & tracks, double gate, double expectedSigma,
          const std::string & expectedSigmaSource, const VerdictOptions & options);

} // namespace cfr

#endif
