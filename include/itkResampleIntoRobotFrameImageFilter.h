/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkResampleIntoRobotFrameImageFilter_h
#define itkResampleIntoRobotFrameImageFilter_h

#include "itkResampleImageFilter.h"

namespace itk
{
/** \class ResampleIntoRobotFrameImageFilter
 * \brief A ResampleImageFilter whose output grid lies along the robot's axes and covers the
 * whole input: the image as the robot sees it.
 *
 * Give it the registration's image_from_robot transform as ResampleImageFilter takes it
 * (SetTransformInput(registration->GetTransformOutput()), or SetTransform). The output grid:
 * identity direction (the robot's x, y, z), isotropic spacing SetIsotropicSpacing (0, the
 * default: the input's smallest spacing), origin and size chosen so that the grid covers the
 * robot-frame bounding box of the input's voxel corners (index ± 0.5), voxel centres inside
 * it. Linear interpolation; points outside the input get the DefaultPixelValue.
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

  /** The output's isotropic spacing (mm); 0: the input's smallest spacing. */
  itkSetClampMacro(IsotropicSpacing, double, 0.0, NumericTraits<double>::max());
  itkGetConstMacro(IsotropicSpacing, double);

protected:
  ResampleIntoRobotFrameImageFilter() = default;
  ~ResampleIntoRobotFrameImageFilter() override = default;

  void
  GenerateOutputInformation() override;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  double m_IsotropicSpacing = 0.0;
};

/** The filter run once, outside a pipeline: `image` resampled into robot coordinates through
 * `imageFromRobot` (e.g. CurveFiducialRegistrationFilter::GetTransform()), isotropic
 * `spacing` (0: the input's smallest), `defaultValue` outside the input.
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
