/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrPoseSolver_h
#define cfrPoseSolver_h

#include "cfrScaleCheck.h"
#include "cfrSplitTest.h"
#include "cfrVerdict.h"

#include <string>

namespace cfr
{
/** The algorithms behind SolvePose (one entry point, as OpenCV's solvePnP).
 *
 * - Robust (default): needs no labels and no start; finds the correspondence, rejects stray
 *   points, uses every slice jointly (maximum likelihood in the image planes) and reports the
 *   pose covariance and predicted TRE. See cfrRobustSolver.h.
 * - PaperDistance: the seed paper's algorithm 1. Per slice, solves the n(n−1)/2 distance
 *   equations ‖x_i(s_i) − x_j(s_j)‖² = d_ij² by J ṡ = w (eq. 1–3), then Horn over all points.
 *   Needs labels and ≥ 3 labelled points in every slice used. Limits: local (its start is the
 *   option `start`); for slices perpendicular to the axis J loses rank at the solution, so it
 *   converges only linearly and stops near 1e−8 mm.
 * - PaperJoint: the seed paper's algorithm 2. Drives δ_i = x_i(s_i) − (R y_i + b) to zero by
 *   M r = −α δ (eq. 4–5), with R updated by the exponential map so it stays a rotation.
 *   Needs labels; local: from R = I it fails for rolls near 180° (use start MidLengthHorn).
 */
enum class Algorithm
{
  Robust,
  PaperDistance,
  PaperJoint
};

/** Where the paper's iterations start. */
enum class StartingPoint
{
  MidLength,     ///< every s at mid-range, R = I, b = centroid difference (the naive start)
  MidLengthHorn, ///< every s at mid-range, R, b by Horn from those points
  Given,         ///< SolverOptions::initialDeviceFromImage, s from its crossings
  Robust         ///< the robust solver's guess-free start (then labels are not needed)
};

enum class PoseStatus
{
  Converged,       ///< a unique pose that fits the data and passes the verdict (Verdict)
  NotConverged,    ///< the iteration limit was reached before the stopping rule
  Ambiguous,       ///< two or more poses explain the data about equally well (see alternatives)
  UnderDetermined, ///< the data cannot fix a pose (too few points, degenerate slices)
  Failed,          ///< the algorithm found no pose (the paper's iterations left the fiducials)
  NoFrame,         ///< no frame found: no placement of the pattern explains the data better than chance
  PatternMismatch, ///< the pattern does not fit: a placement explains part of the data, not as the frame would
  BudgetSpent      ///< the search budget or time limit ran out before the search could end
};

const char *
ToString(PoseStatus status);
const char *
ToString(Algorithm algorithm);
/** "robust", "paper1"/"distance", "paper2"/"joint"; throws std::invalid_argument otherwise. */
Algorithm
AlgorithmFromString(const std::string & name);

/** \class SearchLimits
 * \brief How long the robust search may run; PoseStatus::BudgetSpent when either runs out.
 * \ingroup CurveFiducialRegistration
 */
struct SearchLimits
{
  /** Correspondence hypotheses the search may evaluate (a triangle of points solved against a
   * triple of fiducials): deterministic, the same data end the same way on any machine. ≤ 0: no limit. */
  long long maxHypotheses = 200000;
  /** Wall-clock seconds (≤ 0: no limit): a guard for the procedure room, not deterministic. */
  double timeLimit = 0.0;
};

/** \class CalibrationUncertainty
 * \brief The scanner's calibration, as relative standard deviations: with either > 0 the
 * predicted TRE includes what it adds (CalibrationTargetError, cfrScaleCheck.h).
 * \ingroup CurveFiducialRegistration
 */
struct CalibrationUncertainty
{
  double inPlaneScale = 0.0;      ///< of the pixel spacing (e.g. 0.003 for 0.3%)
  double throughPlaneScale = 0.0; ///< of the slice spacing and positions
};

/** \class SolverOptions
 * \brief The choices of SolvePose. The defaults serve the robust solver.
 * \ingroup CurveFiducialRegistration
 */
struct SolverOptions
{
  Algorithm algorithm = Algorithm::Robust;

  // The paper's iterations (PaperDistance, PaperJoint).
  StartingPoint  start = StartingPoint::MidLength;
  RigidTransform initialDeviceFromImage; ///< with StartingPoint::Given
  int            maxIterations = 500;
  double         timeStep = 1.0;        ///< Δt of eq. 3 and the updates of algorithm 2
  double         gain = 1.0;            ///< α: the error decays as exp(−α t); α Δt = 1 is Gauss–Newton
  double         stepTolerance = 1e-13; ///< stop when the relative step falls below this
  /** mm: the paper's algorithms report Converged only if every used point lies at most this
   * far (in its plane) from its fiducial's crossing at the found pose; 0 means a third of the
   * pattern's tube diameter (a wrong local solution misses by more, centroid noise of up to
   * a quarter millimetre by less). */
  double residualTolerance = 0.0;

  // The robust solver.
  double noiseSigma = 0.0; ///< centroid noise (mm, per in-plane axis); 0 estimates it
  /** The centroid noise the image allows (mm per in-plane axis), from its pixel size and slice
   * thickness (the ITK layer fills it): what the verdict's residual test allows when noiseSigma
   * is not given. 0: unknown (the test then allows a quarter of the tube diameter). */
  double expectedNoiseSigma = 0.0;
  bool   robustLoss = true; ///< Huber-like down-weighting of outliers in the refinement
  double outlierDistance =
    0.0; ///< mm; a point farther than this from every crossing is stray (0: from the tube diameter)

