/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkResampleIntoRobotFrameImageFilter_h
#define itkResampleIntoRobotFrameImageFilter_h

#include "cfrFiducialPattern.h"
#include "cfrOrientedBox.h"
#include "itkResampleImageFilter.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <ostream>
#include <utility>

namespace itk
{
/** \class ResampleIntoRobotFrameImageFilterEnums
 * \brief The grids ResampleIntoRobotFrameImageFilter builds.
 * \ingroup CurveFiducialRegistration */
class ResampleIntoRobotFrameImageFilterEnums
{
public:
  /** Input: the grid lies along the input's own axes, placed in robot coordinates (oblique to
   * the robot's axes when the frame is turned); at the input's spacing it is the input's voxels,
   * copied. Robot: the grid lies along the robot's axes, each voxel interpolated. */
  enum class GridAxes : std::uint8_t
  {
    Input,
    Robot
  };
};

inline std::ostream &
operator<<(std::ostream & os, ResampleIntoRobotFrameImageFilterEnums::GridAxes axes)
{
  return os << (axes == ResampleIntoRobotFrameImageFilterEnums::GridAxes::Input ? "Input" : "Robot");
}

/** \class ResampleIntoRobotFrameImageFilter
 * \brief A ResampleImageFilter that puts the whole input into robot coordinates: by default
 * the input's own voxels, copied bit for bit, on a grid along the input's axes placed in robot
 * coordinates (GridAxes Input); or a grid along the robot's axes, interpolated (GridAxes Robot).
 *
 * Give it the registration's image_from_robot transform as ResampleImageFilter takes it
 * (SetTransformInput(registration->GetTransformOutput()), or SetTransform).
 *
 * GridAxes Input (the default): the input's footprint in robot coordinates. At the input's
 * spacing (IsotropicSpacing 0) the output has the input's size, spacing and pixel type, origin
 * robot_from_image(the input's first voxel) and direction R · (the input's direction), R the
 * rotation of robot_from_image: its voxel i is the input's voxel i, copied, no interpolation —
 * what 3D Slicer does when it hardens a linear transform on a volume. With an isotropic
 * SetIsotropicSpacing the grid keeps those axes at that spacing, interpolated. The transform
 * must be linear and rigid (the registration's always is); another is refused at update.
 *
 * GridAxes Robot: identity direction (the robot's x, y, z); by default the input's own
 * spacing, each robot axis taking the spacing of the image axis nearest it (so about as many
 * voxels per mm³ as the input), or an isotropic SetIsotropicSpacing; origin and size chosen so
 * that the grid covers the robot-frame bounding box of the input's voxel corners (index ±
 * 0.5), voxel centres inside it. It is about 3 times the input's voxels for a frame turned
 * 30° about two axes.
 *
 * Either grid can be limited to SetClipBox (a box in robot coordinates: the frame's,
 * FrameBoxInRobot, or a region of interest's, BoxInRobot): the Robot grid then covers the part
 * of the footprint inside the box; the Input grid, the sub-block of its voxels covering the
 * box's corners taken into its index frame. The output pixel type is the input's unless
 * TOutputImage says otherwise. Interpolated grids are linear; points outside the input get
 * the DefaultPixelValue.
 *
 * The output can be computed and written slab by slab (WriteImageStreamed): memory then
 * holds the input and one slab, not the whole grid. The exact copy (IsExactCopy) computes
 * nothing: its output shares the input's buffer, as ChangeInformationImageFilter's does.
 *
 * The grid depends on the transform's value, so GenerateOutputInformation brings the
 * transform input up to date first: the registration upstream runs then, the resampling
 * later, and one Update() at the end of reader → registration → this filter → writer still
 * runs the whole chain once. A grid of more than 2·10⁹ voxels is refused (a spacing far too
 * fine for the input's extent).
 * \ingroup CurveFiducialRegistration
 */
template <typename TInputImage, typename TOutputImage = TInputImage>
class ITK_TEMPLATE_EXPORT ResampleIntoRobotFrameImageFilter : public ResampleImageFilter<TInputImage, TOutputImage>
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(ResampleIntoRobotFrameImageFilter);

  using Self = ResampleIntoRobotFrameImageFilter;
  using Superclass = ResampleImageFilter<TInputImage, TOutputImage>;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkNewMacro(Self);
  itkTypeMacro(ResampleIntoRobotFrameImageFilter, ResampleImageFilter);

