/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCrossingBiasCorrection_h
#define itkCrossingBiasCorrection_h

#include "cfrCrossingBias.h"
#include "itkExpectedCentroidNoise.h"
#include "itkFiducialBlobMeasures.h"
#include "itkFiducialCandidateSet.h"

#include <algorithm>
#include <vector>

namespace itk
{
/** The crossing bias (cfr::PredictCrossingBias) of the candidates a pose result labels, for
 * `image`'s slices: their thickness `sliceThickness` if positive, else the image's
 * (SliceThicknessOf); two cross-sections are crowded when their rims, grown by the detector
 * (CurveFiducialDetail::BlobGrowth pixels) on both sides, meet.
 * \ingroup CurveFiducialRegistration */
template <typename TImage>
cfr::CrossingBiasCorrection
PredictCandidateCrossingBias(const TImage * image, double sliceThickness, const cfr::FiducialPattern & pattern,
                             const FiducialCandidateSet & candidates, const cfr::PoseResult & result)
{
  const double thickness = SliceThicknessOf(image, sliceThickness);
  const double pixel = std::max(image->GetSpacing()[0], image->GetSpacing()[1]);
  return cfr::PredictCrossingBias(pattern,
                                  candidates.ToObservations(),
                                  result,
                                  cfr::BoxProfileVariance(thickness),
                                  2.0 * CurveFiducialDetail::BlobGrowth * pixel);
}

/** The candidates with each one's offset subtracted and the crowded ones left out (a merged
 * blob's centroid is no crossing's); slices, planes and fields as they are.
 * \ingroup CurveFiducialRegistration */
inline FiducialCandidateSet::Pointer
ApplyCrossingBiasCorrection(const FiducialCandidateSet & candidates, const cfr::CrossingBiasCorrection & bias)
{
  FiducialCandidateSet::SliceContainer slices = candidates.GetSlices();
  for (std::size_t k = 0; k < slices.size() && k < bias.offsets.size(); ++k)
  {
    std::vector<FiducialCandidate> kept;
    for (std::size_t i = 0; i < slices[k].candidates.size(); ++i)
    {
      if (i < bias.crowded[k].size() && bias.crowded[k][i])
      {
        continue;
      }
      kept.push_back(slices[k].candidates[i]);
      if (i < bias.offsets[k].size())
      {
        kept.back().position -= bias.offsets[k][i];
      }
    }
    slices[k].candidates.swap(kept);
  }
  FiducialCandidateSet::Pointer out = FiducialCandidateSet::New();
  out->SetSlices(std::move(slices));
  return out;
}
} // namespace itk

#endif
