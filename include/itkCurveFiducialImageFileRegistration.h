/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialImageFileRegistration_h
#define itkCurveFiducialImageFileRegistration_h

#include "cfrOrientedBox.h"
#include "itkCommand.h"
#include "itkCurveFiducialInputKind.h"
#include "itkCurveFiducialRegistrationFilter.h"
#include "itkImageBase.h"
#include "itkObject.h"

#include <functional>
#include <string>
#include <vector>

namespace itk
{
/** \class CurveFiducialImageFileRegistration
 * \brief Registers the image at a path to the robot: reads it, detects the fiducial
 * cross-sections and solves for the pose with CurveFiducialImageRegistrationFilter, in the
 * pixel type the image is stored in.
 *
 * What the path is, CurveFiducialInputKindOf decides. A DICOM directory or file is detected
 * slice by slice as it is decoded (StreamCurveFiducialImageSlices: the filter's BeginSlices and
 * AddSlice), the volume held only with KeepVolume on (DicomSeriesVolumeKeeper: the stored
 * read's image, read once). A volume file, or a series that widens to float after its first
 * slice, is read whole (ReadCurveFiducialImageInStoredType) and then detected. Either way the
 * candidates, and so the pose, are those of the stored read, bit for bit.
 *
 * The grid check, if set, is called with the grid before any pixel is decoded (the stored read:
 * once it is read); it may refuse the grid by throwing, and what it throws passes through.
 * The progress command observes the read's and the filter's ProgressEvent. Each stage (GetStage:
 * Reading, then Registering) starts with a StartEvent and ends with an EndEvent; an exception
 * leaves GetStage at the stage it came from. The read throws as ReadCurveFiducialImageInStoredType
 * (DicomSeriesChoiceNeeded, DicomInputRefused, ExceptionObject); the registration as
 * CurveFiducialImageRegistrationFilter (CurveFiducialRegistrationException: GetCandidates and
 * GetResult then say what was found).
 * \ingroup CurveFiducialRegistration */
class CurveFiducialImageFileRegistration : public Object
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(CurveFiducialImageFileRegistration);

  using Self = CurveFiducialImageFileRegistration;
  using Superclass = Object;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;

  itkNewMacro(Self);
  itkTypeMacro(CurveFiducialImageFileRegistration, Object);

  using DecoratedTransformType = CurveFiducialRegistrationFilter::DecoratedTransformType;
  /** Called with the input's grid before its pixels are used; refuses it by throwing. */
  using GridCheckType = std::function<void(const ImageBase<3> * grid)>;

  enum class StageEnum : uint8_t
  {
    Idle,
    Reading,
    Registering,
    Done
  };

  /** The image: a DICOM directory, a DICOM file or a volume file; with several series in the
   * directory, SeriesUID chooses one. */
  itkSetStringMacro(FileName);
  itkGetStringMacro(FileName);
  itkSetStringMacro(SeriesUID);
  itkGetStringMacro(SeriesUID);

  /** What the filter is given (CurveFiducialImageRegistrationFilter's settings of these names). */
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
  void
  SetRegionOfInterest(const cfr::OrientedBox & box);
  void
  ClearRegionOfInterest();
  void
  SetRobotFromDevice(const cfr::RigidTransform & robotFromDevice);
  void
  SetOrientationHint(const cfr::Vector3 & deviceAxis, const cfr::Vector3 & imageDirection);
  /** One more hint (CurveFiducialRegistrationFilter::AddOrientationHint). */
  void
  AddOrientationHint(const cfr::Vector3 & deviceAxis, const cfr::Vector3 & imageDirection);
  void
  ClearOrientationHint();

  /** Keep the volume a DICOM series streams into (for a resampling or a QC picture after the
   * pose); off, GetImage is the grid without pixels. */
  itkSetMacro(KeepVolume, bool);
  itkGetConstMacro(KeepVolume, bool);
  itkBooleanMacro(KeepVolume);

  void
  SetGridCheck(GridCheckType check);
  void
  SetProgressCommand(Command * command);

  /** Read, detect, solve: the whole registration at each call (the file may have changed).
   * Throws as the class description says. */
  void
  Update();

