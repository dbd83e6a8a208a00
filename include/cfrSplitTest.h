/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrSplitTest_h
#define cfrSplitTest_h

#include "cfrErrorModel.h"

#include <string>

namespace cfr
{
/** \class SplitHalves
 * \brief Two poses fitted to two halves of the slices used, and their difference against the
 * errors predicted for it.
 * \ingroup CurveFiducialRegistration
 */
struct SplitHalves
{
  std::string name;             ///< "odd-even" or "lower-upper"
  bool        computed = false; ///< both halves fix a pose
  int         points[2] = { 0, 0 };
  double      ratio = 0.0;         ///< √(χ²/6) of the difference against noise and model error
  double      whiteRatio = 0.0;    ///< the same against the fit's σ as white noise alone
  double      boxDifference = 0.0; ///< mm: the largest distance between the two poses at the frame's box corners
};

/** \class SplitTest
 * \brief Does the pose hold when the image is split? Poses fitted to the odd and even slices
 * used, and to the lower and upper halves of them by height, each pair's difference
 * δ = (θ, t) against its predicted covariance C: √(δᵀ C⁻¹ δ / 6), about 1 when the errors
 * are as predicted. C is the noise's σ²(I₁⁻¹ + I₂⁻¹) plus the model error's
 * (M₁ − M₂)(M₁ − M₂)ᵀ (ModelResponse, cfrErrorModel.h): a fiducial's offset moves both halves
 * alike, its tilt moves them apart. The rule: a warning when any ratio exceeds Limit (2: a
 * χ²₆/6 above 4 happens by chance once in 2,000).
 * \ingroup CurveFiducialRegistration
 */
struct SplitTest
{
  static constexpr double Limit = 2.0;

  bool                     computed = false; ///< at least one split fixed both poses
  std::vector<SplitHalves> splits;
  double                   maxRatio = 0.0;
  double                   maxWhiteRatio = 0.0;
  double                   maxBoxDifference = 0.0; ///< mm
  bool                     warning = false;
  std::string              message;
};

/** The split test of the pose `deviceFromImage` fitted to `points`, with the noise and model
 * error `terms` and the fit's own σ `fitSigma` (for the white-noise ratio). */
SplitTest
RunSplitTest(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
             const RigidTransform & deviceFromImage, const std::vector<LabelledPoint> & points,
             const ModelTerms & terms, double fitSigma);

/** The eight corners of the pattern's bounding box in the device frame (its fiducials sampled). */
std::vector<Vector3>
PatternBoxCorners(const FiducialPattern & pattern);

} // namespace cfr

#endif
