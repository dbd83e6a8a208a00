/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialImageRegistrationFilter_hxx
#define itkCurveFiducialImageRegistrationFilter_hxx

#include "itkCurveFiducialImageRegistrationFilter.h"

#include "itkCrossingBiasCorrection.h"
#include "itkExpectedCentroidNoise.h"
#include "itkObjectFactory.h"
#include "itkProgressAccumulator.h"

#include <algorithm>

namespace itk
{
template <typename TInputImage>
CurveFiducialImageRegistrationFilter<TInputImage>::CurveFiducialImageRegistrationFilter()
  : m_CandidateSource(DefaultCandidateSource())
  , m_Registration(RegistrationType::New())
{
  m_CandidateSource->SetPattern(m_Registration->GetPattern());
  m_Registration->SetCandidates(m_CandidateSource->GetOutput());
  this->SetNumberOfRequiredInputs(1);
  this->SetNumberOfRequiredOutputs(1);
  this->SetNthOutput(0, this->MakeOutput(0));
}

template <typename TInputImage>
auto
CurveFiducialImageRegistrationFilter<TInputImage>::DefaultCandidateSource() -> typename CandidateSourceType::Pointer
{
  // A source registered with ITK's object factory replaces the detector with no change here.
  typename CandidateSourceType::Pointer source = ObjectFactory<CandidateSourceType>::Create();
  if (!source)
  {
    return DetectorType::New().GetPointer();
  }
  source->UnRegister(); // the factory's own reference, which itkNewMacro drops the same way
  return source;
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetInput(const InputImageType * image)
{
  this->SetNthInput(0, const_cast<InputImageType *>(image));
}

template <typename TInputImage>
auto
CurveFiducialImageRegistrationFilter<TInputImage>::GetInput() const -> const InputImageType *
{
  return itkDynamicCastInDebugMode<const InputImageType *>(this->GetPrimaryInput());
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetCandidateSource(CandidateSourceType * source)
{
  if (!source)
  {
    itkExceptionMacro("SetCandidateSource(nullptr): a candidate source is required");
  }
  if (source == m_CandidateSource)
  {
    return;
  }
  source->SetPattern(m_Registration->GetPattern());
  if (m_UseRegionOfInterest)
  {
    source->SetRegionOfInterest(m_Region);
  }
  else
  {
    source->ClearRegionOfInterest();
  }
  source->SetSliceThickness(m_CandidateSource->GetSliceThickness());
  source->SetMaximumTilt(m_CandidateSource->GetMaximumTilt());
  m_CandidateSource = source;
  m_Streaming = false; // slices begun on the previous source are not this one's
  m_StreamedCandidates = nullptr;
  m_Registration->SetCandidates(m_CandidateSource->GetOutput());
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetPattern(const cfr::FiducialPattern & pattern)
{
  m_CandidateSource->SetPattern(pattern);
  m_Registration->SetPattern(pattern);
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetRegionOfInterest(const cfr::OrientedBox & box)
{
  m_CandidateSource->SetRegionOfInterest(box);
  m_UseRegionOfInterest = true;
  m_Region = box;
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetRegionOfInterest(const cfr::Vector3 & lowerCorner,
                                                                       const cfr::Vector3 & upperCorner)
{
  this->SetRegionOfInterest(cfr::OrientedBox::FromCorners(lowerCorner, upperCorner));
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::ClearRegionOfInterest()
{
  m_CandidateSource->ClearRegionOfInterest();
  m_UseRegionOfInterest = false;
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetSliceThickness(double thickness)
{
  if (thickness != m_CandidateSource->GetSliceThickness())
  {
    m_CandidateSource->SetSliceThickness(thickness);
    this->Modified();
  }
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetMaximumTilt(double degrees)
{
  if (degrees != m_CandidateSource->GetMaximumTilt())
  {
    m_CandidateSource->SetMaximumTilt(degrees);
    this->Modified();
  }
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetSolverOptions(const cfr::SolverOptions & options)
{
  m_Registration->SetSolverOptions(options);
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetTargets(const std::vector<cfr::Vector3> & deviceTargets)
{
  m_Registration->SetTargets(deviceTargets);
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetChooseStartingPoint(bool choose)
{
  if (choose != m_Registration->GetChooseStartingPoint())
  {
    m_Registration->SetChooseStartingPoint(choose);
    this->Modified();
  }
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetRobotFromDevice(const cfr::RigidTransform & robotFromDevice)
{
  m_Registration->SetRobotFromDevice(robotFromDevice);
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetOrientationHint(const cfr::Vector3 & deviceAxis,
                                                                      const cfr::Vector3 & imageDirection)
{
  m_Registration->SetOrientationHint(deviceAxis, imageDirection);
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::AddOrientationHint(const cfr::Vector3 & deviceAxis,
                                                                      const cfr::Vector3 & imageDirection)
{
  m_Registration->AddOrientationHint(deviceAxis, imageDirection);
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::ClearOrientationHint()
{
  m_Registration->ClearOrientationHint();
  this->Modified();
}

template <typename TInputImage>
DataObject::Pointer
CurveFiducialImageRegistrationFilter<TInputImage>::MakeOutput(DataObjectPointerArraySizeType)
{
  auto decorated = DecoratedTransformType::New();
  decorated->Set(TransformType::New());
  return decorated.GetPointer();
}

template <typename TInputImage>
ModifiedTimeType
CurveFiducialImageRegistrationFilter<TInputImage>::GetMTime() const
{
  return std::max(Superclass::GetMTime(), m_CandidateSource->GetMTime());
}

template <typename TInputImage>
auto
CurveFiducialImageRegistrationFilter<TInputImage>::GetTransformOutput() -> DecoratedTransformType *
{
  return static_cast<DecoratedTransformType *>(this->ProcessObject::GetOutput(0));
}

template <typename TInputImage>
auto
CurveFiducialImageRegistrationFilter<TInputImage>::GetTransformOutput() const -> const DecoratedTransformType *
{
  return static_cast<const DecoratedTransformType *>(this->ProcessObject::GetOutput(0));
}

template <typename TInputImage>
auto
CurveFiducialImageRegistrationFilter<TInputImage>::GetTransform() const -> const TransformType *
{
  return dynamic_cast<const TransformType *>(this->GetTransformOutput()->Get());
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::GenerateOutputInformation()
{
  Superclass::GenerateOutputInformation();
  // As CurveFiducialRegistrationFilter: a placeholder for downstream filters after a failed update.
  if (!this->GetTransformOutput()->Get())
  {
    this->GetTransformOutput()->Set(TransformType::New());
  }
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::BeginSlices()
{
  if (!this->GetInput())
  {
    itkExceptionMacro("no input image: SetInput (the grid, at least) before BeginSlices");
  }
  m_CandidateSource->SetInput(this->GetInput());
  m_CandidateSource->SetMaskImage(this->GetMaskImage());
  m_CandidateSource->BeginSlices();
  m_StreamedCandidates = nullptr;
  m_Streaming = true;
  this->Modified();
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::GenerateData()
{
  m_CandidateSource->SetInput(this->GetInput());
  m_CandidateSource->SetMaskImage(this->GetMaskImage());

  auto progress = ProgressAccumulator::New();
  progress->SetMiniPipelineFilter(this);
  m_Registration->SetExpectedNoiseSigma(
    ExpectedCentroidNoise(this->GetInput(), m_CandidateSource->GetSliceThickness()));
  if (m_Streaming)
  {
    // The slices were detected as they arrived (BeginSlices … AddSlice): solve from them.
    m_Streaming = false;
    m_StreamedCandidates = m_CandidateSource->EndSlices();
    m_Registration->SetCandidates(m_StreamedCandidates);
    progress->RegisterInternalFilter(m_Registration, 1.0f);
  }
  else
  {
    m_StreamedCandidates = nullptr;
    m_Registration->SetCandidates(m_CandidateSource->GetOutput());
    progress->RegisterInternalFilter(m_CandidateSource, 0.9f);
    progress->RegisterInternalFilter(m_Registration, 0.1f);
    m_CandidateSource->Update();
  }
  // Each slice's candidates on the slice's own plane, when the image carries them (a DICOM series
  // with a gap, uneven steps or a tilted gantry: itkSliceGeometry.h). Idempotent.
  FiducialCandidateSet & candidates = m_StreamedCandidates ? *m_StreamedCandidates : *m_CandidateSource->GetOutput();
  PlaceCandidatesOnSlicePlanes(candidates, AttachedSlicePlanes(this->GetInput()));
  m_Registration->Update();
  m_CrossingBias = cfr::CrossingBiasCorrection();
  m_CorrectedCandidates = nullptr;
  if (m_CorrectCrossingBias)
  {
    this->SolveWithCrossingBiasCorrected(candidates);
  }
  this->GetTransformOutput()->Set(m_Registration->GetTransformOutput()->Get());
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SetCorrectCrossingBias(bool correct)
{
  if (correct != m_CorrectCrossingBias)
  {
    m_CorrectCrossingBias = correct;
    this->Modified();
  }
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::SolveWithCrossingBiasCorrected(FiducialCandidateSet & candidates)
{
  m_CrossingBias = PredictCandidateCrossingBias(this->GetInput(),
                                                m_CandidateSource->GetSliceThickness(),
                                                this->GetPattern(),
                                                candidates,
                                                m_Registration->GetResult());
  if (m_CrossingBias.corrected == 0 && m_CrossingBias.crowdedPoints == 0)
  {
    return; // nothing moved or dropped (lines apart from each other): the first solve stands, bit for bit
  }
  m_CorrectedCandidates = ApplyCrossingBiasCorrection(candidates, m_CrossingBias);
  m_Registration->SetCandidates(m_CorrectedCandidates);
  try
  {
    m_Registration->Update();
  }
  catch (const CurveFiducialRegistrationException &)
  {
    // The verdict may take a track's left-out blobs for missed crossings: the first pose stands.
    m_CorrectedCandidates = nullptr;
    m_Registration->SetCandidates(&candidates);
    m_Registration->Update();
  }
}

template <typename TInputImage>
void
CurveFiducialImageRegistrationFilter<TInputImage>::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "UseRegionOfInterest: " << m_UseRegionOfInterest;
  if (m_UseRegionOfInterest)
  {
    os << " (centre " << m_Region.center.transpose() << " mm, half-widths " << m_Region.radius.transpose() << " mm"
       << (m_Region.IsAxisAligned() ? "" : ", rotated") << ")";
  }
  os << std::endl;
  os << indent << "CorrectCrossingBias: " << (m_CorrectCrossingBias ? "On" : "Off") << std::endl;
  os << indent << "CandidateSource:" << std::endl;
  m_CandidateSource->Print(os, indent.GetNextIndent());
  os << indent << "Registration:" << std::endl;
  m_Registration->Print(os, indent.GetNextIndent());
}

} // namespace itk

#endif
