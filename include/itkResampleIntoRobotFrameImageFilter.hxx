/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkResampleIntoRobotFrameImageFilter_hxx
#define itkResampleIntoRobotFrameImageFilter_hxx

#include "itkResampleIntoRobotFrameImageFilter.h"

#include "itkFirstTouchMemory.h"
#include "itkLinearInterpolateImageFunction.h"
#include "itkTotalProgressReporter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <typeinfo>
#include <vector>

namespace itk
{
template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::GenerateOutputInformation()
{
  // The grid follows from the transform's value: the upstream registration runs now.
  if (auto * decorated = const_cast<DecoratedTransformType *>(this->GetTransformInput()))
  {
    decorated->Update();
  }
  const InputImageType * image = this->GetInput();
  const TransformType *  imageFromRobot = this->GetTransform();
  if (!image || !imageFromRobot)
  {
    itkExceptionMacro("ResampleIntoRobotFrameImageFilter needs an input image and the image_from_robot transform");
  }
  // Copied voxels keep their geometry only through a rigid map: R · direction, origin moved.
  if (m_GridAxes == GridAxesEnum::Input && !imageFromRobot->IsLinear())
  {
    itkExceptionMacro("the Input grid (the input's voxels placed in robot coordinates) needs a linear, rigid "
                      "image_from_robot transform; "
                      << imageFromRobot->GetNameOfClass() << " is not linear: use GridAxes Robot (interpolated)");
  }
  const auto robotFromImage = imageFromRobot->GetInverseTransform();
  if (!robotFromImage)
  {
    itkExceptionMacro("ResampleIntoRobotFrameImageFilter: the transform " << imageFromRobot->GetNameOfClass()
                                                                          << " has no inverse");
  }
  typename OutputImageType::SizeType      size;
  typename OutputImageType::PointType     origin;
  typename OutputImageType::SpacingType   outSpacing;
  typename OutputImageType::DirectionType axes;
  m_Copy = false;
  if (m_GridAxes == GridAxesEnum::Input)
  {
    this->InputAxesGrid(*robotFromImage, size, origin, outSpacing, axes);
  }
  else
  {
    this->RobotAxesGrid(*robotFromImage, size, origin, outSpacing, axes);
  }
  if (double(size[0]) * double(size[1]) * double(size[2]) > MaximumNumberOfVoxels)
  {
    itkExceptionMacro("a grid of " << size[0] << " x " << size[1] << " x " << size[2] << " voxels of " << outSpacing[0]
                                   << " x " << outSpacing[1] << " x " << outSpacing[2]
                                   << " mm would cover the input; give a larger spacing");
  }
  // The setters change nothing (and do not mark the filter modified) when the grid is the same.
  this->SetSize(size);
  this->SetOutputOrigin(origin);
  this->SetOutputSpacing(outSpacing);
  this->SetOutputDirection(axes);
  this->SetOutputStartIndex(typename OutputImageType::IndexType());
  this->SetUseReferenceImage(false);
  Superclass::GenerateOutputInformation();
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::RobotAxesGrid(
  const TransformType & robotFromImage, typename OutputImageType::SizeType & size, PointType & origin,
  typename OutputImageType::SpacingType & outSpacing, typename OutputImageType::DirectionType & axes)
{
  const InputImageType * image = this->GetInput();
  // The robot-frame bounding box of the input's voxel corners (index ± 0.5): its footprint.
  const auto region = image->GetLargestPossibleRegion();
  double     lo[3], hi[3];
  std::fill(lo, lo + 3, std::numeric_limits<double>::infinity());
  std::fill(hi, hi + 3, -std::numeric_limits<double>::infinity());
  for (int corner = 0; corner < 8; ++corner)
  {
    ContinuousIndex<double, 3> ci;
    for (unsigned d = 0; d < 3; ++d)
    {
      ci[d] = region.GetIndex()[d] - 0.5 + ((corner >> d) & 1 ? double(region.GetSize()[d]) : 0.0);
    }
    typename InputImageType::PointType p;
    image->TransformContinuousIndexToPhysicalPoint(ci, p);
    const auto q = robotFromImage.TransformPoint(p);
    for (unsigned d = 0; d < 3; ++d)
    {
      lo[d] = std::min(lo[d], q[d]);
      hi[d] = std::max(hi[d], q[d]);
    }
  }
  if (m_UseClipBox)
  {
    for (unsigned d = 0; d < 3; ++d)
    {
      lo[d] = std::max(lo[d], m_ClipLower[d]);
      hi[d] = std::min(hi[d], m_ClipUpper[d]);
    }
    if (!(lo[0] < hi[0] && lo[1] < hi[1] && lo[2] < hi[2]))
    {
      itkExceptionMacro("the clip box [" << m_ClipLower << ", " << m_ClipUpper
                                         << "] (robot coordinates, mm) does not overlap the image");
    }
  }
  const std::array<double, 3> spacing = this->GridSpacing(robotFromImage);
  for (unsigned d = 0; d < 3; ++d)
  {
    // (less a rounding error: a box of exactly n voxels is n voxels, not n + 1)
    size[d] = std::max<SizeValueType>(1, static_cast<SizeValueType>(std::ceil((hi[d] - lo[d]) / spacing[d] - 1e-9)));
    origin[d] = lo[d] + 0.5 * spacing[d]; // voxel centres inside the box
    outSpacing[d] = spacing[d];
  }
  axes.SetIdentity(); // the robot's axes
}

template <typename TInputImage, typename TOutputImage>
vnl_matrix_fixed<double, 3, 3>
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::RigidLinearPart(
  const TransformType & robotFromImage) const
{
  const InputImageType * image = this->GetInput();
  // R, the linear part of robot_from_image (the transform is linear: checked before).
  const auto                     base = image->GetOrigin();
  const auto                     moved = robotFromImage.TransformPoint(base);
  vnl_matrix_fixed<double, 3, 3> R;
  for (unsigned j = 0; j < 3; ++j)
  {
    auto p = base;
    p[j] += 1;
    const auto q = robotFromImage.TransformPoint(p);
    for (unsigned i = 0; i < 3; ++i)
    {
      R(i, j) = q[i] - moved[i];
    }
  }
  const double notRigid = (R.transpose() * R - vnl_matrix_fixed<double, 3, 3>().set_identity()).absolute_value_max();
  if (!(notRigid < 1e-6))
  {
    itkExceptionMacro("the Input grid (the input's voxels placed in robot coordinates) needs a rigid image_from_robot "
                      "transform; this "
                      << this->GetTransform()->GetNameOfClass() << " scales or shears (|RᵀR − I| = " << notRigid
                      << "): use GridAxes Robot (interpolated)");
  }
  return R;
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::ClipCells(const double step[3], IndexValueType first[3],
                                                                        IndexValueType last[3]) const
{
  const InputImageType * image = this->GetInput();
  const auto             region = image->GetLargestPossibleRegion();
  // The box's corners in the grid's cells (a cell k spans [k, k + 1)), bounded, intersected.
  double lo[3], hi[3];
  std::fill(lo, lo + 3, std::numeric_limits<double>::infinity());
  std::fill(hi, hi + 3, -std::numeric_limits<double>::infinity());
  for (int corner = 0; corner < 8; ++corner)
  {
    PointType q;
    for (unsigned d = 0; d < 3; ++d)
    {
      q[d] = (corner >> d) & 1 ? m_ClipUpper[d] : m_ClipLower[d];
    }
    ContinuousIndex<double, 3> ci;
    image->TransformPhysicalPointToContinuousIndex(this->GetTransform()->TransformPoint(q), ci);
    for (unsigned d = 0; d < 3; ++d)
    {
      const double cell = (ci[d] - (double(region.GetIndex()[d]) - 0.5)) / step[d];
      lo[d] = std::min(lo[d], cell);
      hi[d] = std::max(hi[d], cell);
    }
  }
  bool overlap = true;
  for (unsigned d = 0; d < 3; ++d)
  {
    // (less a rounding error: a box edge on a cell boundary does not take the next cell)
    const double from = std::max(double(first[d]), std::floor(lo[d] + 1e-9));
    const double to = std::min(double(last[d]), std::ceil(hi[d] - 1e-9) - 1);
    overlap = overlap && from <= to;
    if (overlap)
    {
      first[d] = static_cast<IndexValueType>(from);
      last[d] = static_cast<IndexValueType>(to);
    }
  }
  if (!overlap)
  {
    itkExceptionMacro("the clip box [" << m_ClipLower << ", " << m_ClipUpper
                                       << "] (robot coordinates, mm) does not overlap the image");
  }
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::InputAxesGrid(
  const TransformType & robotFromImage, typename OutputImageType::SizeType & size, PointType & origin,
  typename OutputImageType::SpacingType & outSpacing, typename OutputImageType::DirectionType & axes)
{
  const InputImageType * image = this->GetInput();
  axes = typename OutputImageType::DirectionType(this->RigidLinearPart(robotFromImage) *
                                                 image->GetDirection().GetVnlMatrix());
  // The grid's cells along each image axis, from the footprint's corner (index start − 0.5):
  // at the input's spacing exactly its voxels.
  const auto     region = image->GetLargestPossibleRegion();
  const auto &   inSpacing = image->GetSpacing();
  IndexValueType first[3], last[3];
  double         step[3]; // the grid's spacing, in input voxels
  for (unsigned d = 0; d < 3; ++d)
  {
    outSpacing[d] = m_IsotropicSpacing > 0 ? m_IsotropicSpacing : inSpacing[d];
    step[d] = outSpacing[d] / inSpacing[d];
    const double cells =
      m_IsotropicSpacing > 0 ? std::ceil(double(region.GetSize()[d]) / step[d] - 1e-9) : double(region.GetSize()[d]);
    first[d] = 0;
    last[d] = static_cast<IndexValueType>(std::min(std::max(1.0, cells), 4.0e9)) - 1; // the voxel limit refuses more
  }
  if (m_UseClipBox)
  {
    this->ClipCells(step, first, last);
  }
  ContinuousIndex<double, 3> corner; // the first cell's centre, in input indices
  for (unsigned d = 0; d < 3; ++d)
  {
    size[d] = static_cast<SizeValueType>(last[d] - first[d] + 1);
    m_CopyStart[d] = region.GetIndex()[d] + first[d];
    corner[d] = m_IsotropicSpacing > 0 ? double(region.GetIndex()[d]) - 0.5 + (double(first[d]) + 0.5) * step[d]
                                       : double(m_CopyStart[d]);
  }
  typename InputImageType::PointType p;
  image->TransformContinuousIndexToPhysicalPoint(corner, p);
  origin = robotFromImage.TransformPoint(p);
  m_Copy = !(m_IsotropicSpacing > 0);
}

namespace CurveFiducialDetail
{
/** ITK's LinearInterpolateImageFunction in 3D, inlined: the neighbours clamped to the buffer
 * (a neighbour past the end is the base voxel itself, a base below the start is the start),
 * then x, y, z in ITK's order: where ITK skips an axis (distance ≤ 0, or at the end) the
 * clamped neighbour makes the same sum. */
template <typename TPixel>
inline double
ClampedTrilinear(const TPixel * buffer, const IndexValueType start[3], const IndexValueType end[3],
                 const SizeValueType stride[3], const double index[3])
{
  IndexValueType lo[3];
  SizeValueType  next[3]; // the offset of the neighbour along each axis: its stride, or 0 when clamped
  double         d[3];
  SizeValueType  offset = 0;
  for (unsigned j = 0; j < 3; ++j)
  {
    lo[j] = std::max(Math::Floor<IndexValueType>(index[j]), start[j]);
    d[j] = index[j] - static_cast<double>(lo[j]);
    next[j] = (d[j] <= 0. || lo[j] + 1 > end[j]) ? 0 : stride[j];
    offset += static_cast<SizeValueType>(lo[j] - start[j]) * stride[j];
  }
  const TPixel * p = buffer + offset;
  const double   v000 = p[0], v100 = p[next[0]], v010 = p[next[1]], v110 = p[next[0] + next[1]];
  const double   v001 = p[next[2]], v101 = p[next[0] + next[2]], v011 = p[next[1] + next[2]];
  const double   v111 = p[next[0] + next[1] + next[2]];
  const double   valx00 = v000 + (v100 - v000) * d[0], valx10 = v010 + (v110 - v010) * d[0];
  const double   valxx0 = valx00 + (valx10 - valx00) * d[1];
  const double   valx01 = v001 + (v101 - v001) * d[0], valx11 = v011 + (v111 - v011) * d[0];
  const double   valxx1 = valx01 + (valx11 - valx01) * d[1];
  return valxx0 + (valxx1 - valxx0) * d[2];
}

/** ResampleImageFilter's cast of an interpolated value: clamped to the pixel type's range. */
template <typename TPixel>
inline TPixel
ClampToPixel(double value)
{
  constexpr auto low = NumericTraits<TPixel>::NonpositiveMin();
  constexpr auto high = NumericTraits<TPixel>::max();
  return value <= static_cast<double>(low)    ? low
         : value >= static_cast<double>(high) ? high
                                              : static_cast<TPixel>(value);
}
/** The input's buffer as the inlined interpolation reads it: its index range, its strides,
 * and ITK's inside test [start − 0.5, end + 0.5). */
struct BufferBounds
{
  IndexValueType start[3], end[3];
  SizeValueType  stride[3];
  double         low[3], high[3];
};

template <typename TRegion>
BufferBounds
BoundsOfBuffer(const TRegion & buffered)
{
  BufferBounds b{};
  b.stride[0] = 1;
  b.stride[1] = buffered.GetSize()[0];
  b.stride[2] = buffered.GetSize()[0] * buffered.GetSize()[1];
  for (unsigned j = 0; j < 3; ++j)
  {
    b.start[j] = buffered.GetIndex()[j];
    b.end[j] = b.start[j] + static_cast<IndexValueType>(buffered.GetSize()[j]) - 1;
    b.low[j] = static_cast<double>(b.start[j] - 0.5);
    b.high[j] = static_cast<double>(b.end[j] + 0.5);
  }
  return b;
}

/** An output scan line: its ends (x at the largest region's start and one past its end) in
 * input continuous indices, the stretch of x where it can be inside the input, its row. */
template <typename TPixel>
struct ScanLine
{
  ContinuousIndex<double, 3> a, b;
  IndexValueType             inFirst, inLast;
  TPixel *                   row; // indexed by the output's x index
};

/** The line's ends and the stretch of [first, first + count) where it can be inside, as
 * ResampleImageFilter computes them (independent of threading and streaming): each axis's
 * bounds solved for the pixel, a pixel wider each side (the exact test per pixel decides). */
template <typename TOutputImage, typename TInputImage, typename TTransform>
ScanLine<typename TOutputImage::PixelType>
MakeScanLine(TOutputImage * output, const TInputImage * input, const TTransform * transform,
             const BufferBounds & bounds, IndexValueType y, IndexValueType z, IndexValueType first,
             IndexValueType count)
{
  const auto &                               largest = output->GetLargestPossibleRegion();
  const double                               n = static_cast<double>(largest.GetSize(0));
  ScanLine<typename TOutputImage::PixelType> line;
  typename TOutputImage::IndexType           index = { { largest.GetIndex(0), y, z } };
  typename TOutputImage::PointType           point;
  output->TransformIndexToPhysicalPoint(index, point);
  input->TransformPhysicalPointToContinuousIndex(transform->TransformPoint(point), line.a);
  index[0] += largest.GetSize(0);
  output->TransformIndexToPhysicalPoint(index, point);
  input->TransformPhysicalPointToContinuousIndex(transform->TransformPoint(point), line.b);
  double from = -std::numeric_limits<double>::infinity(), to = std::numeric_limits<double>::infinity();
  for (unsigned j = 0; j < 3; ++j)
  {
    const double slope = (line.b[j] - line.a[j]) / n;
    if (slope == 0)
    {
      if (!(line.a[j] >= bounds.low[j] && line.a[j] < bounds.high[j]))
      {
        from = std::numeric_limits<double>::infinity();
      }
      continue;
    }
    const double t0 = (bounds.low[j] - line.a[j]) / slope, t1 = (bounds.high[j] - line.a[j]) / slope;
    from = std::max(from, std::min(t0, t1));
    to = std::min(to, std::max(t0, t1));
  }
  const double origin = static_cast<double>(largest.GetIndex(0));
  line.inFirst = line.inLast = first + count; // empty
  if (from <= to)
  {
    line.inFirst =
      static_cast<IndexValueType>(std::clamp(std::floor(origin + from) - 1, double(first), double(first + count)));
    line.inLast =
      static_cast<IndexValueType>(std::clamp(std::ceil(origin + to) + 2, double(first), double(first + count)));
  }
  index[0] = first;
  line.row = output->GetBufferPointer() + output->ComputeOffset(index) - first;
  return line;
}
} // namespace CurveFiducialDetail

template <typename TInputImage, typename TOutputImage>
bool
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::InterpolatesInline() const
{
  using LinearType = LinearInterpolateImageFunction<InputImageType, double>;
  const auto * interpolator = dynamic_cast<const LinearType *>(this->GetInterpolator());
  return interpolator && typeid(*interpolator) == typeid(LinearType) && !this->GetExtrapolator() &&
         std::is_arithmetic<typename OutputImageType::PixelType>::value &&
         std::is_arithmetic<typename InputImageType::PixelType>::value;
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::LinearThreadedGenerateData(
  const typename Superclass::OutputImageRegionType & outputRegionForThread)
{
  using OutputPixel = typename OutputImageType::PixelType;
  if (!this->InterpolatesInline())
  {
    Superclass::LinearThreadedGenerateData(outputRegionForThread);
    return;
  }
  OutputImageType *                       output = this->GetOutput();
  const InputImageType *                  input = this->GetInput();
  const TransformType *                   transform = this->GetTransform();
  const auto                              largest = output->GetLargestPossibleRegion();
  const OutputPixel                       fill = this->GetDefaultPixelValue();
  const CurveFiducialDetail::BufferBounds bounds = CurveFiducialDetail::BoundsOfBuffer(input->GetBufferedRegion());
  const auto *                            buffer = input->GetBufferPointer();
  TotalProgressReporter                   progress(this, output->GetRequestedRegion().GetNumberOfPixels());
  const double                            n = static_cast<double>(largest.GetSize(0));
  const IndexValueType                    first = outputRegionForThread.GetIndex(0);
  const IndexValueType                    count = static_cast<IndexValueType>(outputRegionForThread.GetSize(0));
  using Line = CurveFiducialDetail::ScanLine<OutputPixel>;
  // Tiles of lines neighbouring in y and z, done a stretch of x at a time: the lines of a
  // tile read the same input rows, which then stay in cache. Each pixel's value is computed
  // exactly as ResampleImageFilter's; only the order of the pixels differs.
  constexpr IndexValueType tileY = 8, tileZ = 4, stretch = 64;
  const IndexValueType     y0 = outputRegionForThread.GetIndex(1), y1 = outputRegionForThread.GetUpperIndex()[1] + 1;
  const IndexValueType     z0 = outputRegionForThread.GetIndex(2), z1 = outputRegionForThread.GetUpperIndex()[2] + 1;
  std::vector<Line>        lines;
  for (IndexValueType tz = z0; tz < z1; tz += tileZ)
  {
    for (IndexValueType ty = y0; ty < y1; ty += tileY)
    {
      lines.clear();
      for (IndexValueType z = tz; z < std::min(z1, tz + tileZ); ++z)
      {
        for (IndexValueType y = ty; y < std::min(y1, ty + tileY); ++y)
        {
          lines.push_back(CurveFiducialDetail::MakeScanLine(output, input, transform, bounds, y, z, first, count));
          const Line & line = lines.back();
          std::fill(line.row + first, line.row + line.inFirst, fill);
          std::fill(line.row + std::max(line.inFirst, line.inLast), line.row + first + count, fill);
        }
      }
      for (IndexValueType sx = first; sx < first + count; sx += stretch)
      {
        for (const Line & line : lines)
        {
          const IndexValueType xEnd = std::min(line.inLast, sx + stretch);
          for (IndexValueType x = std::max(line.inFirst, sx); x < xEnd; ++x)
          {
            const double alpha = (x - largest.GetIndex(0)) / n;
            double       ci[3];
            bool         inside = true;
            for (unsigned j = 0; j < 3; ++j)
            {
              ci[j] = line.a[j] + alpha * (line.b[j] - line.a[j]);
              inside = inside && ci[j] >= bounds.low[j] && ci[j] < bounds.high[j];
            }
            line.row[x] = inside ? CurveFiducialDetail::ClampToPixel<OutputPixel>(CurveFiducialDetail::ClampedTrilinear(
                                     buffer, bounds.start, bounds.end, bounds.stride, ci))
                                 : fill;
          }
        }
      }
      progress.Completed(lines.size() * outputRegionForThread.GetSize()[0]);
    }
  }
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::DynamicThreadedGenerateData(
  const typename Superclass::OutputImageRegionType & outputRegionForThread)
{
  if (!m_Copy)
  {
    Superclass::DynamicThreadedGenerateData(outputRegionForThread);
    return;
  }
  using InputPixel = typename InputImageType::PixelType;
  using OutputPixel = typename OutputImageType::PixelType;
  OutputImageType *      output = this->GetOutput();
  const InputImageType * input = this->GetInput();
  TotalProgressReporter  progress(this, output->GetRequestedRegion().GetNumberOfPixels());
  const SizeValueType    n = outputRegionForThread.GetSize(0);
  const IndexValueType   y0 = outputRegionForThread.GetIndex(1),
                       y1 = y0 + IndexValueType(outputRegionForThread.GetSize(1));
  const IndexValueType z0 = outputRegionForThread.GetIndex(2),
                       z1 = z0 + IndexValueType(outputRegionForThread.GetSize(2));
  for (IndexValueType z = z0; z < z1; ++z)
  {
    for (IndexValueType y = y0; y < y1; ++y)
    {
      // The output's index i is the input's m_CopyStart + i (the output starts at 0).
      const typename OutputImageType::IndexType out = { { outputRegionForThread.GetIndex(0), y, z } };
      typename InputImageType::IndexType        in;
      for (unsigned d = 0; d < 3; ++d)
      {
        in[d] = m_CopyStart[d] + out[d];
      }
      const InputPixel * from = input->GetBufferPointer() + input->ComputeOffset(in);
      OutputPixel *      to = output->GetBufferPointer() + output->ComputeOffset(out);
      if constexpr (std::is_same<InputPixel, OutputPixel>::value)
      {
        std::copy_n(from, n, to);
      }
      else
      {
        std::transform(from, from + n, to, [](const InputPixel & v) { return static_cast<OutputPixel>(v); });
      }
    }
    progress.Completed(n * outputRegionForThread.GetSize(1));
  }
}

template <typename TInputImage, typename TOutputImage>
bool
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::IsExactCopy() const
{
  const InputImageType * input = this->GetInput();
  // A grid of the input's size from its first voxel on is all of it (a clip box cut nothing).
  return m_Copy && std::is_same<typename InputImageType::PixelType, typename OutputImageType::PixelType>::value &&
         input && this->GetSize() == input->GetLargestPossibleRegion().GetSize();
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::GenerateData()
{
  const InputImageType * input = this->GetInput();
  if constexpr (std::is_same<typename InputImageType::PixelContainer, typename OutputImageType::PixelContainer>::value)
  {
    if (this->IsExactCopy() && input->GetBufferedRegion() == input->GetLargestPossibleRegion())
    {
      // ChangeInformationImageFilter's graft: the same voxels, so the same buffer, not a copy.
      OutputImageType * output = this->GetOutput();
      output->SetPixelContainer(const_cast<InputImageType *>(input)->GetPixelContainer());
      output->SetBufferedRegion(output->GetLargestPossibleRegion());
      this->UpdateProgress(1.0f);
      return;
    }
  }
  Superclass::GenerateData();
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::AllocateOutputs()
{
  OutputImageType * output = this->GetOutput();
  output->SetBufferedRegion(output->GetRequestedRegion());
  AllocateForFirstTouch(output);
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::SetClipBox(const PointType & lower,
                                                                         const PointType & upper)
{
  PointType lo, hi;
  for (unsigned d = 0; d < 3; ++d)
  {
    lo[d] = std::min(lower[d], upper[d]);
    hi[d] = std::max(lower[d], upper[d]);
  }
  if (!m_UseClipBox || lo != m_ClipLower || hi != m_ClipUpper)
  {
    m_ClipLower = lo;
    m_ClipUpper = hi;
    m_UseClipBox = true;
    this->Modified();
  }
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::ClearClipBox()
{
  if (m_UseClipBox)
  {
    m_UseClipBox = false;
    this->Modified();
  }
}

template <typename TInputImage, typename TOutputImage>
template <typename TRobotFromImage>
std::array<double, 3>
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::GridSpacing(const TRobotFromImage & robotFromImage) const
{
  if (m_IsotropicSpacing > 0)
  {
    return { m_IsotropicSpacing, m_IsotropicSpacing, m_IsotropicSpacing };
  }
  const InputImageType * image = this->GetInput();
  // |cos| between robot axis i and image axis j, from the image's direction moved into robot
  // coordinates (the transform is rigid: differences of points are directions).
  const auto & direction = image->GetDirection();
  const auto   origin = robotFromImage.TransformPoint(image->GetOrigin());
  double       cosine[3][3];
  for (unsigned j = 0; j < 3; ++j)
  {
    typename InputImageType::PointType p = image->GetOrigin();
    for (unsigned d = 0; d < 3; ++d)
    {
      p[d] += direction[d][j];
    }
    const auto q = robotFromImage.TransformPoint(p);
    for (unsigned i = 0; i < 3; ++i)
    {
      cosine[i][j] = std::abs(q[i] - origin[i]);
    }
  }
  std::array<int, 3> axis = { 0, 1, 2 }, best = axis;
  double             bestSum = -1;
  do
  {
    const double sum = cosine[0][axis[0]] + cosine[1][axis[1]] + cosine[2][axis[2]];
    if (sum > bestSum)
    {
      bestSum = sum;
      best = axis;
    }
  } while (std::next_permutation(axis.begin(), axis.end()));
  const auto & inSpacing = image->GetSpacing();
  return { inSpacing[best[0]], inSpacing[best[1]], inSpacing[best[2]] };
}

template <typename TInputImage, typename TOutputImage>
void
ResampleIntoRobotFrameImageFilter<TInputImage, TOutputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "GridAxes: " << m_GridAxes
     << (m_GridAxes == GridAxesEnum::Input ? " (the input's axes in robot coordinates)" : " (the robot's axes)")
     << std::endl;
  os << indent << "IsotropicSpacing: " << m_IsotropicSpacing << (m_IsotropicSpacing > 0 ? " mm" : " (the input's own)")
     << std::endl;
  os << indent << "ClipBox: ";
  if (m_UseClipBox)
  {
    os << m_ClipLower << " to " << m_ClipUpper << " (robot, mm)" << std::endl;
  }
  else
  {
    os << "none (the input's footprint)" << std::endl;
  }
}

inline std::pair<cfr::Vector3, cfr::Vector3>
BoxInRobot(const cfr::OrientedBox & box, const cfr::RigidTransform & transform)
{
  cfr::Vector3 lo = cfr::Vector3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int corner = 0; corner < 8; ++corner)
  {
    const cfr::Vector3 sign((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1);
    const cfr::Vector3 c = transform(box.center + box.axes * sign.cwiseProduct(box.radius));
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  return { lo, hi };
}

inline std::pair<cfr::Vector3, cfr::Vector3>
FrameBoxInRobot(const cfr::FiducialPattern & pattern, const cfr::RigidTransform & robotFromDevice, double margin)
{
  // 512 chords per fiducial: for a helix of up to 8 turns of radius 50 mm they miss the arc by
  // under 0.1 mm, well inside the margin.
  cfr::Vector3 lo = cfr::Vector3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    const cfr::FiducialCurve & curve = pattern.Curve(f);
    constexpr int              samples = 512;
    for (int k = 0; k <= samples; ++k)
    {
      const cfr::Vector3 x =
        robotFromDevice(curve.Position(curve.GetS0() + (curve.GetS1() - curve.GetS0()) * k / samples));
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  }
  const double grow = 0.5 * pattern.GetTubeDiameter() + margin;
  return { lo.array() - grow, hi.array() + grow };
}

template <typename TImage>
double
MostRobotFrameGridVoxels(const TImage * image, ResampleIntoRobotFrameImageFilterEnums::GridAxes grid,
                         double isotropicSpacing, const std::array<double, 3> & clipExtent)
{
  const auto & spacing = image->GetSpacing();
  const auto   size = image->GetLargestPossibleRegion().GetSize();
  if (grid == ResampleIntoRobotFrameImageFilterEnums::GridAxes::Input)
  {
    // A box's extent along any axis is at most its diagonal; covering it takes one cell more.
    const double box = std::hypot(std::hypot(clipExtent[0], clipExtent[1]), clipExtent[2]);
    double       voxels = 1;
    for (unsigned d = 0; d < 3; ++d)
    {
      const double step = isotropicSpacing > 0 ? isotropicSpacing : spacing[d];
      const double cells =
        isotropicSpacing > 0 ? std::max(1.0, std::ceil(double(size[d]) * spacing[d] / step - 1e-9)) : double(size[d]);
      voxels *= std::min(cells, std::ceil(box / step) + 1);
    }
    return voxels;
  }
  double diagonal = 0;
  for (unsigned d = 0; d < 3; ++d)
  {
    diagonal = std::hypot(diagonal, double(size[d]) * spacing[d]);
  }
  std::array<int, 3> axis = { 0, 1, 2 };
  double             most = 0;
  do
  {
    double voxels = 1;
    for (unsigned i = 0; i < 3; ++i)
    {
      const double step = isotropicSpacing > 0 ? isotropicSpacing : spacing[axis[i]];
      voxels *= std::max(1.0, std::ceil(std::min(diagonal, clipExtent[i]) / step));
    }
    most = std::max(most, voxels);
  } while (std::next_permutation(axis.begin(), axis.end()));
  return most;
}

} // namespace itk

#endif
