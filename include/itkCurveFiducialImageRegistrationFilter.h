/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialImageRegistrationFilter_h
#define itkCurveFiducialImageRegistrationFilter_h

#include "cfrCrossingBias.h"
#include "itkCrossingBiasCorrection.h"
#include "itkCurveFiducialRegistrationFilter.h"
#include "itkFiducialCandidateDetector.h"
#include "itkFiducialCandidateSource.h"
#include "itkSliceGeometry.h"

#include "itkProcessObject.h"

namespace itk
{
/** \class CurveFiducialImageRegistrationFilter
 * \brief Image in, image_from_robot out: finds a frame's fiducials in an image and registers
 * the image to the robot through them. The filter to drop in between a reader and
 * ResampleImageFilter.
 *
 * A composite filter: its mini-pipeline is a FiducialCandidateSource (the cross-sections,
 * slice by slice: FiducialCandidateDetector unless SetCandidateSource or the object factory
 * gives another) and
 * CurveFiducialRegistrationFilter (the pose from them); see those classes for what each does
 * and its limits. Between them, when the image carries each slice's own plane
 * (ReadCurveFiducialImage attaches them for a DICOM series: AttachedSlicePlanes), every slice's
 * candidates move onto their slice's plane, so that gaps, uneven steps and gantry tilt are exact.
 * After the first pose, candidates are corrected for the bias of merged blobs and of curved tubes
 * in a slab (SetCorrectCrossingBias, on by default) and solved again.
 * Its output is the registration filter's:
 * a DataObjectDecorator<Transform<double, 3, 3>> holding a VersorRigid3DTransform<double>,
 * **image_from_robot**, what ResampleImageFilter::SetTransformInput takes:
 *
 *     registration->SetInput(reader->GetOutput());
 *     resampler->SetInput(reader->GetOutput());
 *     resampler->SetTransformInput(registration->GetTransformOutput());
 *     writer->SetInput(resampler->GetOutput());
 *     writer->Update(); // reads, detects, registers, resamples, writes
 *
 * Every parameter of the two stages is a member here whose setter calls Modified(): a second
 * Update() with nothing changed does nothing; a changed input or parameter runs again, and
 * only what it concerns (a new orientation hint re-solves, it does not re-detect). Progress:
 * detection counts for 90% of the ProgressEvent, registration for 10%.
 *
 * After Update: GetCandidates() (for reports and the QC picture), GetResult() (the solver's
 * cfr::PoseResult: status, labels, residuals, covariance, predicted TRE), GetTransform() and
 * the transforms in every direction. The update throws CurveFiducialRegistrationException when
 * there is no pose (no candidates, Failed, UnderDetermined) and ExceptionObject when detection
 * fails; an Ambiguous or NotConverged pose is output with its status: check it.
 * \ingroup CurveFiducialRegistration
 */
template <typename TInputImage>
class ITK_TEMPLATE_EXPORT CurveFiducialImageRegistrationFilter : public ProcessObject
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(CurveFiducialImageRegistrationFilter);

  using Self = CurveFiducialImageRegistrationFilter;
  using Superclass = ProcessObject;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkNewMacro(Self);
  itkTypeMacro(CurveFiducialImageRegistrationFilter, ProcessObject);

  using InputImageType = TInputImage;
  using CandidateSourceType = FiducialCandidateSource<TInputImage>;
  using DetectorType = FiducialCandidateDetector<TInputImage>;
  using RegistrationType = CurveFiducialRegistrationFilter;
  using MaskImageType = typename CandidateSourceType::MaskImageType;
  using TransformType = RegistrationType::TransformType;
  using TransformBaseType = RegistrationType::TransformBaseType;
  using DecoratedTransformType = RegistrationType::DecoratedTransformType;

  void
  SetInput(const InputImageType * image);
  const InputImageType *
  GetInput() const;

  /** Optional: candidates whose centroid falls where the mask is zero are dropped. */
  itkSetInputMacro(MaskImage, MaskImageType);
  itkGetInputMacro(MaskImage, MaskImageType);

  /** The fiducial pattern: the detector's tube diameter and the registration's model. */
  void
  SetPattern(const cfr::FiducialPattern & pattern);
  const cfr::FiducialPattern &
  GetPattern() const
  {
    return m_Registration->GetPattern();
  }

