/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialCandidateDetector_hxx
#define itkFiducialCandidateDetector_hxx

#include "itkFiducialCandidateDetector.h"

#include "itkFiducialBlobFinding.h"
#include "itkFiducialBlobMeasures.h"
#include "itkFiducialDetectionLimits.h"
#include "itkFiducialSignalField.h"
#include "itkFiducialSliceWorkspace.h"
#include "itkFiducialTopHat.h"
#include "itkSlicePlane.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

namespace itk
{
template <typename TInputImage>
auto
FiducialCandidateDetector<TInputImage>::LoadSlice(const InputPixelType * pixels, const Limits & limits,
                                                  Workspace & ws) const -> const WorkPixelType *
{
  const std::size_t width = this->GetInput()->GetBufferedRegion().GetSize()[0];
  const auto *      base = pixels + limits.y0 * width + limits.x0;
  if constexpr (std::is_same<typename InputImageType::PixelType, WorkPixelType>::value)
  {
    if (limits.nx == width)
    {
      return base; // whole rows: the slice's own pixels
    }
  }
  ws.slice.resize(limits.nx * limits.ny);
  for (std::size_t y = 0; y < limits.ny; ++y)
  {
    std::transform(base + y * width, base + y * width + limits.nx, ws.slice.begin() + y * limits.nx, [](auto v) {
      return static_cast<WorkPixelType>(v);
    });
  }
  return ws.slice.data();
}

template <typename TInputImage>
FiducialCandidateSlice
FiducialCandidateDetector<TInputImage>::DetectSlice(IndexValueType k, const InputPixelType * pixels,
                                                    const Limits & limits, Workspace & ws) const
{
  using namespace CurveFiducialDetail;
  const InputImageType * image = this->GetInput();
  const std::size_t      nx = limits.nx, ny = limits.ny;
  FiducialCandidateSlice out;
  out.sliceIndex = static_cast<int>(k);
  out.plane = SlicePlane(image, k);
  if (k < limits.kFirst || k > limits.kLast)
  {
    out.fieldMin = cfr::Vector2(1, 1);
    out.fieldMax = cfr::Vector2(0, 0); // the region of interest does not reach this slice: nothing could show
    return out;
  }
  const WorkPixelType * slice = this->LoadSlice(pixels, limits, ws);
  this->RecordField(slice, limits, out);

  // 1. White top-hat by a square a tube's section cannot hold.
  const float topMax = WhiteTopHat(slice, nx, ny, limits.wx, limits.wy, limits.wd, ws.topHat, ws.top);
  if (!(topMax > 0))
  {
    return out;
  }
  // 2. Thresholds from the top-hat's own noise; blobs above them.
  const bool   wholeNumbers = std::is_integral<typename InputImageType::PixelType>::value;
  const auto   noise = EstimateNoise(slice, nx * ny, topMax, wholeNumbers, ws);
  const double low = std::max(noise.first + 4 * noise.second, 0.02 * topMax);
  const double seed = std::max(noise.first + 8 * noise.second, 0.05 * topMax);
  const int    blobs = FindBlobs(nx, ny, low, seed, ws);
  if (blobs == 0)
  {
    return out;
  }
  // 3.–4. Size and shape limits, sub-voxel centroids; then the faint ones dropped.
  std::vector<double> peaks;
  this->MeasureBlobs(k, slice, blobs, noise.first, limits, ws, out, peaks);
  DropFaintCandidates(out.candidates, peaks);
  return out;
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::MeasureBlobs(IndexValueType k, const WorkPixelType * slice, int blobs,
                                                     double noiseMedian, const Limits & limits, Workspace & ws,
                                                     FiducialCandidateSlice & out, std::vector<double> & peaks) const
{
  using namespace CurveFiducialDetail;
  std::vector<BlobMoments> m = BlobExtents(slice, ws.top, ws.blobs, blobs, limits.nx);
  for (int b = 1; b <= blobs; ++b)
  {
    BlobMoments & a = m[b];
    if (CutByBorder(a, limits.nx, limits.ny))
    {
      continue;
    }
    AccumulateTubeFractions(
      slice, ws.topHat.opening, noiseMedian, ws.blobs, b, limits.nx, limits.ny, limits.sx, limits.sy, a);
    FiducialCandidate c;
    double            cx = 0, cy = 0;
    if (!MeasureShape(a, limits, c, cx, cy))
    {
      continue;
    }
    c.position = this->PhysicalPosition(k, cx, cy, limits);
    if (this->InsideRegionAndMask(c.position))
    {
      out.candidates.push_back(c);
      peaks.push_back(a.peak);
    }
  }
}

template <typename TInputImage>
cfr::Vector3
FiducialCandidateDetector<TInputImage>::PhysicalPosition(IndexValueType k, double cx, double cy,
                                                         const Limits & limits) const
{
  const InputImageType *     image = this->GetInput();
  const auto                 region = image->GetBufferedRegion();
  ContinuousIndex<double, 3> ci;
  ci[0] = region.GetIndex()[0] + double(limits.x0) + cx / limits.sx;
  ci[1] = region.GetIndex()[1] + double(limits.y0) + cy / limits.sy;
  ci[2] = k;
  typename InputImageType::PointType p;
  image->TransformContinuousIndexToPhysicalPoint(ci, p);
  return cfr::Vector3(p[0], p[1], p[2]);
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::RecordField(const WorkPixelType * slice, const Limits & limits,
                                                    FiducialCandidateSlice & out) const
{
  // Where a crossing could show: the signal, a tube's radius in from the border, inside the region.
  const auto         region = this->GetInput()->GetBufferedRegion();
  const cfr::Vector2 first((region.GetIndex()[0] + double(limits.x0)) * limits.sx,
                           (region.GetIndex()[1] + double(limits.y0)) * limits.sy);
  CurveFiducialDetail::SignalField(
    slice, limits.nx, limits.ny, limits.sx, limits.sy, first, 0.5 * limits.d + limits.s, out.fieldMin, out.fieldMax);
  if (this->GetUseRegionOfInterest())
  {
    cfr::Vector2 lo, hi;
    CurveFiducialDetail::BoxShadow(this->GetRegionOfInterest(), out.plane, lo, hi);
    out.fieldMin = out.fieldMin.cwiseMax(lo);
    out.fieldMax = out.fieldMax.cwiseMin(hi);
  }
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::BeginSlices()
{
  const InputImageType * image = this->GetInput();
  if (!image)
  {
    itkExceptionMacro("no input image: SetInput (the grid, at least) before BeginSlices");
  }
  if (!(this->GetTubeDiameter() > 0))
  {
    itkExceptionMacro("the tube diameter is not set: call SetTubeDiameter (mm) or SetPattern");
  }
  const auto   region = image->GetBufferedRegion();
  const auto   spacing = image->GetSpacing();
  const double thickness = this->EffectiveSliceThickness();
  m_Session = std::make_unique<Session>();
  m_Session->limits = CurveFiducialDetail::MakeDetectionLimits(
    spacing[0], spacing[1], this->GetTubeDiameter(), thickness, this->GetMaximumTilt());
  CurveFiducialDetail::ChooseSearchedPart(image,
                                          this->GetUseRegionOfInterest() ? &this->GetRegionOfInterest() : nullptr,
                                          this->GetTubeDiameter(),
                                          this->GetMaximumTilt(),
                                          thickness,
                                          m_Session->limits);
  m_Session->kStart = region.GetIndex()[2];
  m_Session->slices.resize(region.GetSize()[2]);
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::AddSlice(IndexValueType k, const InputPixelType * pixels)
{
  Session * session = m_Session.get();
  if (!session || k < session->kStart || k >= session->kStart + IndexValueType(session->slices.size()))
  {
    itkExceptionMacro("AddSlice(" << k << "): call BeginSlices first, with k a slice index of the input's region");
  }
  session->pool.With(
    [&](Workspace & ws) { session->slices[k - session->kStart] = this->DetectSlice(k, pixels, session->limits, ws); });
}

template <typename TInputImage>
FiducialCandidateSet::Pointer
FiducialCandidateDetector<TInputImage>::EndSlices()
{
  if (!m_Session)
  {
    itkExceptionMacro("EndSlices without BeginSlices");
  }
  auto set = FiducialCandidateSet::New();
  set->SetSlices(std::move(m_Session->slices));
  m_Session.reset();
  return set;
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "SlicesOpen: " << (m_Session ? "yes (BeginSlices called)" : "no") << std::endl;
}

} // namespace itk

#endif
