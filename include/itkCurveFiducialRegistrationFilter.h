/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialRegistrationFilter_h
#define itkCurveFiducialRegistrationFilter_h

#include "cfrOrientationChoice.h"
#include "cfrPoseSolver.h"
#include "itkFiducialCandidateSet.h"

#include "itkDataObjectDecorator.h"
#include "itkProcessObject.h"
#include "itkVersorRigid3DTransform.h"

namespace itk
{
/** \class CurveFiducialRegistrationException
 * \brief Thrown by CurveFiducialRegistrationFilter when it has no pose to output: no
 * candidates, the solver refused the data, or it found no pose (Failed, UnderDetermined, NoFrame,
 * PatternMismatch, BudgetSpent: GetStatus says which).
 * GetStatus() says which, as the filter's GetResult() does.
 * \ingroup CurveFiducialRegistration
 */
class CurveFiducialRegistrationException : public ExceptionObject
{
public:
  CurveFiducialRegistrationException(const char * file, unsigned int line, const std::string & description,
                                     cfr::PoseStatus status)
    : ExceptionObject(file, line, description, "CurveFiducialRegistrationFilter")
    , m_Status(status)
  {}
  const char *
  GetNameOfClass() const override
  {
    return "CurveFiducialRegistrationException";
  }
  cfr::PoseStatus
  GetStatus() const
  {
    return m_Status;
  }

private:
  cfr::PoseStatus m_Status;
};

/** \class CurveFiducialRegistrationFilter
 * \brief Registers an image to the robot from the fiducial candidates found in it.
 *
 * Takes a FiducialCandidateSet (from FiducialCandidateDetector, or built from measured
 * points with FiducialCandidateSet::SetObservations) and a fiducial pattern, runs
 * cfr::SolvePose (the robust solver by default: no labels, no start) and outputs the pose
 * as a DataObjectDecorator<Transform<double, 3, 3>> holding a VersorRigid3DTransform<double>
 * in the **image_from_robot** direction: it maps a point of the robot frame to the image
 * point where it lies, which is what ResampleImageFilter takes
 * (`resampler->SetTransformInput(registration->GetTransformOutput())`: output grid in robot
 * coordinates, and the registration runs when the resampler's output is updated) and what
 * 3D Slicer reads from an ITK transform file. The solver's own result is device_from_image
 * (x_device = R y_image + b);
 *   image_from_robot = image_from_device ∘ device_from_robot,
 * with device_from_robot the inverse of the optional calibration SetRobotFromDevice
 * (identity by default: then the robot frame is the device frame).
 *
 * What the filter decides around the solver, so that every user of it gets the same:
 * - The paper's algorithms are local and need a start (SetChooseStartingPoint, on by
 *   default): Horn on the given labels when every point carries one, else the robust
 *   solver's labels and pose; when the labelled start fails, once more from the robust start.
 * - A symmetric frame's ambiguity is resolved by SetOrientationHint (cfr::ChooseOrientation).
 *
 * GetResult() gives everything the solver said: status, per-slice labels, residuals and
 * status, covariance of the pose, estimated noise and predicted TRE (at
 * SolverOptions::targets, device frame), the verdict (cfr::Verdict), the scale check and what
 * the search did. The update throws CurveFiducialRegistrationException when no pose was found
 * (no candidates, Failed, UnderDetermined, NoFrame, PatternMismatch, BudgetSpent, the solver
 * refused the data); then the output holds no transform. With Ambiguous or NotConverged the
 * best pose is output and the status says so: check it before trusting the transform.
 * \ingroup CurveFiducialRegistration
 */
class CurveFiducialRegistrationFilter : public ProcessObject
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(CurveFiducialRegistrationFilter);

  using Self = CurveFiducialRegistrationFilter;
  using Superclass = ProcessObject;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkNewMacro(Self);
  itkTypeMacro(CurveFiducialRegistrationFilter, ProcessObject);

  /** The transform the output holds. */
  using TransformType = VersorRigid3DTransform<double>;
  /** The output's type: what ResampleImageFilter::SetTransformInput takes. */
  using TransformBaseType = Transform<double, 3, 3>;
  using DecoratedTransformType = DataObjectDecorator<TransformBaseType>;

  void
  SetCandidates(const FiducialCandidateSet * candidates);
  const FiducialCandidateSet *
  GetCandidates() const;

  void
  SetPattern(const cfr::FiducialPattern & pattern);
  const cfr::FiducialPattern &
  GetPattern() const
  {
    return m_Pattern;
  }

  void
  SetSolverOptions(const cfr::SolverOptions & options);
  const cfr::SolverOptions &
  GetSolverOptions() const
  {
    return m_SolverOptions;
  }

  /** Points (device frame) where GetResult() predicts the target registration error: the
   * same as SolverOptions::targets. */
  void
  SetTargets(const std::vector<cfr::Vector3> & deviceTargets);
  const std::vector<cfr::Vector3> &
  GetTargets() const
  {
    return m_SolverOptions.targets;
  }