  // Detection (the candidate source).

  /** The detection stage. The default: the override of FiducialCandidateSource<TInputImage>
   * registered with ITK's object factory (itk::ObjectFactoryBase::RegisterFactory) when the
   * filter is made, if any, else a FiducialCandidateDetector. A source given here takes this
   * filter's detection settings — the pattern's tube diameter, the region of interest, the
   * slice thickness, the maximum tilt — as they are when it is set, and every later change of
   * them; its own settings are set on it. Null is refused. */
  void
  SetCandidateSource(CandidateSourceType * source);
  CandidateSourceType *
  GetCandidateSource()
  {
    return m_CandidateSource;
  }
  const CandidateSourceType *
  GetCandidateSource() const
  {
    return m_CandidateSource;
  }

  /** Optional physical box (LPS, mm), of any orientation (a rotated 3D Slicer ROI);
   * candidates outside it are dropped. */
  void
  SetRegionOfInterest(const cfr::OrientedBox & box);
  /** The same for the axis-aligned box between two corners. */
  void
  SetRegionOfInterest(const cfr::Vector3 & lowerCorner, const cfr::Vector3 & upperCorner);
  void
  ClearRegionOfInterest();
  bool
  GetUseRegionOfInterest() const
  {
    return m_UseRegionOfInterest;
  }
  const cfr::OrientedBox &
  GetRegionOfInterest() const
  {
    return m_Region;
  }
  /** Slice thickness (mm); 0 (default): from the image (FiducialCandidateSource). */
  void
  SetSliceThickness(double thickness);
  double
  GetSliceThickness() const
  {
    return m_CandidateSource->GetSliceThickness();
  }
  /** The largest angle (degrees) between a tube and the slice normal the shape limits allow. */
  void
  SetMaximumTilt(double degrees);
  double
  GetMaximumTilt() const
  {
    return m_CandidateSource->GetMaximumTilt();
  }

  // Registration (CurveFiducialRegistrationFilter).

  void
  SetSolverOptions(const cfr::SolverOptions & options);
  const cfr::SolverOptions &
  GetSolverOptions() const
  {
    return m_Registration->GetSolverOptions();
  }
  /** Points (device frame) where GetResult() predicts the target registration error. */
  void
  SetTargets(const std::vector<cfr::Vector3> & deviceTargets);
  const std::vector<cfr::Vector3> &
  GetTargets() const
  {
    return m_Registration->GetTargets();
  }
  void
  SetChooseStartingPoint(bool choose);
  bool
  GetChooseStartingPoint() const
  {
    return m_Registration->GetChooseStartingPoint();
  }
  itkBooleanMacro(ChooseStartingPoint);
  /** The calibration robot_from_device (x_robot = R x_device + b). Optional. */
  void
  SetRobotFromDevice(const cfr::RigidTransform & robotFromDevice);
  const cfr::RigidTransform &
  GetRobotFromDevice() const
  {
    return m_Registration->GetRobotFromDevice();
  }
  /** Which way a symmetric frame faces (CurveFiducialRegistrationFilter::SetOrientationHint). */
  void
  SetOrientationHint(const cfr::Vector3 & deviceAxis, const cfr::Vector3 & imageDirection);
  /** One more hint (CurveFiducialRegistrationFilter::AddOrientationHint). */
  void
  AddOrientationHint(const cfr::Vector3 & deviceAxis, const cfr::Vector3 & imageDirection);
  void
  ClearOrientationHint();
  bool
  GetUseOrientationHint() const
  {
    return m_Registration->GetUseOrientationHint();
  }

  /** Correct the candidates' bias before a second solve (on by default). At the first pose:
   * a candidate whose cross-section touches another fiducial's (a merged blob, whose centroid
   * lies between the two) is left out (ApplyCrossingBiasCorrection); every labelled candidate
   * is moved by minus the offset of a curved tube's centroid in a slab of the slice thickness
   * (GetSliceThickness, else the image's) from its crossing (cfr::CrossingCentroidOffset); the
   * pose is solved again from them. If the second solve finds no pose (the verdict may take a
   * track's left-out blobs for missed crossings) the first stands (GetCorrectedCandidates null).
   * Lines have no offset: a frame of lines apart from each other is solved once, as without it.
   * docs/crossing-bias.md has the figures. */
  void
  SetCorrectCrossingBias(bool correct);
  bool
  GetCorrectCrossingBias() const
  {
    return m_CorrectCrossingBias;
  }
  itkBooleanMacro(CorrectCrossingBias);
  /** The offsets the last update subtracted (empty with the correction off or no pose). */
  const cfr::CrossingBiasCorrection &
  GetCrossingBiasCorrection() const
  {
    return m_CrossingBias;
  }
  /** The candidates the second solve was given (GetCandidates moved by the
   * offsets, the crowded ones left out); null when nothing was moved or crowded, or the first pose stands. */
  const FiducialCandidateSet *
  GetCorrectedCandidates() const
  {
    return m_CorrectedCandidates;
  }

