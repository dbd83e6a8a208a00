/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialCandidateDetector_hxx
#define itkFiducialCandidateDetector_hxx

#include "itkFiducialCandidateDetector.h"

#include "cfrRankSelection.h"
#include "itkExpectedCentroidNoise.h"
#include "itkFiducialTopHat.h"
#include "itkSlicePlane.h"
#include "itkMetaDataObject.h"
#include "itkMultiThreaderBase.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <mutex>

namespace itk
{
namespace CurveFiducialDetail
{
/** Per image: the top-hat's windows (odd pixel counts), the size and shape limits of a tube's
 * cross-section (see the class documentation), and the part of the image searched. */
struct DetectionLimits
{
  double sx = 0, sy = 0, s = 0, d = 0; // pixel spacing, the larger one, the tube diameter (mm)
  int    wx = 1, wy = 1, wd = 1;       // the square along rows, across rows, along the diagonals
  double minArea = 0, maxArea = 0, minWidth = 0, maxWidth = 0, minRoundness = 0;
  // The rectangle of each slice searched (offsets from the buffered region's corner, size) and
  // the slices searched (image indices): all of them, or what a region of interest reaches.
  std::size_t    x0 = 0, y0 = 0, nx = 0, ny = 0;
  IndexValueType kFirst = 0, kLast = -1;
};

inline DetectionLimits
MakeDetectionLimits(double sx, double sy, double d, double thickness, double maximumTiltDegrees)
{
  DetectionLimits l;
  l.sx = sx;
  l.sy = sy;
  l.s = std::max(sx, sy);
  l.d = d;
  const double W = 1.75 * d + l.s; // a side no tube section can hold
  l.wx = 2 * int(std::ceil(0.5 * W / sx)) + 1;
  l.wy = 2 * int(std::ceil(0.5 * W / sy)) + 1;
  l.wd = 2 * int(std::ceil(0.5 * W / (std::sqrt(sx * sx + sy * sy)))) + 1;
  const double area0 = 0.25 * M_PI * d * d;
  const double tilt = maximumTiltDegrees * M_PI / 180.0;
  l.maxArea = 1.5 * (area0 / std::cos(tilt) + d * thickness * std::tan(tilt)) + M_PI * d * l.s;
  l.minArea = 0.25 * area0;
  l.minWidth = 0.4 * d;
  l.maxWidth = 1.75 * d + 2 * l.s;
  l.minRoundness = 1.0 / (1.0 / std::cos(tilt) + thickness * std::tan(tilt) / d + 1.0);
  return l;
}

/** 8-connected components of a set of pixels of an nx × ny slice, labelled 1..n in the order
 * of their first pixel. The label image is zero except at the pixels of the last labelling,
 * so a new one clears only those: no pass over the whole slice. */
class SparseLabels
{
public:
  /** Labels the `count` pixels (indices in raster order); returns the number of components. */
  int
  Label(const std::size_t * pixels, std::size_t count, std::size_t nx, std::size_t ny)
  {
    for (std::size_t p : m_Pixels)
    {
      m_Label[p] = 0;
    }
    m_Label.resize(nx * ny, 0);
    m_Pixels.assign(pixels, pixels + count);
    for (std::size_t p : m_Pixels)
    {
      m_Label[p] = -1; // to be labelled
    }
    int n = 0;
    for (std::size_t start : m_Pixels)
    {
      if (m_Label[start] != -1)
      {
        continue;
      }
      m_Label[start] = ++n;
      m_Stack.assign(1, start);
      while (!m_Stack.empty())
      {
        const std::size_t p = m_Stack.back();
        m_Stack.pop_back();
        const long x = long(p % nx), y = long(p / nx);
        for (long yy = std::max(0L, y - 1); yy <= std::min(long(ny) - 1, y + 1); ++yy)
        {
          for (long xx = std::max(0L, x - 1); xx <= std::min(long(nx) - 1, x + 1); ++xx)
          {
            const std::size_t q = std::size_t(yy) * nx + std::size_t(xx);
            if (m_Label[q] == -1)
            {
              m_Label[q] = n;
              m_Stack.push_back(q);
            }
          }
        }
      }
    }
    return n;
  }

  /** The label of pixel i (0: not in the set). */
  int
  operator[](std::size_t i) const
  {
    return m_Label[i];
  }

