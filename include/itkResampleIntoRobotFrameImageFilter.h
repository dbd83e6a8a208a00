/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkResampleIntoRobotFrameImageFilter_h
#define itkResampleIntoRobotFrameImageFilter_h

#include "cfrFiducialPattern.h"
#include "cfrOrientedBox.h"
#include "itkResampleImageFilter.h"

#include <array>
#include <utility>

namespace itk
{
/** \class ResampleIntoRobotFrameImageFilter
 * \brief A ResampleImageFilter whose output grid lies along the robot's axes and covers the
 * whole input: the image as the robot sees it.
 *
 * Give it the registration's image_from_robot transform as ResampleImageFilter takes it
 * (SetTransformInput(registration->GetTransformOutput()), or SetTransform). The output grid:
 * identity direction (the robot's x, y, z); by default the input's own spacing, each robot
 * axis taking the spacing of the image axis nearest it (so about as many voxels per mm³ as
 * the input), or an isotropic SetIsotropicSpacing; origin and size chosen so that the grid
 * covers the robot-frame bounding box of the input's voxel corners (index ± 0.5), voxel
 * centres inside it — the input's footprint —, or only the part of it inside SetClipBox (a
 * box in robot coordinates: the frame's, FrameBoxInRobot, or a region of interest's,
 * BoxInRobot). The output pixel type is the input's unless TOutputImage says otherwise.
 * Linear interpolation; points outside the input get the DefaultPixelValue.
 *
 * The output can be computed and written slab by slab (WriteImageStreamed): memory then
 * holds the input and one slab, not the whole grid.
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

  /** The largest grid the filter builds (voxels): a finer one is refused at update. */
  static constexpr double MaximumNumberOfVoxels = 2.0e9;

  /** The output's isotropic spacing (mm); 0 (default): the input's spacing, per robot axis
   * that of the nearest image axis. */
  itkSetClampMacro(IsotropicSpacing, double, 0.0, NumericTraits<double>::max());
  itkGetConstMacro(IsotropicSpacing, double);

  /** Clip the grid to the box [lower, upper] in robot coordinates (mm); the grid covers the
   * part of the input's footprint inside it. Throws at update if they do not overlap. */
  void
  SetClipBox(const PointType & lower, const PointType & upper);
  void
  ClearClipBox();
  itkGetConstMacro(UseClipBox, bool);

protected:
  ResampleIntoRobotFrameImageFilter() = default;
  ~ResampleIntoRobotFrameImageFilter() override = default;

  void
  GenerateOutputInformation() override;
  /** With ITK's own linear interpolator and no extrapolator: the same values, bit for bit, as
   * ResampleImageFilter computes (the same continuous index per pixel, the same inside test,
   * the same clamped trilinear sums in the same order), but the stretch of each row outside
   * the input filled at once and the interpolation inlined. Otherwise the superclass's. */
  void
  LinearThreadedGenerateData(const typename Superclass::OutputImageRegionType & outputRegionForThread) override;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  /** Per robot axis: the isotropic spacing, or the input's spacing along the image axis
   * nearest it (the assignment of image to robot axes closest to parallel). */
  template <typename TRobotFromImage>
  std::array<double, 3>
  GridSpacing(const TRobotFromImage & robotFromImage) const;

  double    m_IsotropicSpacing = 0.0;
  bool      m_UseClipBox = false;
  PointType m_ClipLower{}, m_ClipUpper{};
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
FrameBoxInRobot(const cfr::FiducialPattern & pattern, const cfr::RigidTransform & robotFromDevice, double margin = 10.0);

/** The most voxels ResampleIntoRobotFrameImageFilter's grid can have for `image`, whatever the
 * pose (so before the registration): along each robot axis the input's footprint spans at most
 * its diagonal, and at most `clipExtent`'s entry (mm) when the grid is clipped to a box of
 * that size; at `isotropicSpacing`, or (0) the input's spacings assigned to the robot axes in
 * the way that gives the most voxels.
 * \ingroup CurveFiducialRegistration */
template <typename TImage>
double
MostRobotFrameGridVoxels(const TImage * image, double isotropicSpacing, const std::array<double, 3> & clipExtent);

/** The filter run once, outside a pipeline: `image` resampled into robot coordinates through
 * `imageFromRobot` (e.g. CurveFiducialRegistrationFilter::GetTransform()), isotropic
 * `spacing` (0: the input's own spacing, see above), `defaultValue` outside the input.
 * \ingroup CurveFiducialRegistration */
template <typename TImage>
typename TImage::Pointer
ResampleIntoRobotFrame(const TImage *                     image,
                       const Transform<double, 3, 3> *    imageFromRobot,
                       double                             spacing = 0,
                       typename TImage::PixelType         defaultValue = 0)
{
  auto resampler = ResampleIntoRobotFrameImageFilter<TImage>::New();
  resampler->SetInput(image);
  resampler->SetTransform(imageFromRobot);
  resampler->SetIsotropicSpacing(spacing);
  resampler->SetDefaultPixelValue(defaultValue);
  resampler->Update();
  typename TImage::Pointer out = resampler->GetOutput();
  out->DisconnectPipeline();
  return out;
}

} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkResampleIntoRobotFrameImageFilter.hxx"
#endif

#endif
