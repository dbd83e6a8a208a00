/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialCandidateDetector_hxx
#define itkFiducialCandidateDetector_hxx

#include "itkFiducialCandidateDetector.h"

#include "itkExpectedCentroidNoise.h"
#include "itkSlicePlane.h"
#include "itkMetaDataObject.h"
#include "itkMultiThreaderBase.h"

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <limits>

namespace itk
{
namespace CurveFiducialDetail
{
/** Running min (or max) over a window of `w` (odd) samples centred on each sample, in place,
 * over n samples spaced `stride` apart: van Herk/Gil–Werman, three comparisons per sample.
 * Outside the line the window sees nothing (the extreme is over the samples inside). */
template <bool TMax>
void
RunningExtreme(float * data, std::size_t n, std::size_t stride, int w, std::vector<float> & g, std::vector<float> & h)
{
  if (w <= 1 || n == 0)
  {
    return;
  }
  const int   r = w / 2;
  const float fill = TMax ? -std::numeric_limits<float>::infinity() : std::numeric_limits<float>::infinity();
  const auto  better = [](float a, float b) { return TMax ? std::max(a, b) : std::min(a, b); };
  // Padded line of length n + 2r, blocks of w.
  const std::size_t m = n + 2 * r;
  const std::size_t mm = ((m + w - 1) / w) * w;
  g.assign(mm, fill);
  h.assign(mm, fill);
  for (std::size_t i = 0; i < n; ++i)
  {
    g[i + r] = data[i * stride];
  }
  std::copy(g.begin(), g.end(), h.begin());
  for (std::size_t b = 0; b < mm; b += w)
  {
    for (std::size_t i = b + 1; i < b + w; ++i)
    {
      g[i] = better(g[i], g[i - 1]); // prefix extreme within the block
    }
    for (std::size_t i = b + w - 1; i-- > b;)
    {
      h[i] = better(h[i], h[i + 1]); // suffix extreme within the block
    }
  }
  for (std::size_t i = 0; i < n; ++i)
  {
    // window [i, i + 2r] in padded coordinates
    data[i * stride] = better(h[i], g[i + 2 * r]);
  }
}

/** Separable extreme filter over a rectangle of wx × wy pixels. */
template <bool TMax>
void
Extreme2D(float * image, std::size_t nx, std::size_t ny, int wx, int wy, std::vector<float> & g, std::vector<float> & h)
{
  for (std::size_t y = 0; y < ny; ++y)
  {
    RunningExtreme<TMax>(image + y * nx, nx, 1, wx, g, h);
  }
  for (std::size_t x = 0; x < nx; ++x)
  {
    RunningExtreme<TMax>(image + x, ny, nx, wy, g, h);
  }
}

/** Extreme filter over a square rotated by 45°: running extremes of `w` pixels (odd) along
 * both diagonals. */
template <bool TMax>
void
ExtremeDiagonal2D(float * image, std::size_t nx, std::size_t ny, int w, std::vector<float> & g, std::vector<float> & h)
{
  // Down-right diagonals, then down-left ones: each starts on the top row or on a side column.
  for (std::size_t start = 0; start < nx + ny - 1; ++start)
  {
    const std::size_t x0 = start < nx ? start : 0, y0 = start < nx ? 0 : start - nx + 1;
    RunningExtreme<TMax>(image + y0 * nx + x0, std::min(nx - x0, ny - y0), nx + 1, w, g, h);
  }
  for (std::size_t start = 0; start < nx + ny - 1; ++start)
  {
    const std::size_t x0 = start < nx ? start : nx - 1, y0 = start < nx ? 0 : start - nx + 1;
    RunningExtreme<TMax>(image + y0 * nx + x0, std::min(x0 + 1, ny - y0), nx - 1, w, g, h);
  }
}

/** 8-connected components of `inside`; labels 1..n in `label` (0 outside); returns n. */
inline int
LabelComponents(const std::vector<unsigned char> & inside,
                std::size_t                        nx,
                std::size_t                        ny,
                std::vector<int> &                 label,
                std::vector<std::size_t> &         stack)
{
  label.assign(nx * ny, 0);
  int n = 0;
  for (std::size_t start = 0; start < nx * ny; ++start)
  {
    if (!inside[start] || label[start])
    {
      continue;
    }
    label[start] = ++n;
    stack.clear();
    stack.push_back(start);
    while (!stack.empty())
    {
      const std::size_t p = stack.back();
      stack.pop_back();
      const long x = long(p % nx), y = long(p / nx);
      for (long dy = -1; dy <= 1; ++dy)
      {
        for (long dx = -1; dx <= 1; ++dx)
        {
          const long xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= long(nx) || yy >= long(ny))
          {
            continue;
          }
          const std::size_t q = std::size_t(yy) * nx + std::size_t(xx);
          if (inside[q] && !label[q])
          {
            label[q] = n;
            stack.push_back(q);
          }
        }
      }
    }
  }
  return n;
}

/** Median and 1.4826·MAD of the values (reorders them). */
inline std::pair<double, double>
RobustLocationScale(std::vector<float> & v)
{
  if (v.empty())
  {
    return { 0.0, 0.0 };
  }
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  const double med = v[mid];
  for (float & x : v)
  {
    x = std::abs(x - float(med));
  }
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return { med, 1.4826 * v[mid] };
}
/** Where in a slice (nx × ny floats, pixel spacing sx, sy, its first pixel at plane coordinates
 * first) a crossing could be found, in plane coordinates: the pixels with signal (above the
 * slice's minimum: a masked or blank slice has none, and then the field is empty), less `margin`
 * at the border (a blob cut by it is dropped). */
inline void
SignalField(const std::vector<float> & slice, std::size_t nx, std::size_t ny, double sx, double sy, const cfr::Vector2 & first,
            double margin, cfr::Vector2 & fieldMin, cfr::Vector2 & fieldMax)
{
  const float  lowest = *std::min_element(slice.begin(), slice.end());
  std::size_t  i0 = nx, i1 = 0, j0 = ny, j1 = 0;
  for (std::size_t j = 0; j < ny; ++j)
  {
    for (std::size_t i = 0; i < nx; ++i)
    {
      if (slice[j * nx + i] > lowest)
      {
        i0 = std::min(i0, i);
        i1 = std::max(i1, i);
        j0 = std::min(j0, j);
        j1 = std::max(j1, j);
      }
    }
  }
  if (i0 > i1)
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
FiducialCandidateDetector<TInputImage>::SetRegionOfInterest(const cfr::Vector3 & lowerCorner, const cfr::Vector3 & upperCorner)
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
FiducialCandidateSlice
FiducialCandidateDetector<TInputImage>::DetectSlice(IndexValueType k, double thickness) const
{
  using namespace CurveFiducialDetail;
  const InputImageType * image = this->GetInput();
  const auto             region = image->GetBufferedRegion();
  const std::size_t      nx = region.GetSize()[0], ny = region.GetSize()[1], n = nx * ny;
  const auto             spacing = image->GetSpacing();
  const double           sx = spacing[0], sy = spacing[1], s = std::max(sx, sy);
  const double           d = m_TubeDiameter;

  FiducialCandidateSlice out;
  out.sliceIndex = static_cast<int>(k);
  out.plane = SlicePlane(image, k);

  // The slice, as float.
  std::vector<float> slice(n), opening(n), g, h;
  {
    typename InputImageType::IndexType index = region.GetIndex();
    index[2] = k;
    const auto * base = image->GetBufferPointer() + image->ComputeOffset(index);
    for (std::size_t i = 0; i < n; ++i)
    {
      slice[i] = static_cast<float>(base[i]);
    }
  }
  // Where a crossing could show: the signal, a tube's radius in from the border, inside the region.
  SignalField(slice, nx, ny, sx, sy, cfr::Vector2(region.GetIndex()[0] * sx, region.GetIndex()[1] * sy), 0.5 * d + s, out.fieldMin,
              out.fieldMax);
  if (m_UseRegionOfInterest)
  {
    cfr::Vector2 lo = cfr::Vector2::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int corner = 0; corner < 8; ++corner)
    {
      const cfr::Vector3 c = m_Region.center + m_Region.axes * m_Region.radius.cwiseProduct(
                                                 cfr::Vector3(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1));
      lo = lo.cwiseMin(out.plane.ToPlane(c));
      hi = hi.cwiseMax(out.plane.ToPlane(c));
    }
    out.fieldMin = out.fieldMin.cwiseMax(lo);
    out.fieldMax = out.fieldMax.cwiseMin(hi);
  }

  // 1. White top-hat by a square a tube's section cannot hold.
  const double W = 1.75 * d + s;
  const int    wx = 2 * int(std::ceil(0.5 * W / sx)) + 1, wy = 2 * int(std::ceil(0.5 * W / sy)) + 1;
  // The opening is the larger of the openings by the square and by the square turned 45°:
  // together they follow a curved edge (the device's body) to a few hundredths of a mm,
  // where the square alone would leave slivers that pull centroids toward the edge.
  opening = slice;
  Extreme2D<false>(opening.data(), nx, ny, wx, wy, g, h);
  Extreme2D<true>(opening.data(), nx, ny, wx, wy, g, h);
  {
    const int          wd = 2 * int(std::ceil(0.5 * W / (std::sqrt(sx * sx + sy * sy)))) + 1;
    std::vector<float> turned(slice);
    ExtremeDiagonal2D<false>(turned.data(), nx, ny, wd, g, h);
    ExtremeDiagonal2D<true>(turned.data(), nx, ny, wd, g, h);
    for (std::size_t i = 0; i < n; ++i)
    {
      opening[i] = std::max(opening[i], turned[i]);
    }
  }
  std::vector<float> top(n);
  float              topMax = 0;
  for (std::size_t i = 0; i < n; ++i)
  {
    top[i] = std::max(0.0f, slice[i] - opening[i]);
    topMax = std::max(topMax, top[i]);
  }
  if (!(topMax > 0))
  {
    return out;
  }

  // 2. Threshold from the top-hat's own noise, over the pixels not exactly zero (masked out).
  std::vector<float> values;
  values.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    if (slice[i] != 0)
    {
      values.push_back(top[i]);
    }
  }
  const auto   robust = RobustLocationScale(values);
  const double low = std::max(robust.first + 4 * robust.second, 0.02 * topMax);
  const double seed = std::max(robust.first + 8 * robust.second, 0.05 * topMax);