  /** The labelled pixels, in raster order. */
  const std::vector<std::size_t> &
  Pixels() const
  {
    return m_Pixels;
  }

private:
  WorkBuffer<int>          m_Label;
  std::vector<std::size_t> m_Pixels, m_Stack;
};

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

/** The top-hat's noise: median and 1.4826·MAD over the pixels not exactly zero (a masked-out
 * region does not count), exactly. The top-hat of whole numbers is whole numbers (differences
 * of pixel values): then counted, in one pass; else by radix selection. */
template <typename TPixel>
std::pair<double, double>
EstimateNoise(const TPixel * slice, std::size_t n, float topMax, bool wholeNumbers, SliceWorkspace<TPixel> & ws)
{
  const float * top = ws.top.data();
  if (wholeNumbers && topMax < 65536.0f)
  {
    return ws.ranks.WholeNumberMedianAndScale(
      top, n, std::uint32_t(topMax), [slice](std::size_t i) { return slice[i] != 0; });
  }
  ws.values.resize(n);
  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    ws.values[m] = top[i]; // kept only if the pixel is not zero: no branch
    m += slice[i] != 0;
  }
  return ws.ranks.MedianAndScale(ws.values.data(), m);
}

/** Components of the top-hat above `low` that peak above `seed`, each cut at half its own
 * peak, labelled in ws.blobs; returns their number. */
template <typename TPixel>
int
FindBlobs(std::size_t nx, std::size_t ny, double low, double seed, SliceWorkspace<TPixel> & ws)
{
  const auto &      top = ws.top;
  const std::size_t n = nx * ny;
  Reserve(ws.above, n);
  // Most of a slice is below `low`: blocks of pixels none of which is above a float at or
  // below `low` (a vectorised test) are skipped; the others are listed by the exact test.
  float lowFloat = float(low);
  if (double(lowFloat) > low)
  {
    lowFloat = std::nextafter(lowFloat, -std::numeric_limits<float>::infinity());
  }
  constexpr std::size_t block = 32;
  std::size_t           m = 0;
  for (std::size_t b = 0; b < n; b += block)
  {
    const std::size_t e = std::min(n, b + block);
    bool              any = false;
    for (std::size_t i = b; i < e; ++i)
    {
      any |= top[i] > lowFloat;
    }
    if (!any)
    {
      continue;
    }
    for (std::size_t i = b; i < e; ++i)
    {
      ws.above[m] = i; // kept only if above `low`: no branch
      m += top[i] > low;
    }
  }
  const int components = ws.components.Label(ws.above.data(), m, nx, ny);
  ws.peak.assign(std::size_t(components) + 1, 0.0f);
  for (std::size_t i : ws.components.Pixels())
  {
    ws.peak[ws.components[i]] = std::max(ws.peak[ws.components[i]], top[i]);
  }
  ws.seeds.clear();
  for (std::size_t i : ws.components.Pixels())
  {
    const float peak = ws.peak[ws.components[i]];
    if (peak > seed && top[i] >= 0.5f * peak)
    {
      ws.seeds.push_back(i);
    }
  }
  return ws.blobs.Label(ws.seeds.data(), ws.seeds.size(), nx, ny);
}

/** A blob's extent and intensities, then its partial-volume-weighted moments (mm). */
struct BlobMoments
{
  double w = 0, x = 0, y = 0, xx = 0, xy = 0, yy = 0, intensity = 0, peak = 0,
         plateau = -std::numeric_limits<double>::infinity();
  int pixels = 0;
  int x0 = std::numeric_limits<int>::max(), x1 = -1, y0 = std::numeric_limits<int>::max(), y1 = -1;
};

/** Faint blobs beside bright markers are partial-volume ends, noise or small vessels: a
 * marker's contrast is at least 30% of the brightest tube-shaped blob's in its slice. */
inline void
DropFaintCandidates(std::vector<FiducialCandidate> & candidates, const std::vector<double> & peaks)
{
  const double                   brightest = peaks.empty() ? 0.0 : *std::max_element(peaks.begin(), peaks.end());
  std::vector<FiducialCandidate> kept;
  for (std::size_t i = 0; i < candidates.size(); ++i)
  {
    if (peaks[i] >= 0.3 * brightest)
    {
      kept.push_back(candidates[i]);
    }
  }
  candidates.swap(kept);
}

/** The smallest value of a slice and, per row, whether any pixel is above it. Reductions of
 * one row at a time in the slice's type: they vectorise, where a search for each pixel
 * above the minimum would branch on every one. */
template <typename TPixel>
TPixel
SliceMinimum(const TPixel * slice, std::size_t n)
{
  TPixel lowest = slice[0];
  for (std::size_t i = 1; i < n; ++i)
  {
    lowest = slice[i] < lowest ? slice[i] : lowest;
  }
  return lowest;
}

/** Where in a slice (nx × ny pixels, pixel spacing sx, sy, its first pixel at plane coordinates
 * first) a crossing could be found, in plane coordinates: the pixels with signal (above the
 * slice's minimum: a masked or blank slice has none, and then the field is empty), less `margin`
 * at the border (a blob cut by it is dropped). The box of the pixels above the minimum is
 * found from each row's maximum; only the rows that have such a pixel are searched, from
 * each end, and only up to the columns already reached. */
template <typename TPixel>
void
SignalField(const TPixel * slice, std::size_t nx, std::size_t ny, double sx, double sy, const cfr::Vector2 & first,
            double margin, cfr::Vector2 & fieldMin, cfr::Vector2 & fieldMax)
{
  const TPixel lowest = SliceMinimum(slice, nx * ny);
  std::size_t  i0 = nx, i1 = 0, j0 = ny, j1 = 0;
  bool         found = false;
  for (std::size_t j = 0; j < ny; ++j)
  {
    const TPixel * row = slice + j * nx;
    TPixel         highest = row[0];
    for (std::size_t i = 1; i < nx; ++i)
    {
      highest = row[i] > highest ? row[i] : highest;
    }
    if (!(highest > lowest))
    {
      continue;
    }
    found = true;
    j0 = std::min(j0, j);
    j1 = j;
    for (std::size_t i = 0; i < i0; ++i) // the first such pixel left of those found so far
    {
      if (row[i] > lowest)
      {
        i0 = i;
        break;
      }
    }
    for (std::size_t i = nx; i-- > i1;) // the last one right of them
    {
      if (row[i] > lowest)
      {
        i1 = i;
        break;
      }
    }
  }
  if (!found)
  {
    fieldMin = cfr::Vector2(1, 1);
    fieldMax = cfr::Vector2(0, 0); // empty
    return;
  }
  fieldMin = first + cfr::Vector2(i0 * sx + margin, j0 * sy + margin);
  fieldMax = first + cfr::Vector2(i1 * sx - margin, j1 * sy - margin);
}
} // namespace CurveFiducialDetail

