/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialSliceWorkspace_h
#define itkFiducialSliceWorkspace_h

#include "cfrRankSelection.h"
#include "itkFiducialCandidateSet.h"
#include "itkFiducialDetectionLimits.h"
#include "itkFiducialSparseLabels.h"
#include "itkFiducialTopHat.h"

#include <memory>
#include <mutex>
#include <vector>

namespace itk
{
namespace CurveFiducialDetail
{
/** Everything a slice's detection writes, kept by one thread from slice to slice; TPixel is
 * the type the slice is searched in. */
template <typename TPixel>
struct SliceWorkspace
{
  WorkBuffer<TPixel>       slice; // the slice converted, or a rectangle of it copied
  TopHatBuffers<TPixel>    topHat;
  WorkBuffer<float>        top, values;
  std::vector<float>       peak;
  cfr::RankSelector        ranks;
  WorkBuffer<std::size_t>  above;
  std::vector<std::size_t> seeds;
  SparseLabels             components, blobs;
};

/** Workspaces lent to whichever thread asks, one per thread running at a time. */
template <typename T>
class WorkspacePool
{
public:
  /** f(workspace) with a workspace no other call holds meanwhile. */
  template <typename TFunction>
  void
  With(TFunction && f)
  {
    std::unique_ptr<T> w;
    {
      std::lock_guard<std::mutex> lock(m_Mutex);
      if (!m_Free.empty())
      {
        w = std::move(m_Free.back());
        m_Free.pop_back();
      }
    }
    if (!w)
    {
      w = std::make_unique<T>();
    }
    f(*w);
    std::lock_guard<std::mutex> lock(m_Mutex);
    m_Free.push_back(std::move(w));
  }

private:
  std::mutex                      m_Mutex;
  std::vector<std::unique_ptr<T>> m_Free;
};

/** What slice-by-slice detection keeps between BeginSlices and EndSlices. */
template <typename TPixel>
struct SliceSession
{
  DetectionLimits                       limits;
  WorkspacePool<SliceWorkspace<TPixel>> pool;
  IndexValueType                        kStart = 0;
  std::vector<FiducialCandidateSlice>   slices;
};
} // namespace CurveFiducialDetail
} // namespace itk

#endif