  static_assert(TInputImage::ImageDimension == 3 && TOutputImage::ImageDimension == 3,
                "ResampleIntoRobotFrameImageFilter resamples 3D images");

  using InputImageType = TInputImage;
  using OutputImageType = TOutputImage;
  using typename Superclass::TransformType;
  using typename Superclass::DecoratedTransformType;

  using PointType = typename OutputImageType::PointType;
  using GridAxesEnum = ResampleIntoRobotFrameImageFilterEnums::GridAxes;

  /** The largest grid the filter builds (voxels): a finer one is refused at update. */
  static constexpr double MaximumNumberOfVoxels = 2.0e9;

  /** The grid's axes: the input's (default; at its spacing, its voxels copied) or the robot's. */
  itkSetEnumMacro(GridAxes, GridAxesEnum);
  itkGetEnumMacro(GridAxes, GridAxesEnum);

  /** The output's isotropic spacing (mm); 0 (default): the input's spacing (Input grid: the
   * input's voxels; Robot grid: per robot axis that of the nearest image axis). */
  itkSetClampMacro(IsotropicSpacing, double, 0.0, NumericTraits<double>::max());
  itkGetConstMacro(IsotropicSpacing, double);

  /** Clip the grid to the box [lower, upper] in robot coordinates (mm); the grid covers the
   * part of the input's footprint inside it. Throws at update if they do not overlap. */
  void
  SetClipBox(const PointType & lower, const PointType & upper);
  void
  ClearClipBox();
  itkGetConstMacro(UseClipBox, bool);

  /** After UpdateOutputInformation: whether the output is the whole input, voxel for voxel, in
   * its pixel type (the Input grid, IsotropicSpacing 0, no clip box cutting it). Then the
   * output shares the input's buffer (only its origin and direction differ): nothing is
   * copied, and a filter writing into the output in place writes into the input. */
  bool
  IsExactCopy() const;

protected:
  ResampleIntoRobotFrameImageFilter() = default;
  ~ResampleIntoRobotFrameImageFilter() override = default;

  void
  GenerateOutputInformation() override;
  /** The exact copy (IsExactCopy()): the output takes the input's buffer, as
   * ChangeInformationImageFilter's does; otherwise the superclass's. */
  void
  GenerateData() override;
  /** The requested region's buffer, uninitialised (every pixel is written) on 2 MiB pages:
   * a slab's first touch then costs a page fault per 2 MiB, not per 4 KiB. */
  void
  AllocateOutputs() override;
  /** With ITK's own linear interpolator and no extrapolator: the same values, bit for bit, as
   * ResampleImageFilter computes (the same continuous index per pixel, the same inside test,
   * the same clamped trilinear sums in the same order), but the stretch of each row outside
   * the input filled at once and the interpolation inlined. Otherwise the superclass's. */
  void
  LinearThreadedGenerateData(const typename Superclass::OutputImageRegionType & outputRegionForThread) override;
  /** The Input grid at the input's spacing: each row of the region copied from the input. */
  void
  DynamicThreadedGenerateData(const typename Superclass::OutputImageRegionType & outputRegionForThread) override;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  /** Per robot axis: the isotropic spacing, or the input's spacing along the image axis
   * nearest it (the assignment of image to robot axes closest to parallel). */
  template <typename TRobotFromImage>
  std::array<double, 3>
  GridSpacing(const TRobotFromImage & robotFromImage) const;

  /** The Robot grid: size, origin, spacing and direction into the arguments. */
  void
  RobotAxesGrid(const TransformType & robotFromImage, typename OutputImageType::SizeType & size, PointType & origin,
                typename OutputImageType::SpacingType & spacing, typename OutputImageType::DirectionType & axes);
  /** The Input grid: size, origin, spacing and direction into the arguments; m_Copy set. */
  void
  InputAxesGrid(const TransformType & robotFromImage, typename OutputImageType::SizeType & size, PointType & origin,
                typename OutputImageType::SpacingType & spacing, typename OutputImageType::DirectionType & axes);
  /** The linear part R of robot_from_image (a linear transform), checked to be a rotation. */
  vnl_matrix_fixed<double, 3, 3>
  RigidLinearPart(const TransformType & robotFromImage) const;
  /** The Input grid's cells [first, last] per image axis (of `step` input voxels) cut to the
   * clip box; throws if they do not overlap. */
  void
  ClipCells(const double step[3], IndexValueType first[3], IndexValueType last[3]) const;
  /** True if LinearThreadedGenerateData inlines the interpolation: ITK's own linear
   * interpolator, no extrapolator, arithmetic pixels. */
  bool
  InterpolatesInline() const;