  /** The centroid noise the image's sampling allows (mm per in-plane axis; see
   * ExpectedCentroidNoise): the verdict's expectation when SolverOptions::expectedNoiseSigma is
   * 0. CurveFiducialImageRegistrationFilter sets it from its image; 0 (default): unknown. */
  itkSetMacro(ExpectedNoiseSigma, double);
  itkGetConstMacro(ExpectedNoiseSigma, double);

  /** On (default): the paper's algorithms start from the data (see the class description);
   * off: SolverOptions::start as given, and no second attempt. */
  itkSetMacro(ChooseStartingPoint, bool);
  itkGetConstMacro(ChooseStartingPoint, bool);
  itkBooleanMacro(ChooseStartingPoint);

  /** The calibration robot_from_device (x_robot = R x_device + b). Optional. */
  void
  SetRobotFromDevice(const cfr::RigidTransform & robotFromDevice);
  const cfr::RigidTransform &
  GetRobotFromDevice() const
  {
    return m_RobotFromDevice;
  }

  /** Resolves the ambiguity of a symmetric pattern (z001 maps onto itself under a 180° turn
   * about its y axis): when the solver finds several poses that explain the data equally
   * well, the one that turns `deviceAxis` (device frame) toward `imageDirection` (image LPS)
   * is kept, refined and reported Converged (cfr::ChooseOrientation). For the Z-frame the
   * convention of 3D Slicer's ZFrame tool is the frame's +z toward the patient's head:
   * SetOrientationHint({0, 0, 1}, {0, 0, 1}) (superior is +z in LPS). */
  void
  SetOrientationHint(const cfr::Vector3 & deviceAxis, const cfr::Vector3 & imageDirection);
  /** One more hint the pose kept must meet as well (after SetOrientationHint, or as the first):
   * a frame with more than a half turn of symmetry (BRW) needs its axis and which way one of its
   * plates faces. */
  void
  AddOrientationHint(const cfr::Vector3 & deviceAxis, const cfr::Vector3 & imageDirection);
  void
  ClearOrientationHint();
  bool
  GetUseOrientationHint() const
  {
    return m_UseOrientationHint;
  }
  const cfr::Vector3 &
  GetHintDeviceAxis() const
  {
    return m_HintDeviceAxis;
  }
  const cfr::Vector3 &
  GetHintImageDirection() const
  {
    return m_HintImageDirection;
  }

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
  GetInverseTransform() const;

  const cfr::PoseResult &
  GetResult() const
  {
    return m_Result;
  }
  cfr::RigidTransform
  GetDeviceFromImage() const
  {
    return m_Result.deviceFromImage;
  }
  cfr::RigidTransform
  GetImageFromDevice() const
  {
    return m_Result.deviceFromImage.Inverse();
  }
  cfr::RigidTransform
  GetImageFromRobot() const
  {
    return m_Result.deviceFromImage.Inverse() * m_RobotFromDevice.Inverse();
  }
  cfr::RigidTransform
  GetRobotFromImage() const
  {
    return m_RobotFromDevice * m_Result.deviceFromImage;
  }

  using DataObjectPointerArraySizeType = ProcessObject::DataObjectPointerArraySizeType;
  using Superclass::MakeOutput;
  DataObject::Pointer
  MakeOutput(DataObjectPointerArraySizeType idx) override;

protected:
  CurveFiducialRegistrationFilter();
  ~CurveFiducialRegistrationFilter() override = default;
  void
  GenerateOutputInformation() override;
  void
  GenerateData() override;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  /** The solver options of this run: the start chosen from the data when asked. */
  cfr::SolverOptions
  OptionsFor(const std::vector<cfr::SliceObservation> & observations) const;
  /** cfr::SolvePose, and once more from the robust start when a labelled start failed. */
  cfr::PoseResult
  Solve(const std::vector<cfr::SliceObservation> & observations, cfr::SolverOptions & options) const;
  [[noreturn]] void
  Refuse(cfr::PoseStatus status, const std::string & message);

  cfr::FiducialPattern              m_Pattern = cfr::FiducialPattern::Paper();
  cfr::SolverOptions                m_SolverOptions;
  bool                              m_ChooseStartingPoint = true;
  double                            m_ExpectedNoiseSigma = 0.0;
  cfr::RigidTransform               m_RobotFromDevice;
  bool                              m_UseOrientationHint = false;
  cfr::Vector3                      m_HintDeviceAxis = cfr::Vector3::UnitZ();
  cfr::Vector3                      m_HintImageDirection = cfr::Vector3::UnitZ();
  std::vector<cfr::OrientationHint> m_FurtherHints;
  cfr::PoseResult                   m_Result;
};

} // namespace itk

#endif