  std::vector<unsigned char> inside(n);
  for (std::size_t i = 0; i < n; ++i)
  {
    inside[i] = top[i] > low;
  }
  std::vector<int>         label, blobLabel;
  std::vector<std::size_t> stack;
  const int                components = LabelComponents(inside, nx, ny, label, stack);

  // Each component's peak; pixels at or above half their component's peak form the blobs.
  std::vector<float> peak(components + 1, 0.0f);
  for (std::size_t i = 0; i < n; ++i)
  {
    peak[label[i]] = std::max(peak[label[i]], top[i]);
  }
  for (std::size_t i = 0; i < n; ++i)
  {
    inside[i] = label[i] && peak[label[i]] > seed && top[i] >= 0.5f * peak[label[i]];
  }
  const int blobs = LabelComponents(inside, nx, ny, blobLabel, stack);
  if (blobs == 0)
  {
    return out;
  }

  // 3.–4. Moments over each blob grown by two pixels (its partial-volume rim).
  struct Moments
  {
    double w = 0, x = 0, y = 0, xx = 0, xy = 0, yy = 0, intensity = 0, peak = 0, plateau = -std::numeric_limits<double>::infinity();
    int    pixels = 0;
    int    x0 = std::numeric_limits<int>::max(), x1 = -1, y0 = std::numeric_limits<int>::max(), y1 = -1;
  };
  std::vector<Moments> m(blobs + 1);
  for (std::size_t i = 0; i < n; ++i)
  {
    if (const int b = blobLabel[i])
    {
      Moments & a = m[b];
      const int x = int(i % nx), y = int(i / nx);
      a.x0 = std::min(a.x0, x);
      a.x1 = std::max(a.x1, x);
      a.y0 = std::min(a.y0, y);
      a.y1 = std::max(a.y1, y);
      a.intensity += slice[i];
      a.peak = std::max(a.peak, double(top[i]));
      a.plateau = std::max(a.plateau, double(slice[i]));
      ++a.pixels;
    }
  }
  constexpr int grow = 2;
  const double  area0 = 0.25 * M_PI * d * d;
  const double  tilt = m_MaximumTilt * M_PI / 180.0;
  const double  maxArea = 1.5 * (area0 / std::cos(tilt) + d * thickness * std::tan(tilt)) + M_PI * d * s;
  const double  minArea = 0.25 * area0;
  const double  minRoundness = 1.0 / (1.0 / std::cos(tilt) + thickness * std::tan(tilt) / d + 1.0);
  std::vector<double> peaks;
  double              brightest = 0;
  for (int b = 1; b <= blobs; ++b)
  {
    Moments & a = m[b];
    // The grown blob: pixels within `grow` of the blob, of the same low-threshold component
    // or below it, but of no other blob.
    // A blob cut by the slice's border has its centroid pulled inward: not a crossing.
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
        const double background = opening[i] + robust.first;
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
    if (c.area < minArea || c.area > maxArea || width < 0.4 * d || width > 1.75 * d + 2 * s || c.roundness < minRoundness)
    {
      continue;
    }
    ContinuousIndex<double, 3> ci;
    ci[0] = region.GetIndex()[0] + cx / sx;
    ci[1] = region.GetIndex()[1] + cy / sy;
    ci[2] = k;
    typename InputImageType::PointType p;
    image->TransformContinuousIndexToPhysicalPoint(ci, p);
    c.position = cfr::Vector3(p[0], p[1], p[2]);
    if (this->Keep(c.position))
    {
      out.candidates.push_back(c);
      peaks.push_back(a.peak);
      brightest = std::max(brightest, a.peak);
    }
  }
  // Faint blobs beside bright markers are partial-volume ends, noise or small vessels: a
  // marker's contrast is at least 30% of the brightest tube-shaped blob's in its slice.
  std::vector<FiducialCandidate> kept;
  for (std::size_t i = 0; i < out.candidates.size(); ++i)
  {
    if (peaks[i] >= 0.3 * brightest)
    {
      kept.push_back(out.candidates[i]);
    }
  }
  out.candidates.swap(kept);
  return out;
}

template <typename TInputImage>
void
FiducialCandidateDetector<TInputImage>::GenerateData()
{
  const InputImageType * image = this->GetInput();
  if (!(m_TubeDiameter > 0))
  {
    itkExceptionMacro("the tube diameter is not set: call SetTubeDiameter (mm) or SetPattern");
  }
  const auto region = image->GetBufferedRegion();
  const double thickness = SliceThicknessOf(image, m_SliceThickness);
  const SizeValueType                 nz = region.GetSize()[2];
  std::vector<FiducialCandidateSlice> slices(nz);
  this->GetMultiThreader()->ParallelizeArray(
    0,
    nz,
    [&](SizeValueType k) { slices[k] = this->DetectSlice(region.GetIndex()[2] + IndexValueType(k), thickness); },
    this);
  this->GetOutput()->SetSlices(std::move(slices));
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
     << ", axes (columns) " << m_Region.axes.row(0) << "; " << m_Region.axes.row(1) << "; " << m_Region.axes.row(2) << std::endl;
}

} // namespace itk

#endif
