/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrErrorModel_h
#define cfrErrorModel_h

#include "cfrPoseRefinement.h"
#include "cfrTracks.h"

#include <string>

namespace cfr
{
/** \class NoiseEstimate
 * \brief The random centroid noise, measured apart from any pose: how much each fiducial's
 * track wobbles from slice to slice.
 *
 * Along a track (cfrTracks.h) the in-plane positions of evenly spaced slices are differenced
 * three times (neighbouring second differences, differenced once more so that a helix's own
 * bend cancels): for white noise of σ per axis each difference has variance 20 σ² per axis.
 * Differences more than five times the median's scale off are left out (a stray linked in).
 * Overlapping differences are correlated: the effective number of independent squares is
 * 400 / 924 of their count (Var(x²) = 2v², lags 1–3 of (1, −3, 3, −1) correlate by 15, 6, 1).
 * \ingroup CurveFiducialRegistration
 */
struct NoiseEstimate
{
  bool   estimated = false; ///< false: no track of 4 evenly spaced slices
  double sigma = 0.0;       ///< mm per in-plane axis
  int    differences = 0;   ///< third differences used
  int    tracks = 0;        ///< tracks that gave any
  double dof = 0.0;         ///< effective degrees of freedom of σ² (2 axes × 400/924 × differences)
};

/** The centroid noise from the tracks of `slices` (see NoiseEstimate). */
NoiseEstimate
EstimateTrackNoise(const std::vector<SliceObservation> & slices, const std::vector<Track> & tracks);

/** \class ModelError
 * \brief The residual split into random noise and the model's systematic error, and what each
 * does to the pose.
 *
 * The fit assumes an exact frame, white noise and a perfect scanner. Per fiducial f the
 * residuals are fitted by a mean offset a_f and a linear trend g_f along the fiducial (per mm of
 * its length ℓ, |dx/ds| (s − s̄_f), so that a line's and a helix's trends share a unit): a built
 * frame whose fiducial is displaced or tilted from its drawing,
 * or a scanner that distorts, shows as such structure. Each is taken as a random effect,
 * a_f ~ N(0, τ_a² I), g_f ~ N(0, τ_g² I), of the size the residuals show beyond noise
 * (E|â_f|² = 2τ_a² + 2σ²/n_f, E|ĝ_f|² = 2τ_g² + 2σ²/S_f; scaled by 4F / (4F − 6) as the pose
 * absorbs six of the 4F structured directions). Each fiducial's offset and trend beyond noise,
 * α_f â_f and β_f ĝ_f (the same scaling), is propagated to the pose in the direction it shows,
 * its sign random: Σ_model = Σ_f (A Z_f α_f â_f)(A Z_f α_f â_f)ᵀ + (A Z'_f β_f ĝ_f)(…)ᵀ,
 * A = (JᵀJ)⁻¹Jᵀ, Z_f the rows of f's points, Z'_f the same weighted by ℓ − ℓ̄_f. The random part is the
 * larger of the tracks' noise and the residual the offsets and trends leave (randomSigma).
 *
 * The residual test: Σ |r|² / (σ² + τ²) against the χ² quantile with 2N − 6 degrees of
 * freedom, σ the noise and τ the pattern's tolerance per point's fiducial: a frame and scanner
 * within the pattern's stated tolerance pass it.
 * \ingroup CurveFiducialRegistration
 */
struct ModelError
{
  bool          estimated = false;
  NoiseEstimate tracks;              ///< the noise from the tracks
  double        noiseSigma = 0.0;    ///< mm per axis: the tracks' estimate, else the fit's
  std::string   noiseSource;         ///< "tracks" or "fit"
  double        residualRms = 0.0;   ///< mm per axis over the points used
  double        offsetSigma = 0.0;   ///< τ_a, mm per axis
  double        trendSigma = 0.0;    ///< τ_g, mm per axis per mm along the fiducial
  double        systematicRms = 0.0; ///< mm per axis: the residual's part the offsets and trends explain
  int           fiducials = 0;       ///< fiducials with ≥ 3 points (the offsets and trends fitted)
  /** Per fiducial: its residuals' mean offset (mm, in-plane) beyond noise, scaled up by what the
   * pose absorbs; propagated in the direction it shows, not as an offset of that size in both
   * axes (a detector's offset across each tube moves the pose less than one along it would). */
  std::vector<Vector2> fiducialOffsets;
  std::vector<Vector2> fiducialTrends; ///< per fiducial: the same for its trend (mm per mm along the fiducial)
  /** mm per axis: the residual left by the offsets and trends, over its degrees of freedom
   * (2N − 6 − 4F): random error the tracks cannot see (it varies smoothly from slice to slice,
   * as a partial-volume bias does, and the third differences filter it out). */
  double unstructuredSigma = 0.0;
  /** mm per axis: the random part the predictions use, the larger of noiseSigma and
   * unstructuredSigma (a noise estimate that misses part of the random error must not shrink
   * the error bar). */
  double randomSigma = 0.0;