  /** The stage running or last run. */
  itkGetConstMacro(Stage, StageEnum);
  /** Whether the slices are detected as they are decoded (in the stage running or last run). */
  itkGetConstMacro(Streaming, bool);

  /** What the path was found to be. */
  itkGetConstMacro(InputKind, CurveFiducialInputKindEnum);
  /** The image read, in its stored type: the whole volume, the kept one, or the grid without
   * pixels (streamed without KeepVolume). Null before the read. */
  ImageBase<3> *
  GetImage() const
  {
    return m_Image;
  }
  /** The files of the image's slices (a DICOM input) and the read's warnings (ReadWarnings). */
  const std::vector<std::string> &
  GetSliceFiles() const
  {
    return m_SliceFiles;
  }
  const std::vector<std::string> &
  GetReadWarnings() const
  {
    return m_ReadWarnings;
  }

  /** The filter's results (null or empty before it ran); after a
   * CurveFiducialRegistrationException too. */
  const FiducialCandidateSet *
  GetCandidates() const;
  const cfr::PoseResult &
  GetResult() const;
  /** After a successful Update: the pose as image_from_robot, and decorated, the filter's
   * output (what ResampleImageFilter::SetTransformInput takes). */
  cfr::RigidTransform
  GetImageFromRobot() const
  {
    return m_ImageFromRobot;
  }
  DecoratedTransformType *
  GetTransformOutput() const
  {
    return m_TransformOutput;
  }
  /** The composite filter that solved (the pipeline's previous stage of a resampling). */
  ProcessObject *
  GetRegistrationFilter() const
  {
    return m_Filter;
  }
  /** For each candidate slice (GetCandidates()->GetSlices()): its index, and for a DICOM
   * input its file's name. */
  const std::vector<int> &
  GetSliceIndices() const
  {
    return m_SliceIndices;
  }
  const std::vector<std::string> &
  GetSliceIds() const
  {
    return m_SliceIds;
  }

protected:
  CurveFiducialImageFileRegistration() = default;
  ~CurveFiducialImageFileRegistration() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  class SliceStream;

  bool
  ReadStreamed();
  void
  ReadWhole();
  void
  KeepRead(ImageBase<3> * image);
  template <typename TFilter>
  void
  Configure(TFilter * filter) const;
  template <typename TFilter>
  void
  Solve(TFilter * filter);
  void
  EnterStage(StageEnum stage, bool streaming);
  void
  EndStage();
  void
  Reset();

  std::string                       m_FileName;
  std::string                       m_SeriesUID;
  cfr::FiducialPattern              m_Pattern;
  cfr::SolverOptions                m_SolverOptions;
  bool                              m_UseRegionOfInterest = false;
  cfr::OrientedBox                  m_RegionOfInterest;
  bool                              m_UseRobotFromDevice = false;
  cfr::RigidTransform               m_RobotFromDevice;
  bool                              m_UseOrientationHint = false;
  cfr::Vector3                      m_HintDeviceAxis = cfr::Vector3::UnitZ();
  cfr::Vector3                      m_HintImageDirection = cfr::Vector3::UnitZ();
  std::vector<cfr::OrientationHint> m_FurtherHints;
  bool                              m_KeepVolume = false;
  GridCheckType                     m_GridCheck;
  Command::Pointer                  m_ProgressCommand;

  StageEnum                          m_Stage = StageEnum::Idle;
  bool                               m_Streaming = false;
  CurveFiducialInputKindEnum         m_InputKind = CurveFiducialInputKindEnum::Missing;
  ImageBase<3>::Pointer              m_Image;
  std::vector<std::string>           m_SliceFiles, m_ReadWarnings, m_SliceIds;
  std::vector<int>                   m_SliceIndices;
  ProcessObject::Pointer             m_Filter;
  FiducialCandidateSet::ConstPointer m_Candidates;
  cfr::PoseResult                    m_Result;
  cfr::RigidTransform                m_ImageFromRobot;
  DecoratedTransformType::Pointer    m_TransformOutput;
};

} // namespace itk

#endif
