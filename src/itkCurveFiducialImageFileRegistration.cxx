/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialImageFileRegistration.h"

#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialImageRegistrationFilter.h"
#include "itkCurveFiducialPixelTypes.h"
#include "itkDicomSeriesTypedSliceConsumer.h"
#include "itkDicomSeriesVolumeKeeper.h"

#include <filesystem>
#include <tuple>

namespace itk
{
template <typename TPixel>
using ImageFileRegistrationFilter = CurveFiducialImageRegistrationFilter<Image<TPixel, 3>>;

/** The slices as they are decoded into the composite filter of the grid's pixel type
 * (BeginSlices, AddSlice), made and configured when the grid arrives. */
class CurveFiducialImageFileRegistration::SliceStream
  : public DicomSeriesTypedSliceConsumer<CurveFiducialImageFileRegistration::SliceStream>
{
public:
  explicit SliceStream(const CurveFiducialImageFileRegistration & owner)
    : m_Owner(owner)
  {}

  void
  Begin(ImageBase<3> * grid) override
  {
    if (m_Owner.m_GridCheck)
    {
      m_Owner.m_GridCheck(grid); // before any slice is decoded
    }
    VisitCurveFiducialImage(grid, [this](const auto * image) {
      using PixelType = typename std::remove_pointer_t<decltype(image)>::PixelType;
      auto filter = ImageFileRegistrationFilter<PixelType>::New();
      filter->SetInput(image);
      m_Owner.Configure(filter.GetPointer());
      filter->BeginSlices();
      std::get<typename ImageFileRegistrationFilter<PixelType>::Pointer>(m_Filters) = filter;
    });
  }

  template <typename TPixel>
  void
  ConsumeSlice(IndexValueType k, const TPixel * pixels)
  {
    std::get<typename ImageFileRegistrationFilter<TPixel>::Pointer>(m_Filters)->AddSlice(k, pixels);
  }

  /** The filter Begin made for an image of this type. */
  template <typename TImage>
  CurveFiducialImageRegistrationFilter<TImage> *
  Filter(const TImage *) const
  {
    return std::get<typename CurveFiducialImageRegistrationFilter<TImage>::Pointer>(m_Filters);
  }

private:
  const CurveFiducialImageFileRegistration & m_Owner;
  std::tuple<ImageFileRegistrationFilter<short>::Pointer, ImageFileRegistrationFilter<unsigned short>::Pointer,
             ImageFileRegistrationFilter<float>::Pointer>
    m_Filters;
};

void
CurveFiducialImageFileRegistration::SetPattern(const cfr::FiducialPattern & pattern)
{
  m_Pattern = pattern;
  this->Modified();
}

void
CurveFiducialImageFileRegistration::SetSolverOptions(const cfr::SolverOptions & options)
{
  m_SolverOptions = options;
  this->Modified();
}

void
CurveFiducialImageFileRegistration::SetRegionOfInterest(const cfr::OrientedBox & box)
{
  m_RegionOfInterest = box;
  m_UseRegionOfInterest = true;
  this->Modified();
}

void
CurveFiducialImageFileRegistration::ClearRegionOfInterest()
{
  m_UseRegionOfInterest = false;
  this->Modified();
}

void
CurveFiducialImageFileRegistration::SetRobotFromDevice(const cfr::RigidTransform & robotFromDevice)
{
  m_RobotFromDevice = robotFromDevice;
  m_UseRobotFromDevice = true;
  this->Modified();
}

void
CurveFiducialImageFileRegistration::SetOrientationHint(const cfr::Vector3 & deviceAxis,
                                                       const cfr::Vector3 & imageDirection)
{
  m_HintDeviceAxis = deviceAxis;
  m_HintImageDirection = imageDirection;
  m_FurtherHints.clear();
  m_UseOrientationHint = true;
  this->Modified();
}

void
CurveFiducialImageFileRegistration::AddOrientationHint(const cfr::Vector3 & deviceAxis,
                                                       const cfr::Vector3 & imageDirection)
{
  if (!m_UseOrientationHint)
  {
    this->SetOrientationHint(deviceAxis, imageDirection);
    return;
  }
  m_FurtherHints.push_back({ deviceAxis, imageDirection });
  this->Modified();
}

void
CurveFiducialImageFileRegistration::ClearOrientationHint()
{
  m_UseOrientationHint = false;
  m_FurtherHints.clear();
  this->Modified();
}

void
CurveFiducialImageFileRegistration::SetGridCheck(GridCheckType check)
{
  m_GridCheck = std::move(check);
  this->Modified();
}

void
CurveFiducialImageFileRegistration::SetProgressCommand(Command * command)
{
  m_ProgressCommand = command;
  this->Modified();
}

const FiducialCandidateSet *
CurveFiducialImageFileRegistration::GetCandidates() const
{
  return m_Candidates;
}

const cfr::PoseResult &
CurveFiducialImageFileRegistration::GetResult() const
{
  return m_Result;
}

template <typename TFilter>
void
CurveFiducialImageFileRegistration::Configure(TFilter * filter) const
{
  filter->SetPattern(m_Pattern);
  filter->SetSolverOptions(m_SolverOptions);
  if (m_UseRobotFromDevice)
  {
    filter->SetRobotFromDevice(m_RobotFromDevice);
  }
  if (m_UseOrientationHint)
  {
    filter->SetOrientationHint(m_HintDeviceAxis, m_HintImageDirection);
    for (const cfr::OrientationHint & h : m_FurtherHints)
    {
      filter->AddOrientationHint(h.deviceAxis, h.imageDirection);
    }
  }
  if (m_UseRegionOfInterest)
  {
    filter->SetRegionOfInterest(m_RegionOfInterest);
  }
}

void
CurveFiducialImageFileRegistration::EnterStage(StageEnum stage, bool streaming)
{
  m_Stage = stage;
  m_Streaming = streaming;
  this->InvokeEvent(StartEvent());
}

void
CurveFiducialImageFileRegistration::EndStage()
{
  this->InvokeEvent(EndEvent());
}

void
CurveFiducialImageFileRegistration::Reset()
{
  m_Stage = StageEnum::Idle;
  m_Streaming = false;
  m_Image = nullptr;
  m_SliceFiles.clear();
  m_ReadWarnings.clear();
  m_SliceIds.clear();
  m_SliceIndices.clear();
  m_Filter = nullptr;
  m_Candidates = nullptr;
  m_Result = cfr::PoseResult();
  m_ImageFromRobot = cfr::RigidTransform();
  m_TransformOutput = nullptr;
}

void
CurveFiducialImageFileRegistration::KeepRead(ImageBase<3> * image)
{
  m_Image = image;
  m_ReadWarnings = ReadWarnings(image);
  m_SliceFiles = SliceFiles(image);
}

// The filter's update (detection, unless done slice by slice, and the pose), its results kept.
template <typename TFilter>
void
CurveFiducialImageFileRegistration::Solve(TFilter * filter)
{
  m_Filter = filter;
  this->EnterStage(StageEnum::Registering, m_Streaming);
  if (m_ProgressCommand)
  {
    filter->AddObserver(ProgressEvent(), m_ProgressCommand);
  }
  try
  {
    filter->Update();
  }
  catch (const CurveFiducialRegistrationException &)
  {
    m_Candidates = filter->GetCandidates();
    m_Result = filter->GetResult();
    throw;
  }
  m_Candidates = filter->GetCandidates();
  m_Result = filter->GetResult();
  this->EndStage();
  // A DICOM slice is named by its file.
  for (const FiducialCandidateSlice & s : m_Candidates->GetSlices())
  {
    m_SliceIndices.push_back(s.sliceIndex);
    if (s.sliceIndex >= 0 && static_cast<std::size_t>(s.sliceIndex) < m_SliceFiles.size())
    {
      m_SliceIds.push_back(std::filesystem::path(m_SliceFiles[s.sliceIndex]).filename().string());
    }
  }
  m_ImageFromRobot = filter->GetImageFromRobot();
  m_TransformOutput = filter->GetTransformOutput();
}

// The series detected as it is decoded, and solved; false when it widened to float (read whole).
bool
CurveFiducialImageFileRegistration::ReadStreamed()
{
  this->EnterStage(StageEnum::Reading, true);
  SliceStream                 stream(*this);
  DicomSeriesVolumeKeeper     keeper(stream);
  DicomSeriesSliceConsumer &  consumer = m_KeepVolume ? static_cast<DicomSeriesSliceConsumer &>(keeper) : stream;
  const ImageBase<3>::Pointer grid =
    StreamCurveFiducialImageSlices(m_FileName, m_SeriesUID, consumer, m_ProgressCommand);
  if (grid)
  {
    this->KeepRead(grid);
  }
  this->EndStage();
  if (!grid)
  {
    return false; // its partial slices released with the stream
  }
  VisitCurveFiducialImage(grid, [&](const auto * image) { this->Solve(stream.Filter(image)); });
  return true;
}

void
CurveFiducialImageFileRegistration::ReadWhole()
{
  this->EnterStage(StageEnum::Reading, false);
  const ImageBase<3>::Pointer image = ReadCurveFiducialImageInStoredType(m_FileName, m_SeriesUID, m_ProgressCommand);
  this->KeepRead(image);
  this->EndStage();
  if (m_GridCheck)
  {
    m_GridCheck(image);
  }
  VisitCurveFiducialImage(image, [&](const auto * typed) {
    using ImageType = std::remove_cv_t<std::remove_pointer_t<decltype(typed)>>;
    auto filter = CurveFiducialImageRegistrationFilter<ImageType>::New();
    filter->SetInput(typed);
    this->Configure(filter.GetPointer());
    this->Solve(filter.GetPointer());
  });
}

void
CurveFiducialImageFileRegistration::Update()
{
  this->Reset();
  m_InputKind = CurveFiducialInputKindOf(m_FileName);
  if (!IsDicomInput(m_InputKind) || !this->ReadStreamed())
  {
    this->ReadWhole();
  }
  m_Stage = StageEnum::Done;
}

void
CurveFiducialImageFileRegistration::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << m_FileName << std::endl;
  os << indent << "SeriesUID: " << m_SeriesUID << std::endl;
  os << indent << "Pattern: " << m_Pattern.GetName() << std::endl;
  os << indent << "Algorithm: " << cfr::ToString(m_SolverOptions.algorithm) << std::endl;
  os << indent << "UseRegionOfInterest: " << m_UseRegionOfInterest << std::endl;
  os << indent << "UseRobotFromDevice: " << m_UseRobotFromDevice << std::endl;
  os << indent << "UseOrientationHint: " << m_UseOrientationHint << std::endl;
  os << indent << "KeepVolume: " << m_KeepVolume << std::endl;
  os << indent << "InputKind: " << ToString(m_InputKind) << std::endl;
  os << indent << "Streaming: " << m_Streaming << std::endl;
  os << indent << "Result: " << cfr::ToString(m_Result.status) << std::endl;
}

} // namespace itk