  /** The residual against noise alone (an F test of the fit's variance against the tracks'):
   * false when the model's error shows beyond the noise. */
  bool noiseExplainsResidual = true;

  double toleranceRms = 0.0;       ///< mm: the pattern's tolerance over the points used
  double toleranceChiSquare = 0.0; ///< Σ |r|² / (σ² + τ²)
  int    toleranceDof = 0;
  double toleranceBound = 0.0;
  bool   withinTolerance = true; ///< the residual is noise plus the pattern's tolerance

  bool                hasCovariance = false;
  Matrix6             noiseCovariance = Matrix6::Zero(); ///< randomSigma² (JᵀJ)⁻¹
  Matrix6             modelCovariance = Matrix6::Zero(); ///< Σ_model
  std::vector<double> noiseTRE;                          ///< per target (mm)
  std::vector<double> modelTRE;                          ///< per target (mm)
  std::vector<double> predictedTRE;                      ///< per target: both together (mm)
};

/** \class ModelTerms
 * \brief The random effects' sizes ModelError estimates, to propagate to other fits (cfrSplitTest.h).
 * \ingroup CurveFiducialRegistration
 */
struct ModelTerms
{
  double               noiseSigma = 0.0;
  double               offsetSigma = 0.0;
  double               trendSigma = 0.0;
  std::vector<double>  centre;  ///< per fiducial: s̄_f over all points used (NaN: none)
  std::vector<double>  speed;   ///< per fiducial: |dx/ds| at s̄_f, the trend's mm of curve per unit of s
  std::vector<Vector2> offsets; ///< per fiducial: ModelError::fiducialOffsets
  std::vector<Vector2> trends;  ///< per fiducial: ModelError::fiducialTrends
};

/** The noise, model error and their predicted TRE at `targets` (device frame) of the pose
 * `deviceFromImage` fitted to `points` with `residuals` (as RefinementResult gives them);
 * `noise` from EstimateTrackNoise; `fitSigma` the fit's own σ (used when the tracks give none);
 * `falseRejection` the residual tests' size (VerdictOptions::residualFalseRejection). */
ModelError
EstimateModelError(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                   const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points,
                   const std::vector<Vector2> & residuals, const NoiseEstimate & noise, double fitSigma,
                   const std::vector<Vector3> & targets, double falseRejection);

/** The terms of `model` for `points` (their fiducials' centres s̄_f). */
ModelTerms
TermsOf(const ModelError & model, const FiducialPattern & pattern, const std::vector<LabelledPoint> & points);

/** The stacked in-plane Jacobian (2N × 6) of `points` at `deviceFromImage`; false if a point
 * has no crossing there. */
bool
StackedJacobian(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points, MatrixX & J);

/** The pose's response to each fiducial's offset and trend (`terms.offsets`, `terms.trends`), so
 * that the model's covariance is M Mᵀ: for fiducial f, column 2f the offset, 2f + 1 the trend;
 * `A` = (JᵀJ)⁻¹Jᵀ of `points` (whose s are their crossing parameters). Zero without them. */
MatrixX
ModelResponse(const MatrixX & A, const std::vector<LabelledPoint> & points, const ModelTerms & terms,
              std::size_t fiducials);

} // namespace cfr

#endif