  GridAxesEnum m_GridAxes = GridAxesEnum::Input;
  double       m_IsotropicSpacing = 0.0;
  bool         m_UseClipBox = false;
  PointType    m_ClipLower{}, m_ClipUpper{};
  // Set by GenerateOutputInformation: the output is the input's voxels from m_CopyStart on.
  bool                               m_Copy = false;
  typename InputImageType::IndexType m_CopyStart{};
};

/** The axis-aligned bounds (lower and upper corners) of `box` moved by `transform`: e.g. a
 * region of interest given in image (LPS) coordinates, in robot coordinates by
 * robot_from_image.
 * \ingroup CurveFiducialRegistration */
std::pair<cfr::Vector3, cfr::Vector3>
BoxInRobot(const cfr::OrientedBox & box, const cfr::RigidTransform & transform);

/** The box the pattern's fiducials occupy in robot coordinates (through robot_from_device),
 * each tube's radius and `margin` mm added on every side.
 * \ingroup CurveFiducialRegistration */
std::pair<cfr::Vector3, cfr::Vector3>
FrameBoxInRobot(const cfr::FiducialPattern & pattern, const cfr::RigidTransform & robotFromDevice,
                double margin = 10.0);

/** The most voxels ResampleIntoRobotFrameImageFilter's grid can have for `image`, whatever the
 * pose (so before the registration), at `isotropicSpacing` (0: the input's own) and clipped to
 * a box of `clipExtent` (mm along the robot's axes; infinite: not clipped). Input grid: along
 * each image axis its extent, or at most the box's diagonal and one voxel. Robot grid: along
 * each robot axis the input's footprint spans at most its diagonal, and at most the box's
 * extent; the input's spacings assigned to the robot axes in the way that gives the most voxels.
 * \ingroup CurveFiducialRegistration */
template <typename TImage>
double
MostRobotFrameGridVoxels(const TImage * image, ResampleIntoRobotFrameImageFilterEnums::GridAxes grid,
                         double isotropicSpacing, const std::array<double, 3> & clipExtent);

/** The filter run once, outside a pipeline: `image` put into robot coordinates through
 * `imageFromRobot` (e.g. CurveFiducialRegistrationFilter::GetTransform()) on the `grid` (by
 * default the input's own voxels), isotropic `spacing` (0: the input's own spacing, see
 * above), `defaultValue` outside the input. A new image: never sharing the input's buffer.
 * \ingroup CurveFiducialRegistration */
template <typename TImage>
typename TImage::Pointer
ResampleIntoRobotFrame(
  const TImage * image, const Transform<double, 3, 3> * imageFromRobot, double spacing = 0,
  typename TImage::PixelType                       defaultValue = 0,
  ResampleIntoRobotFrameImageFilterEnums::GridAxes grid = ResampleIntoRobotFrameImageFilterEnums::GridAxes::Input)
{
  auto resampler = ResampleIntoRobotFrameImageFilter<TImage>::New();
  resampler->SetInput(image);
  resampler->SetTransform(imageFromRobot);
  resampler->SetGridAxes(grid);
  resampler->SetIsotropicSpacing(spacing);
  resampler->SetDefaultPixelValue(defaultValue);
  resampler->Update();
  typename TImage::Pointer out = resampler->GetOutput();
  out->DisconnectPipeline();
  if (out->GetPixelContainer() == image->GetPixelContainer())
  {
    // The exact copy shares the input's buffer; a returned image is the caller's to change.
    auto pixels = TImage::PixelContainer::New();
    pixels->Reserve(out->GetPixelContainer()->Size(), false);
    std::copy_n(out->GetBufferPointer(), pixels->Size(), pixels->GetBufferPointer());
    out->SetPixelContainer(pixels);
  }
  return out;
}

} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkResampleIntoRobotFrameImageFilter.hxx"
#endif

#endif