  SearchLimits           limits;                 ///< the search's budget and time limit
  VerdictOptions         verdict;                ///< the thresholds of the absolute verdict (cfrVerdict.h)
  double                 scaleTolerance = 0.005; ///< the scale check warns beyond 3σ and this relative departure
  CalibrationUncertainty calibration;            ///< folded into the predicted TRE when given

  /** Points in the device frame (mm) at which to predict the target registration error. */
  std::vector<Vector3> targets;
};

/** \class SliceResult
 * \brief What became of one slice.
 * \ingroup CurveFiducialRegistration
 */
struct SliceResult
{
  int                 index = 0;
  int                 pointsFound = 0;
  int                 pointsUsed = 0;
  std::vector<int>    labels;    ///< per observed point: its fiducial, or -1 if rejected
  std::vector<double> residuals; ///< per observed point: in-plane distance to its crossing (mm), NaN if rejected
  double              rmsResidual = 0.0;
  bool                used = false;
  std::string         status; ///< "used", or why the slice was dropped
};

/** \class AlternativePose
 * \brief Another pose that explains the data about as well as the chosen one (Ambiguous).
 * \ingroup CurveFiducialRegistration
 */
struct AlternativePose
{
  RigidTransform      deviceFromImage;
  int                 pointsUsed = 0;
  double              rmsResidual = 0.0; ///< mm
  double              sumSquares = 0.0;  ///< mm²
  std::vector<double> predictedTRE;      ///< per SolverOptions::targets (empty without a covariance)
  bool                hasCovariance = false;
  Matrix6             covariance = Matrix6::Zero(); ///< as PoseResult::covariance
  Verdict             verdict;                      ///< its own absolute judgement, as PoseResult::verdict
};

/** What ended the robust search. */
enum class SearchEnd
{
  NotRun,           ///< no search: the data were refused first (under 4 points, 3 fiducials), or another algorithm
  Finished,         ///< the search ran to its own end
  HypothesisBudget, ///< SearchLimits::maxHypotheses ran out
  TimeLimit         ///< SearchLimits::timeLimit ran out
};

/** "not-run", "finished", "hypothesis-budget", "time-limit". */
const char *
ToString(SearchEnd end);

/** \class SearchSummary
 * \brief What the robust search did.
 * \ingroup CurveFiducialRegistration
 */
struct SearchSummary
{
  long long   hypotheses = 0; ///< correspondence hypotheses evaluated
  long long   budget = 0;     ///< SearchLimits::maxHypotheses
  double      seconds = 0.0;
  bool        budgetSpent = false;     ///< end is HypothesisBudget or TimeLimit
  SearchEnd   end = SearchEnd::NotRun; ///< what ended the search
  std::string spent;                   ///< what ran out: "the budget of N hypotheses", "the time limit of T s"
  int         tracks = 0;              ///< tracks linked across the slices (cfrTracks.h)
  int         seeds = 0;               ///< slices searched on their own
  bool        acrossSlices = false;    ///< triangles across slices were searched
};

/** \class PoseResult
 * \brief A pose and everything said about it.
 * \ingroup CurveFiducialRegistration
 */
struct PoseResult
{
  PoseStatus     status = PoseStatus::Failed;
  std::string    message;
  Algorithm      algorithm = Algorithm::Robust;
  int            iterations = 0;
  RigidTransform deviceFromImage; ///< x_device = R y_image + b

  std::vector<SliceResult> slices;
  double                   rmsResidual = 0.0; ///< over the points used, mm

  /** Covariance of the pose as a perturbation of deviceFromImage:
   * x ↦ exp(matr(θ)) (R y + b) + t, parameters (θ [rad], t [mm]). */
  bool    hasCovariance = false;
  Matrix6 covariance = Matrix6::Zero();
  double  noiseSigma = 0.0; ///< the σ used for the covariance (given or estimated), mm

  /** Per SolverOptions::targets: the RMS error expected there (mm). */
  std::vector<double> predictedTRE;

  /** With Ambiguous: the other poses that fit about as well, and their fits (same order). */
  std::vector<RigidTransform>  alternatives;
  std::vector<AlternativePose> alternativeFits;

  Verdict       verdict;    ///< the robust solver's absolute judgement of the pose (cfrVerdict.h)
  ScaleCheck    scale;      ///< the image's scale against the frame (cfrScaleCheck.h)
  ModelError    errorModel; ///< the residual's noise and systematic parts (cfrErrorModel.h)
  SplitTest     split;      ///< poses from halves of the slices against their predicted errors (cfrSplitTest.h)
  SearchSummary search;

  bool
  Succeeded() const
  {
    return status == PoseStatus::Converged;
  }
};

/** Recover deviceFromImage from observed fiducial cross-sections. */
PoseResult
SolvePose(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
          const SolverOptions & options = {});

/** Fill per-point residuals, per-slice figures and the RMS of `result` for the labels it
 * holds (result.slices[k].labels): the in-plane distance from each used point to the nearest
 * crossing of its fiducial, continued up to two tube diameters past the fiducial's ends as the
 * robust solver's model is (PredictCrossings, cfrCrossingModel.h); NaN when there is none. Shared by every
 * algorithm so their figures mean the same. */
void
ComputeResiduals(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices, PoseResult & result);

} // namespace cfr

#endif