  // Outputs.

  /** image_from_robot, decorated: the pipeline output. */
  DecoratedTransformType *
  GetTransformOutput();
  const DecoratedTransformType *
  GetTransformOutput() const;
  /** image_from_robot; null after a failed update. */
  const TransformType *
  GetTransform() const;
  /** robot_from_image (a new transform each call). */
  TransformType::Pointer
  GetInverseTransform() const
  {
    return m_Registration->GetInverseTransform();
  }
  /** Detection slice by slice, for an input whose pixels are not in memory (a DICOM series
   * decoded one slice at a time: StreamDicomSeriesPixels): the input gives the grid and the
   * meta-data; its buffer need not be allocated. After SetInput and the detection settings,
   * BeginSlices(); AddSlice(k, pixels) once for each slice, from any thread (the candidate
   * source's, FiducialCandidateSource::AddSlice); then the next Update() solves from those slices'
   * candidates instead of detecting in the input — the same candidates, so the same pose. */
  void
  BeginSlices();
  void
  AddSlice(IndexValueType k, const typename InputImageType::PixelType * pixels)
  {
    m_CandidateSource->AddSlice(k, pixels);
  }

  /** The candidates the source found in the last update. */
  const FiducialCandidateSet *
  GetCandidates() const
  {
    return m_StreamedCandidates ? m_StreamedCandidates.GetPointer() : m_CandidateSource->GetOutput();
  }
  const cfr::PoseResult &
  GetResult() const
  {
    return m_Registration->GetResult();
  }
  cfr::RigidTransform
  GetDeviceFromImage() const
  {
    return m_Registration->GetDeviceFromImage();
  }
  cfr::RigidTransform
  GetImageFromDevice() const
  {
    return m_Registration->GetImageFromDevice();
  }
  cfr::RigidTransform
  GetImageFromRobot() const
  {
    return m_Registration->GetImageFromRobot();
  }
  cfr::RigidTransform
  GetRobotFromImage() const
  {
    return m_Registration->GetRobotFromImage();
  }

  using DataObjectPointerArraySizeType = ProcessObject::DataObjectPointerArraySizeType;
  using Superclass::MakeOutput;
  DataObject::Pointer
  MakeOutput(DataObjectPointerArraySizeType idx) override;

  /** The latest of this filter's and its candidate source's modification times: a setting
   * changed on the source runs the filter again. */
  ModifiedTimeType
  GetMTime() const override;

protected:
  CurveFiducialImageRegistrationFilter();
  ~CurveFiducialImageRegistrationFilter() override = default;
  void
  GenerateOutputInformation() override;
  void
  GenerateData() override;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  /** The crossing-bias step: offsets at the first pose, moved candidates, the second solve. */
  void
  SolveWithCrossingBiasCorrected(FiducialCandidateSet & candidates);

  /** The object factory's FiducialCandidateSource, else the detector. */
  static typename CandidateSourceType::Pointer
  DefaultCandidateSource();

  typename CandidateSourceType::Pointer m_CandidateSource;
  RegistrationType::Pointer             m_Registration;
  bool                                  m_UseRegionOfInterest = false;
  cfr::OrientedBox                      m_Region;
  bool                          m_Streaming = false; // BeginSlices called, the next update solves from its slices
  FiducialCandidateSet::Pointer m_StreamedCandidates;
  bool                          m_CorrectCrossingBias = true;
  cfr::CrossingBiasCorrection   m_CrossingBias;
  FiducialCandidateSet::Pointer m_CorrectedCandidates;
};

} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkCurveFiducialImageRegistrationFilter.hxx"
#endif

#endif
