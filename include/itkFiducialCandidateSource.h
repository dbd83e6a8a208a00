/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkFiducialCandidateSource_h
#define itkFiducialCandidateSource_h

#include "cfrFiducialPattern.h"
#include "cfrOrientedBox.h"
#include "itkFiducialCandidateSet.h"

#include "itkImage.h"
#include "itkProcessObject.h"

namespace itk
{
/** \class FiducialCandidateSource
 * \brief What finds the fiducials' cross-sections of a 3D image, slice by slice (index axis 2),
 * as a FiducialCandidateSet: the detection stage CurveFiducialImageRegistrationFilter runs
 * (SetCandidateSource; FiducialCandidateDetector by default).
 *
 * The settings every source takes (each one uses those that apply to it):
 * - the input image: the grid (regions, origin, spacing, direction, meta-data dictionary) and,
 *   for Update(), the pixels; when streaming, its buffer need not be allocated;
 * - the tube diameter (SetTubeDiameter, or SetPattern);
 * - an optional physical region of interest and mask image: a candidate is output only if its
 *   centroid lies in both (InsideRegionAndMask);
 * - the slice thickness (0: from the image, EffectiveSliceThickness) and the largest tilt of a
 *   tube to the slice normal, for the sources whose size and shape limits depend on them.
 *
 * The streaming contract, for pixels that never form a volume (a DICOM series decoded one
 * slice at a time: StreamDicomSeriesPixels): BeginSlices() after the settings; then
 * AddSlice(k, pixels) once for each slice index k of the input's buffered region, in any order
 * and from any thread (an implementation makes concurrent calls safe), with the slice's whole
 * rows in the input's pixel type; EndSlices() returns one FiducialCandidateSlice per slice of
 * the region, in slice order, each with its plane and its candidates. The pipeline output is
 * not touched.
 *
 * Update() on a whole image gives the same candidates: GenerateData feeds the image's slices,
 * in parallel, through that same contract, and moves the result into the output. An
 * implementation provides the three streaming steps (and PrintSelf); it may override
 * GenerateData when it has a whole-volume path of its own that gives the same slices.
 * \ingroup CurveFiducialRegistration
 */
template <typename TInputImage>
class ITK_TEMPLATE_EXPORT FiducialCandidateSource : public ProcessObject
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(FiducialCandidateSource);

  using Self = FiducialCandidateSource;
  using Superclass = ProcessObject;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkTypeMacro(FiducialCandidateSource, ProcessObject);

  static constexpr unsigned int ImageDimension = TInputImage::ImageDimension;
  static_assert(ImageDimension == 3, "a FiducialCandidateSource works on 3D images");

  using InputImageType = TInputImage;
  using InputPixelType = typename TInputImage::PixelType;
  using MaskImageType = Image<unsigned char, 3>;
  using OutputType = FiducialCandidateSet;

  void
  SetInput(const InputImageType * image);
  const InputImageType *
  GetInput() const;

  /** Optional: candidates whose centroid falls where the mask is zero are dropped. */
  itkSetInputMacro(MaskImage, MaskImageType);
  itkGetInputMacro(MaskImage, MaskImageType);

  /** Optional physical box (LPS, mm), of any orientation (a rotated 3D Slicer ROI); candidates
   * outside it are dropped. */
  void
  SetRegionOfInterest(const cfr::OrientedBox & box);
  /** The same for the axis-aligned box between two corners. */
  void
  SetRegionOfInterest(const cfr::Vector3 & lowerCorner, const cfr::Vector3 & upperCorner);
  void
  ClearRegionOfInterest();
  itkGetConstMacro(UseRegionOfInterest, bool);
  const cfr::OrientedBox &
  GetRegionOfInterest() const
  {
    return m_Region;
  }

  /** The fiducial tubes' outer diameter (mm). */
  itkSetMacro(TubeDiameter, double);
  itkGetConstMacro(TubeDiameter, double);
  /** Takes the tube diameter from the pattern; a source that needs more of the pattern
   * overrides this. */
  virtual void
  SetPattern(const cfr::FiducialPattern & pattern)
  {
    this->SetTubeDiameter(pattern.GetTubeDiameter());
  }

  /** Slice thickness (mm); 0 (default): Slice Thickness (0018|0050) from the image's
   * meta-data dictionary if there, else the spacing along index axis 2. */
  itkSetMacro(SliceThickness, double);
  itkGetConstMacro(SliceThickness, double);

  /** The largest angle (degrees) between a tube and the slice normal the shape limits allow. */
  itkSetClampMacro(MaximumTilt, double, 0.0, 80.0);
  itkGetConstMacro(MaximumTilt, double);

  OutputType *
  GetOutput();
  const OutputType *
  GetOutput() const;

  /** The streaming contract (see the class documentation). */
  virtual void
  BeginSlices() = 0;
  virtual void
  AddSlice(IndexValueType k, const InputPixelType * pixels) = 0;
  virtual FiducialCandidateSet::Pointer
  EndSlices() = 0;

  using DataObjectPointerArraySizeType = ProcessObject::DataObjectPointerArraySizeType;
  using Superclass::MakeOutput;
  DataObject::Pointer
  MakeOutput(DataObjectPointerArraySizeType idx) override;

protected:
  FiducialCandidateSource();
  ~FiducialCandidateSource() override = default;
  /** The input's slices through BeginSlices, AddSlice (in parallel) and EndSlices. */
  void
  GenerateData() override;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

  /** The slice thickness: SetSliceThickness, else Slice Thickness (0018|0050), else the spacing. */
  double
  EffectiveSliceThickness() const;
  /** Whether a candidate at `position` (LPS, mm) is in the region of interest and the mask. */
  bool
  InsideRegionAndMask(const cfr::Vector3 & position) const;

private:
  double           m_TubeDiameter = 0.0;
  double           m_SliceThickness = 0.0;
  double           m_MaximumTilt = 60.0;
  bool             m_UseRegionOfInterest = false;
  cfr::OrientedBox m_Region;
};

} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkFiducialCandidateSource.hxx"
#endif

#endif
