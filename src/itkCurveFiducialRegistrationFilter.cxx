/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialRegistrationFilter.h"

#include "cfrOrientationChoice.h"

#include "itkCurveFiducialTransformFile.h"

#include <sstream>

namespace itk
{
namespace
{
// The statuses with a pose to output (the caller judges Ambiguous and NotConverged by the status).
bool
Posed(cfr::PoseStatus status)
{
  return status == cfr::PoseStatus::Converged || status == cfr::PoseStatus::Ambiguous ||
         status == cfr::PoseStatus::NotConverged;
}
} // namespace

CurveFiducialRegistrationFilter::CurveFiducialRegistrationFilter()
{
  this->SetNumberOfRequiredInputs(1);
  this->SetNumberOfRequiredOutputs(1);
  this->SetNthOutput(0, this->MakeOutput(0));
}

void
CurveFiducialRegistrationFilter::SetCandidates(const FiducialCandidateSet * candidates)
{
  this->SetNthInput(0, const_cast<FiducialCandidateSet *>(candidates));
}

const FiducialCandidateSet *
CurveFiducialRegistrationFilter::GetCandidates() const
{
  return dynamic_cast<const FiducialCandidateSet *>(this->GetPrimaryInput());
}

void
CurveFiducialRegistrationFilter::SetPattern(const cfr::FiducialPattern & pattern)
{
  m_Pattern = pattern;
  this->Modified();
}

void
CurveFiducialRegistrationFilter::SetSolverOptions(const cfr::SolverOptions & options)
{
  m_SolverOptions = options;
  this->Modified();
}

void
CurveFiducialRegistrationFilter::SetTargets(const std::vector<cfr::Vector3> & deviceTargets)
{
  m_SolverOptions.targets = deviceTargets;
  this->Modified();
}

void
CurveFiducialRegistrationFilter::SetRobotFromDevice(const cfr::RigidTransform & robotFromDevice)
{
  m_RobotFromDevice = robotFromDevice;
  this->Modified();
}

void
CurveFiducialRegistrationFilter::SetOrientationHint(const cfr::Vector3 & deviceAxis,
                                                    const cfr::Vector3 & imageDirection)
{
  if (!(deviceAxis.norm() > 0 && imageDirection.norm() > 0))
  {
    itkExceptionMacro("SetOrientationHint: both directions must be non-zero vectors");
  }
  m_HintDeviceAxis = deviceAxis.normalized();
  m_HintImageDirection = imageDirection.normalized();
  m_FurtherHints.clear();
  m_UseOrientationHint = true;
  this->Modified();
}

void
CurveFiducialRegistrationFilter::AddOrientationHint(const cfr::Vector3 & deviceAxis,
                                                    const cfr::Vector3 & imageDirection)
{
  if (!m_UseOrientationHint)
  {
    this->SetOrientationHint(deviceAxis, imageDirection);
    return;
  }
  if (!(deviceAxis.norm() > 0 && imageDirection.norm() > 0))
  {
    itkExceptionMacro("AddOrientationHint: both directions must be non-zero vectors");
  }
  m_FurtherHints.push_back({ deviceAxis.normalized(), imageDirection.normalized() });
  this->Modified();
}

void
CurveFiducialRegistrationFilter::ClearOrientationHint()
{
  m_UseOrientationHint = false;
  m_FurtherHints.clear();
  this->Modified();
}

DataObject::Pointer
CurveFiducialRegistrationFilter::MakeOutput(DataObjectPointerArraySizeType)
{
  auto decorated = DecoratedTransformType::New();
  decorated->Set(TransformType::New());
  return decorated.GetPointer();
}

auto
CurveFiducialRegistrationFilter::GetTransformOutput() -> DecoratedTransformType *
{
  return static_cast<DecoratedTransformType *>(this->ProcessObject::GetOutput(0));
}

auto
CurveFiducialRegistrationFilter::GetTransformOutput() const -> const DecoratedTransformType *
{
  return static_cast<const DecoratedTransformType *>(this->ProcessObject::GetOutput(0));
}

auto
CurveFiducialRegistrationFilter::GetTransform() const -> const TransformType *
{
  return dynamic_cast<const TransformType *>(this->GetTransformOutput()->Get());
}

auto
CurveFiducialRegistrationFilter::GetInverseTransform() const -> TransformType::Pointer
{
  return MakeRigidTransform(this->GetRobotFromImage());
}

void
CurveFiducialRegistrationFilter::GenerateOutputInformation()
{
  Superclass::GenerateOutputInformation();
  // A failed update leaves the output empty; downstream filters (ResampleImageFilter) look at
  // the transform before it is regenerated, so they find a placeholder, as before the first update.
  if (!this->GetTransformOutput()->Get())
  {
    this->GetTransformOutput()->Set(TransformType::New());
  }
}

cfr::SolverOptions
CurveFiducialRegistrationFilter::OptionsFor(const std::vector<cfr::SliceObservation> & observations) const
{
  cfr::SolverOptions options = m_SolverOptions;
  if (!(options.expectedNoiseSigma > 0))
  {
    options.expectedNoiseSigma = m_ExpectedNoiseSigma;
  }
  if (m_ChooseStartingPoint && options.algorithm != cfr::Algorithm::Robust)
  {
    // With every point labelled the paper's iterations start from Horn; else the robust solver labels them.
    bool allLabelled = true;
    for (const cfr::SliceObservation & s : observations)
    {
      for (const cfr::ObservedPoint & p : s.points)
      {
        allLabelled = allLabelled && p.label >= 0;
      }
    }
    options.start = allLabelled ? cfr::StartingPoint::MidLengthHorn : cfr::StartingPoint::Robust;
  }
  return options;
}

cfr::PoseResult
CurveFiducialRegistrationFilter::Solve(const std::vector<cfr::SliceObservation> & observations,
                                       cfr::SolverOptions &                       options) const
{
  cfr::PoseResult result = cfr::SolvePose(m_Pattern, observations, options);
  // The paper's iterations are local: when the Horn start on the given labels fails, start from the robust solver.
  if (m_ChooseStartingPoint && !result.Succeeded() && options.start == cfr::StartingPoint::MidLengthHorn)
  {
    options.start = cfr::StartingPoint::Robust;
    const std::string first = result.message;
    result = cfr::SolvePose(m_Pattern, observations, options);
    result.message = "from the robust start (the start on the given labels failed: " + first + ")" +
                     (result.message.empty() ? std::string() : "; " + result.message);
  }
  return result;
}

void
CurveFiducialRegistrationFilter::Refuse(cfr::PoseStatus status, const std::string & message)
{
  m_Result.status = status;
  throw CurveFiducialRegistrationException(__FILE__, __LINE__, message, status);
}

void
CurveFiducialRegistrationFilter::GenerateData()
{
  const FiducialCandidateSet * candidates = this->GetCandidates();
  m_Pattern.Validate("CurveFiducialRegistrationFilter pattern \"" + m_Pattern.GetName() + "\"");
  const std::vector<cfr::SliceObservation> observations = candidates->ToObservations();
  if (candidates->GetNumberOfCandidates() == 0)
  {
    m_Result = cfr::PoseResult();
    m_Result.message = "no fiducial candidates in " + std::to_string(observations.size()) + " slices";
    Refuse(cfr::PoseStatus::UnderDetermined, m_Result.message);
  }
  cfr::SolverOptions options = this->OptionsFor(observations);
  try
  {
    m_Result = this->Solve(observations, options);
  }
  catch (const std::exception & e)
  {
    m_Result = cfr::PoseResult();
    m_Result.message = std::string("the solver refused the data: ") + e.what();
    Refuse(cfr::PoseStatus::Failed, m_Result.message);
  }
  const auto refuseUnposed = [&]() {
    if (!Posed(m_Result.status))
    {
      std::ostringstream message;
      message << "no pose found with pattern \"" << m_Pattern.GetName() << "\" from "
              << candidates->GetNumberOfCandidates() << " candidates in " << observations.size() << " slices ("
              << cfr::ToString(m_Result.status) << "): " << m_Result.message;
      Refuse(m_Result.status, message.str());
    }
  };
  refuseUnposed();
  if (m_UseOrientationHint)
  {
    // The pose facing the given way is judged again: it may not fit (cfr::ChooseOrientation).
    std::vector<cfr::OrientationHint> hints{ { m_HintDeviceAxis, m_HintImageDirection } };
    hints.insert(hints.end(), m_FurtherHints.begin(), m_FurtherHints.end());
    m_Result = cfr::ChooseOrientation(m_Pattern, observations, m_Result, hints, options);
    refuseUnposed();
  }
  this->GetTransformOutput()->Set(MakeRigidTransform(this->GetImageFromRobot()));
}

void
CurveFiducialRegistrationFilter::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "Pattern: " << m_Pattern.GetName() << " (" << m_Pattern.size() << " fiducials, tube "
     << m_Pattern.GetTubeDiameter() << " mm)" << std::endl;
  os << indent << "SolverOptions: algorithm " << cfr::ToString(m_SolverOptions.algorithm) << ", noiseSigma "
     << m_SolverOptions.noiseSigma << ", targets " << m_SolverOptions.targets.size() << ", hypotheses "
     << m_SolverOptions.limits.maxHypotheses << ", time limit " << m_SolverOptions.limits.timeLimit << " s"
     << std::endl;
  os << indent << "ExpectedNoiseSigma: " << m_ExpectedNoiseSigma << " mm" << std::endl;
  os << indent << "ChooseStartingPoint: " << m_ChooseStartingPoint << std::endl;
  os << indent << "RobotFromDevice:\n" << m_RobotFromDevice.Matrix() << std::endl;
  os << indent << "UseOrientationHint: " << m_UseOrientationHint << " (device " << m_HintDeviceAxis.transpose()
     << " toward image " << m_HintImageDirection.transpose() << ", and " << m_FurtherHints.size() << " more)"
     << std::endl;
  os << indent << "Result: " << cfr::ToString(m_Result.status) << ", RMS residual " << m_Result.rmsResidual << " mm, "
     << m_Result.message << std::endl;
  os << indent << "DeviceFromImage:\n" << m_Result.deviceFromImage.Matrix() << std::endl;
}

} // namespace itk