template <typename TInputImage>
FiducialCandidateDetector<TInputImage>::FiducialCandidateDetector()
{
  this->SetNumberOfRequiredInputs(1);
  this->AddOptionalInputName("MaskImage");
  this->SetNumberOfRequiredOutputs(1);
  this->SetNthOutput(0, this->MakeOutput(0));
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::SetInput(const InputImageType * image)
{
  this->SetNthInput(0, const_cast<InputImageType *>(image));
}

template <typename TInputImage>
auto
FiducialCandidateDetector<TInputImage>::GetInput() const -> const InputImageType *
{
  return itkDynamicCastInDebugMode<const InputImageType *>(this->GetPrimaryInput());
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::SetRegionOfInterest(const cfr::OrientedBox & box)
{
  m_Region = box;
  m_UseRegionOfInterest = true;
  this->Modified();
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::SetRegionOfInterest(const cfr::Vector3 & lowerCorner,
                                                            const cfr::Vector3 & upperCorner)
{
  this->SetRegionOfInterest(cfr::OrientedBox::FromCorners(lowerCorner, upperCorner));
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::ClearRegionOfInterest()
{
  m_UseRegionOfInterest = false;
  this->Modified();
}

template <typename TInputImage>
auto
FiducialCandidateDetector<TInputImage>::GetOutput() -> OutputType *
{
  return static_cast<OutputType *>(this->ProcessObject::GetOutput(0));
}

template <typename TInputImage>
auto
FiducialCandidateDetector<TInputImage>::GetOutput() const -> const OutputType *
{
  return static_cast<const OutputType *>(this->ProcessObject::GetOutput(0));
}

template <typename TInputImage>
DataObject::Pointer
FiducialCandidateDetector<TInputImage>::MakeOutput(DataObjectPointerArraySizeType)
{
  return FiducialCandidateSet::New().GetPointer();
}

template <typename TInputImage>
bool
FiducialCandidateDetector<TInputImage>::Keep(const cfr::Vector3 & position) const
{
  if (m_UseRegionOfInterest && !m_Region.Contains(position))
  {
    return false;
  }
  if (const MaskImageType * mask = this->GetMaskImage())
  {
    typename MaskImageType::PointType p;
    for (unsigned d = 0; d < 3; ++d)
    {
      p[d] = position[d];
    }
    typename MaskImageType::IndexType index;
    if (!mask->TransformPhysicalPointToIndex(p, index) || mask->GetPixel(index) == 0)
    {
      return false;
    }
  }
  return true;
}

template <typename TInputImage>
auto
FiducialCandidateDetector<TInputImage>::LoadSlice(const typename InputImageType::PixelType * pixels,
                                                  const Limits & limits, Workspace & ws) const -> const WorkPixelType *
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
FiducialCandidateDetector<TInputImage>::DetectSlice(IndexValueType k, const typename InputImageType::PixelType * pixels,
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
  const InputImageType *   image = this->GetInput();
  const auto               region = image->GetBufferedRegion();
  const std::size_t        nx = limits.nx, ny = limits.ny;
  const double             sx = limits.sx, sy = limits.sy;
  const auto &             top = ws.top;
  const WorkPixelType *    opening = ws.topHat.opening;
  const SparseLabels &     blobLabel = ws.blobs;
  std::vector<BlobMoments> m(std::size_t(blobs) + 1);
  for (std::size_t i : blobLabel.Pixels())
  {
    BlobMoments & a = m[blobLabel[i]];
    const int     x = int(i % nx), y = int(i / nx);
    a.x0 = std::min(a.x0, x);
    a.x1 = std::max(a.x1, x);
    a.y0 = std::min(a.y0, y);
    a.y1 = std::max(a.y1, y);
    a.intensity += slice[i];
    a.peak = std::max(a.peak, double(top[i]));
    a.plateau = std::max(a.plateau, double(slice[i]));
    ++a.pixels;
  }
  constexpr int grow = 2;
  for (int b = 1; b <= blobs; ++b)
  {
    BlobMoments & a = m[b];
    // The grown blob: pixels within `grow` of the blob, of the same low-threshold component
    // or below it, but of no other blob.
    // A blob cut by the slice's border has its centroid pulled inward: not a crossing. (At
    // the border of a region of interest's rectangle the margin puts it outside the region.)
    if (a.x0 - grow < 0 || a.y0 - grow < 0 || a.x1 + grow >= int(nx) || a.y1 + grow >= int(ny))
    {
      continue;
    }
    const int x0 = a.x0 - grow, x1 = a.x1 + grow;
    const int y0 = a.y0 - grow, y1 = a.y1 + grow;
    for (int y = y0; y <= y1; ++y)
    {
      for (int x = x0; x <= x1; ++x)
      {
        const std::size_t i = std::size_t(y) * nx + std::size_t(x);
        if (blobLabel[i] && blobLabel[i] != b)
        {
          continue;
        }
        bool near = blobLabel[i] == b;
        for (int dy = -grow; dy <= grow && !near; ++dy)
        {
          for (int dx = -grow; dx <= grow && !near; ++dx)
          {
            const int xx = x + dx, yy = y + dy;
            near = xx >= 0 && yy >= 0 && xx < int(nx) && yy < int(ny) && blobLabel[std::size_t(yy) * nx + xx] == b;
          }
        }
        if (!near)
        {
          continue;
        }
        // The fraction of the pixel the tube fills: (I − background) / (plateau − background),
        // with the opening as the local background. Unlike the top-hat itself it does not
        // depend on what lies behind the tube (plastic on one side, air on the other).
        // In noise the opening lies below the local mean by about the top-hat's median:
        // added back, the background pixels around a blob weigh nothing on average.
        const double background = opening[i] + noiseMedian;
        const double contrast = a.plateau - background;
        const double w = contrast > 0 ? std::min(1.0, std::max(0.0, (slice[i] - background) / contrast)) : 0.0;
        const double px = x * sx, py = y * sy; // mm along the row and column directions
        a.w += w;
        a.x += w * px;
        a.y += w * py;
        a.xx += w * px * px;
        a.xy += w * px * py;
        a.yy += w * py * py;
      }
    }
    if (!(a.w > 0))
    {
      continue;
    }
    // For a straight tube the slab between the slice's faces is centrally symmetric about
    // the crossing of the centre line with the mid-plane, so this centroid is that crossing
    // however thick the slice and tilted the tube (see the class documentation).
    const double cx = a.x / a.w, cy = a.y / a.w;
    const double vxx = a.xx / a.w - cx * cx, vyy = a.yy / a.w - cy * cy, vxy = a.xy / a.w - cx * cy;
    const double tr = 0.5 * (vxx + vyy), det = std::sqrt(std::max(0.0, 0.25 * (vxx - vyy) * (vxx - vyy) + vxy * vxy));
    const double lmax = tr + det, lmin = std::max(0.0, tr - det);
    FiducialCandidate c;
    c.area = a.w * sx * sy;
    c.roundness = lmax > 0 ? std::sqrt(lmin / lmax) : 0.0;
    c.meanIntensity = a.intensity / a.pixels;
    const double width = 4 * std::sqrt(lmin); // the diameter of a uniform disc of that variance
    if (c.area < limits.minArea || c.area > limits.maxArea || width < limits.minWidth || width > limits.maxWidth ||
        c.roundness < limits.minRoundness)
    {
      continue;
    }
    ContinuousIndex<double, 3> ci;
    ci[0] = region.GetIndex()[0] + double(limits.x0) + cx / sx;
    ci[1] = region.GetIndex()[1] + double(limits.y0) + cy / sy;
    ci[2] = k;
    typename InputImageType::PointType p;
    image->TransformContinuousIndexToPhysicalPoint(ci, p);
    c.position = cfr::Vector3(p[0], p[1], p[2]);
    if (this->Keep(c.position))
    {
      out.candidates.push_back(c);
      peaks.push_back(a.peak);
    }
  }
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
  if (m_UseRegionOfInterest)
  {
    cfr::Vector2 lo = cfr::Vector2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int corner = 0; corner < 8; ++corner)
    {
      const cfr::Vector3 sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
      const cfr::Vector2 c = out.plane.ToPlane(m_Region.center + m_Region.axes * m_Region.radius.cwiseProduct(sign));
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
    out.fieldMin = out.fieldMin.cwiseMax(lo);
    out.fieldMax = out.fieldMax.cwiseMin(hi);
  }
}

template <typename TInputImage>
double
FiducialCandidateDetector<TInputImage>::EffectiveSliceThickness() const
{
  return SliceThicknessOf(this->GetInput(), m_SliceThickness);
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::ChooseSearchedPart(double thickness, Limits & limits) const
{
  const InputImageType * image = this->GetInput();
  const auto             region = image->GetBufferedRegion();
  limits.x0 = limits.y0 = 0;
  limits.nx = region.GetSize()[0];
  limits.ny = region.GetSize()[1];
  limits.kFirst = region.GetIndex()[2];
  limits.kLast = region.GetIndex()[2] + IndexValueType(region.GetSize()[2]) - 1;
  if (!m_UseRegionOfInterest)
  {
    return;
  }
  // The region's corners in continuous index coordinates: their bounds hold every point of
  // the region (an index is an affine function of the point).
  double lo[3], hi[3];
  std::fill(lo, lo + 3, std::numeric_limits<double>::infinity());
  std::fill(hi, hi + 3, -std::numeric_limits<double>::infinity());
  for (int corner = 0; corner < 8; ++corner)
  {
    const cfr::Vector3                 sign(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
    const cfr::Vector3                 c = m_Region.center + m_Region.axes * sign.cwiseProduct(m_Region.radius);
    typename InputImageType::PointType p;
    for (unsigned d = 0; d < 3; ++d)
    {
      p[d] = c[d];
    }
    ContinuousIndex<double, 3> ci;
    image->TransformPhysicalPointToContinuousIndex(p, ci);
    for (unsigned d = 0; d < 3; ++d)
    {
      lo[d] = std::min(lo[d], ci[d]);
      hi[d] = std::max(hi[d], ci[d]);
    }
  }
  // A candidate's centroid lies in its slice's plane: only the slices the region reaches.
  limits.kFirst = std::max(limits.kFirst, IndexValueType(std::ceil(lo[2] - 1e-9)));
  limits.kLast = std::min(limits.kLast, IndexValueType(std::floor(hi[2] + 1e-9)));
  // In-plane, a margin such that a blob whose centroid is inside keeps all its pixels and
  // their top-hat (the opening reaches 2·W), as on the whole slice: twice the square, a tube
  // section's largest extent at the largest tilt, two pixels.
  const double W = 1.75 * m_TubeDiameter + limits.s;
  const double tilt = m_MaximumTilt * M_PI / 180.0;
  const double margin = 2 * W + m_TubeDiameter / std::cos(tilt) + thickness * std::tan(tilt) + 2 * limits.s;
  const double spacing[2] = { limits.sx, limits.sy };
  std::size_t  first[2], last[2];
  for (unsigned d = 0; d < 2; ++d)
  {
    const double size = double(region.GetSize()[d]), start = double(region.GetIndex()[d]);
    first[d] = std::size_t(std::clamp(std::floor(lo[d] - margin / spacing[d] - start), 0.0, size));
    last[d] = std::size_t(std::clamp(std::ceil(hi[d] + margin / spacing[d] - start) + 1, 0.0, size));
  }
  if (first[0] >= last[0] || first[1] >= last[1])
  {
    limits.kLast = limits.kFirst - 1; // the region misses the image
    return;
  }
  limits.x0 = first[0];
  limits.y0 = first[1];
  limits.nx = last[0] - first[0];
  limits.ny = last[1] - first[1];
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
  if (!(m_TubeDiameter > 0))
  {
    itkExceptionMacro("the tube diameter is not set: call SetTubeDiameter (mm) or SetPattern");
  }
  const auto   region = image->GetBufferedRegion();
  const auto   spacing = image->GetSpacing();
  const double thickness = this->EffectiveSliceThickness();
  m_Session = std::make_unique<Session>();
  m_Session->limits =
    CurveFiducialDetail::MakeDetectionLimits(spacing[0], spacing[1], m_TubeDiameter, thickness, m_MaximumTilt);
  this->ChooseSearchedPart(thickness, m_Session->limits);
  m_Session->kStart = region.GetIndex()[2];
  m_Session->slices.resize(region.GetSize()[2]);
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::AddSlice(IndexValueType k, const typename InputImageType::PixelType * pixels)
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
FiducialCandidateDetector<TInputImage>::GenerateData()
{
  // The volume's slices through the slice-by-slice entry points: one code path for both uses.
  const InputImageType * image = this->GetInput();
  if (image && !image->GetBufferPointer() && image->GetBufferedRegion().GetNumberOfPixels() > 0)
  {
    itkExceptionMacro("the input image holds no pixels (a grid from StreamDicomSeriesPixels?): feed its slices with "
                      "BeginSlices, AddSlice and EndSlices");
  }
  this->BeginSlices();
  const auto        region = image->GetBufferedRegion();
  const std::size_t slicePixels = region.GetSize()[0] * region.GetSize()[1];
  this->GetMultiThreader()->ParallelizeArray(
    0,
    region.GetSize()[2],
    [&](SizeValueType k) {
      this->AddSlice(region.GetIndex()[2] + IndexValueType(k), image->GetBufferPointer() + k * slicePixels);
    },
    this);
  this->GetOutput()->SetSlices(std::move(this->EndSlices()->GetSlices()));
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "TubeDiameter: " << m_TubeDiameter << std::endl;
  os << indent << "SliceThickness: " << m_SliceThickness << std::endl;
  os << indent << "MaximumTilt: " << m_MaximumTilt << std::endl;
  os << indent << "UseRegionOfInterest: " << m_UseRegionOfInterest << std::endl;
  os << indent << "Region: centre " << m_Region.center.transpose() << ", half-widths " << m_Region.radius.transpose()
     << ", axes (columns) " << m_Region.axes.row(0) << "; " << m_Region.axes.row(1) << "; " << m_Region.axes.row(2)
     << std::endl;
}

} // namespace itk

#endif
