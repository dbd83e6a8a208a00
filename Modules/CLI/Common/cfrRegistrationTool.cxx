/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRegistrationTool.h"

#include "cfrFileUtilities.h"

#include "cfrOrientationChoice.h"
#include "cfrPatternFile.h"
#include "cfrPointsFile.h"
#include "cfrProgressReporter.h"
#include "cfrRegistrationFailures.h"
#include "cfrRegistrationReport.h"
#include "cfrRegistrationReturns.h"
#include "cfrRobotOutputs.h"
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialImageFileRegistration.h"
#include "itkCurveFiducialInputKind.h"
#include "itkCurveFiducialPixelTypes.h"
#include "itkCurveFiducialQCPicture.h"
#include "itkCurveFiducialTransformFile.h"
#include "itkResampleIntoRobotFrameImageFilter.h"
#include "itkResampledGridCheck.h"
#include "itkStreamedImageFileWriter.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace cfr
{
namespace cli
{
namespace
{
bool
EndsWith(const std::string & s, const std::string & tail)
{
  if (s.size() < tail.size())
  {
    return false;
  }
  return std::equal(
    tail.rbegin(), tail.rend(), s.rbegin(), [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}

bool
IsDirectory(const std::string & path)
{
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool
Exists(const std::string & path)
{
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

std::string
Directory(const std::string & path)
{
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : (slash == 0 ? std::string("/") : path.substr(0, slash));
}

// Fails early, before the long stages, when an output cannot be written where asked.
void
CheckOutput(const std::string & flag, const std::string & path, const std::vector<std::string> & extensions)
{
  bool known = false;
  for (const std::string & e : extensions)
  {
    known = known || EndsWith(path, e);
  }
  if (!known)
  {
    std::string list;
    for (const std::string & e : extensions)
    {
      list += (list.empty() ? "" : ", ") + e;
    }
    throw ToolError(ExitBadArguments, flag + " " + path + ": the file name must end in " + list);
  }
  if (IsDirectory(path))
  {
    throw ToolError(ExitBadArguments, flag + " " + path + " is a directory; give a file name");
  }
  const std::string dir = Directory(path);
  if (!IsDirectory(dir) || access(dir.c_str(), W_OK) != 0)
  {
    throw ToolError(ExitOutputFailed,
                    flag + " " + path + ": the directory " + dir +
                      " does not exist or is not writable; create it or choose another path");
  }
}

const std::vector<std::string> TransformExtensions = { ".tfm", ".txt", ".h5", ".mat" };
const std::vector<std::string> VolumeExtensions = { ".nrrd", ".nhdr", ".nii", ".nii.gz", ".mha", ".mhd" };

// Seconds the search may take by default: long enough for a 400-slice CT without a region of
// interest on a two-core machine, short enough that the procedure room is not kept waiting.
constexpr double DefaultTimeLimit = 60;

/** Everything one registration run needs, from the arguments or from the demo. */
struct Request
{
  std::string          input, seriesUID, points;
  std::string          patternSource = "paper";
  bool                 hasRegion = false;
  OrientedBox          region; // LPS; rotated when 3D Slicer's ROI is
  std::string          algorithm = "robust";
  std::string          frameAxis = "none";
  double               noiseSigma = 0;
  double               timeLimit = DefaultTimeLimit; // seconds; 0: none
  std::string          robotFromDeviceFile;
  std::vector<Vector3> targets;
  std::string          outputTransform, outputReport, outputVolume, qcPicture;
  double               resampleSpacing = 0;
  std::string          resampleRegion = "input", resampleGrid = "input", volumeCompression = "none";
  RobotOutputs         robot; // OpenIGTLink and the DICOM registration object
};

// The image stays in the pixel type it was read in (short, unsigned short or float):
// every image stage is instantiated for each (itkCurveFiducialPixelTypes.h).
using ImagePointer = itk::ImageBase<3>::Pointer;
using CandidateRegistration = itk::CurveFiducialRegistrationFilter;

/** What a successful run produced. */
struct Outcome
{
  FiducialPattern                                        pattern;
  std::vector<SliceObservation>                          slices;
  PoseResult                                             result;
  RegistrationContext                                    context;
  ImagePointer                                           image;        // null for a points input
  itk::ProcessObject::Pointer                            registration; // the resampling is its pipeline's next stage
  RigidTransform                                         imageFromRobot;
  CandidateRegistration::DecoratedTransformType::Pointer transformOutput; // the same, decorated
};

// ---- The steps of a run, in order -------------------------------------------------------

// Outputs first: a typo in an output path should not cost a long detection.
void
CheckOutputs(const Request & request)
{
  if (!request.outputTransform.empty())
  {
    CheckOutput("--outputTransform", request.outputTransform, TransformExtensions);
  }
  if (!request.outputReport.empty())
  {
    CheckOutput("--report", request.outputReport, { ".json" });
  }
  if (!request.outputVolume.empty())
  {
    CheckOutput("--outputVolume", request.outputVolume, VolumeExtensions);
  }
  if (!request.qcPicture.empty())
  {
    CheckOutput("--qcPicture", request.qcPicture, { ".png" });
  }
  if (!request.robot.registrationObject.empty())
  {
    CheckOutput("--outputRegistrationObject", request.robot.registrationObject, { ".dcm" });
  }
}

// Each input file as (flag, path): a DICOM directory's files each, the pattern when it is a file.
std::vector<std::pair<std::string, std::string>>
InputFiles(const Request & request)
{
  std::vector<std::pair<std::string, std::string>> inputs;
  std::error_code                                  ec;
  if (!request.input.empty() && std::filesystem::is_directory(request.input, ec))
  {
    for (std::filesystem::directory_iterator it(request.input, ec), end; !ec && it != end; it.increment(ec))
    {
      inputs.emplace_back("--input", it->path().string());
    }
  }
  else if (!request.input.empty())
  {
    inputs.emplace_back("--input", request.input);
  }
  for (const auto & [flag, path] : { std::pair<const char *, std::string>{ "--points", request.points },
                                     { "--pattern", request.patternSource },
                                     { "--robotFromDevice", request.robotFromDeviceFile } })
  {
    if (!path.empty() && Exists(path))
    {
      inputs.emplace_back(flag, path);
    }
  }
  return inputs;
}

// Whether two paths name one file: the same path once links are resolved, or the same inode (a
// hard link).
bool
SameFile(const std::string & a, const std::string & b)
{
  struct stat sa, sb;
  if (stat(a.c_str(), &sa) == 0 && stat(b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino)
  {
    return true;
  }
  std::error_code ec1, ec2;
  const auto      ca = std::filesystem::weakly_canonical(a, ec1), cb = std::filesystem::weakly_canonical(b, ec2);
  return !ec1 && !ec2 && ca == cb;
}

// An output that is (or, through a link, resolves to) an input would destroy it: refused first.
void
CheckOutputsAreNotInputs(const Request & request)
{
  const std::pair<const char *, std::string> outputs[] = { { "--outputTransform", request.outputTransform },
                                                           { "--report", request.outputReport },
                                                           { "--outputVolume", request.outputVolume },
                                                           { "--qcPicture", request.qcPicture },
                                                           { "--outputRegistrationObject",
                                                             request.robot.registrationObject } };
  const auto                                 inputs = InputFiles(request);
  for (const auto & [flag, output] : outputs)
  {
    for (const auto & [inputFlag, input] : inputs)
    {
      if (!output.empty() && SameFile(output, input))
      {
        throw ToolError(ExitBadArguments,
                        std::string(flag) + " " + output + " is the input " + inputFlag + " " + input +
                          (output == input ? "" : " (a link to it, or it under another name)") +
                          ": writing it would destroy the input; choose another output name");
      }
    }
  }
  if (!request.outputVolume.empty() && request.input.empty())
  {
    throw ToolError(ExitBadArguments, "--outputVolume needs an image input (--input), not a points file");
  }
}

// The resampled volume's grid, before any pixel is read (itk::ResampledGridRefusal).
void
CheckResampledGrid(const Request & request, const Outcome & outcome, const itk::ImageBase<3> * input)
{
  if (request.outputVolume.empty())
  {
    return;
  }
  itk::ResampledGridRequest grid;
  grid.grid = request.resampleGrid == "robot" ? itk::ResampleIntoRobotFrameImageFilterEnums::GridAxes::Robot
                                              : itk::ResampleIntoRobotFrameImageFilterEnums::GridAxes::Input;
  grid.gridName = request.resampleGrid;
  grid.regionName = request.resampleRegion;
  grid.spacing = request.resampleSpacing;
  grid.outputPath = request.outputVolume;
  if (request.resampleRegion == "frame")
  {
    const auto box = itk::FrameBoxInRobot(outcome.pattern, outcome.context.robotFromDevice);
    for (unsigned d = 0; d < 3; ++d)
    {
      grid.clipExtent[d] = box.second(d) - box.first(d);
    }
  }
  else if (request.resampleRegion == "roi")
  {
    grid.clipExtent.fill(2 * request.region.radius.norm()); // the box's diagonal, however it is turned
  }
  const std::string refusal = itk::ResampledGridRefusal(input, grid);
  if (!refusal.empty())
  {
    throw ToolError(ExitBadArguments, refusal);
  }
}

// A built-in name is an argument; a file that does not parse is an input.
FiducialPattern
LoadRequestedPattern(const Request & request)
{
  try
  {
    return LoadPattern(request.patternSource);
  }
  catch (const PatternError & e)
  {
    throw ToolError(Exists(request.patternSource) ? ExitUnreadableInput : ExitBadArguments,
                    std::string("--pattern: ") + e.what() +
                      "; give a built-in name or a pattern file (docs/pattern-format.md)");
  }
}

SolverOptions
OptionsFromRequest(const Request & request)
{
  SolverOptions options;
  options.algorithm = AlgorithmFromString(request.algorithm);
  options.noiseSigma = request.noiseSigma;
  options.limits.timeLimit = request.timeLimit;
  // With a known noise level the paper's iterations may judge their fit more tightly.
  if (request.noiseSigma > 0)
  {
    options.residualTolerance = 5 * request.noiseSigma;
  }
  return options;
}

// The report's record of the request; reads the calibration file.
RegistrationContext
ContextFromRequest(const Request & request)
{
  RegistrationContext context;
  context.toolVersion = CFR_VERSION;
  context.patternSource = request.patternSource;
  context.targets = request.targets;
  context.noiseSigmaGiven = request.noiseSigma;
  context.hasRegionOfInterest = request.hasRegion;
  context.regionCenter = request.region.center;
  context.regionRadius = request.region.radius;
  context.regionAxes = request.region.axes;
  if (!request.robotFromDeviceFile.empty())
  {
    try
    {
      context.robotFromDevice = itk::ReadRigidTransformFile(request.robotFromDeviceFile);
    }
    catch (const itk::ExceptionObject & e)
    {
      throw ToolError(ExitUnreadableInput,
                      "--robotFromDevice " + request.robotFromDeviceFile + ": " + e.GetDescription() +
                        "; give an ITK transform file (.tfm, .h5, .mat) holding one rigid transform");
    }
    context.hasRobotFromDevice = true;
    context.robotFromDeviceFile = request.robotFromDeviceFile;
  }
  return context;
}

// The points file's slices as candidates: what the registration filter takes, as from a detector.
itk::FiducialCandidateSet::Pointer
ReadPointsAsCandidates(const Request & request, const FiducialPattern & pattern, ProgressReporter & progress,
                       RegistrationContext & context)
{
  progress.StartStage("Reading", "Reading the points file " + request.points);
  PointsFile file;
  try
  {
    file = ReadPointsFile(request.points, pattern);
  }
  catch (const PointsFileError & e)
  {
    throw ToolError(ExitUnreadableInput, std::string("--points ") + e.what());
  }
  // The region of interest selects points as the detector selects candidates.
  const auto outside = [&](const ObservedPoint & p) {
    return request.hasRegion && !request.region.Contains(p.position);
  };
  for (SliceObservation & s : file.slices)
  {
    s.points.erase(std::remove_if(s.points.begin(), s.points.end(), outside), s.points.end());
  }
  context.sliceIds = file.sliceIds;
  context.input = request.points;
  context.inputKind = "points";
  auto candidates = itk::FiducialCandidateSet::New();
  candidates->SetObservations(file.slices);
  progress.EndStage();
  return candidates;
}

// What both registrations take alike: the image's (the library's) and the points' (the filter).
template <typename TRegistration>
void
Configure(TRegistration * registration, const Request & request, const FiducialPattern & pattern,
          const RegistrationContext & context)
{
  registration->SetPattern(pattern);
  registration->SetSolverOptions(OptionsFromRequest(request));
  if (context.hasRobotFromDevice)
  {
    registration->SetRobotFromDevice(context.robotFromDevice);
  }
  if (request.frameAxis != "none")
  {
    registration->SetOrientationHint(Vector3::UnitZ(), AnatomicalDirection(request.frameAxis));
  }
}

// What the failure messages name.
RegistrationAsked
Asked(const Request & request, const Outcome & outcome)
{
  return { outcome.context.input, outcome.pattern, request.hasRegion, request.timeLimit };
}

// The points' registration; each way it can end without a pose becomes its own exit code.
void
RunRegistration(CandidateRegistration * registration, const Request & request, const Outcome & outcome,
                ProgressReporter & progress)
{
  progress.StartStage("Registering", "Solving for the pose (" + request.algorithm + ")");
  registration->AddObserver(itk::ProgressEvent(), progress.MakeCommand());
  try
  {
    registration->Update();
  }
  catch (const itk::CurveFiducialRegistrationException &)
  {
    throw RegistrationFailure(Asked(request, outcome), registration->GetCandidates(), registration->GetResult());
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ToolError(ExitNoFiducials,
                    "--input " + outcome.context.input + ": fiducial detection failed: " + e.GetDescription());
  }
  progress.EndStage();
}

template <typename TRegistration>
void
KeepResults(TRegistration * registration, Outcome & outcome)
{
  outcome.slices = registration->GetCandidates()->ToObservations();
  outcome.result = registration->GetResult();
  outcome.imageFromRobot = registration->GetImageFromRobot();
  outcome.transformOutput = registration->GetTransformOutput();
}

using ImageRegistration = itk::CurveFiducialImageFileRegistration;

// The library's registration of the input, configured from the request.
ImageRegistration::Pointer
MakeImageRegistration(const Request & request, const Outcome & outcome)
{
  auto registration = ImageRegistration::New();
  registration->SetFileName(request.input);
  registration->SetSeriesUID(request.seriesUID);
  Configure(registration.GetPointer(), request, outcome.pattern, outcome.context);
  if (request.hasRegion)
  {
    registration->SetRegionOfInterest(request.region);
  }
  // A resampled volume or a QC picture needs the pixels after the pose: kept as they stream.
  registration->SetKeepVolume(!request.outputVolume.empty() || !request.qcPicture.empty());
  registration->SetGridCheck([&](const itk::ImageBase<3> * grid) { CheckResampledGrid(request, outcome, grid); });
  return registration;
}

// Each stage of the registration shown as it starts and ends; the read's warnings go to the user
// and into the report as soon as the image is read.
void
ObserveStages(ImageRegistration * registration, const Request & request, ProgressReporter & progress,
              RegistrationContext & context)
{
  using Stage = ImageRegistration::StageEnum;
  registration->SetProgressCommand(progress.MakeCommand());
  registration->AddObserver(itk::StartEvent(), [registration, &request, &progress](const itk::EventObject &) {
    const bool streaming = registration->GetStreaming();
    if (registration->GetStage() == Stage::Reading)
    {
      progress.StartStage("Reading",
                          "Reading " + request.input +
                            (streaming ? " and detecting the fiducial cross-sections slice by slice" : ""));
      return;
    }
    progress.StartStage("Registering",
                        (streaming ? "Solving for the pose ("
                                   : "Detecting the fiducial cross-sections and solving for "
                                     "the pose (") +
                          request.algorithm + ")");
  });
  registration->AddObserver(itk::EndEvent(), [registration, &request, &progress, &context](const itk::EventObject &) {
    progress.EndStage();
    if (registration->GetStage() != Stage::Reading || !registration->GetImage())
    {
      return;
    }
    context.inputWarnings = registration->GetReadWarnings();
    for (const std::string & w : context.inputWarnings)
    {
      std::cerr << "CurveFiducialRegistration: warning: " << w << std::endl;
    }
    context.input = request.input;
    context.seriesUID = request.seriesUID;
    context.inputKind = itk::ToString(registration->GetInputKind());
  });
}

// A failure of the read or of the registration, by its type, as an exit code and advice.
ToolError
ImageRegistrationFailure(const ImageRegistration * registration, const Request & request, const Outcome & outcome,
                         const itk::ExceptionObject & e)
{
  if (registration->GetStage() == ImageRegistration::StageEnum::Reading)
  {
    return InputFailure(request.input, e);
  }
  if (dynamic_cast<const itk::CurveFiducialRegistrationException *>(&e))
  {
    return RegistrationFailure(Asked(request, outcome), registration->GetCandidates(), registration->GetResult());
  }
  return ToolError(ExitNoFiducials,
                   "--input " + outcome.context.input + ": fiducial detection failed: " + e.GetDescription());
}

// The image input through the library's registration: a DICOM input detected slice by slice as
// it is decoded, a volume file read whole.
void
RegisterImage(const Request & request, ProgressReporter & progress, Outcome & outcome)
{
  if (itk::CurveFiducialInputKindOf(request.input) == itk::CurveFiducialInputKindEnum::Missing)
  {
    throw ToolError(
      ExitUnreadableInput,
      "--input " + request.input +
        " does not exist; give a DICOM directory, a DICOM file or a volume file (NRRD, NIfTI, MetaImage)");
  }
  ImageRegistration::Pointer registration = MakeImageRegistration(request, outcome);
  ObserveStages(registration, request, progress, outcome.context);
  try
  {
    registration->Update();
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ImageRegistrationFailure(registration, request, outcome, e);
  }
  catch (const std::exception & e)
  {
    if (registration->GetStage() != ImageRegistration::StageEnum::Reading || dynamic_cast<const ToolError *>(&e))
    {
      throw; // the grid's refusal (CheckResampledGrid), with its own exit code
    }
    throw ToolError(ExitUnreadableInput, "--input " + request.input + ": " + e.what());
  }
  outcome.image = registration->GetImage();
  outcome.context.sliceIndices = registration->GetSliceIndices();
  outcome.context.sliceIds = registration->GetSliceIds();
  KeepResults(registration.GetPointer(), outcome);
  outcome.registration = registration->GetRegistrationFilter();
}

// The points file's candidates through the registration filter.
void
RegisterPoints(const Request & request, ProgressReporter & progress, Outcome & outcome)
{
  itk::FiducialCandidateSet::Pointer candidates =
    ReadPointsAsCandidates(request, outcome.pattern, progress, outcome.context);
  auto registration = CandidateRegistration::New();
  registration->SetCandidates(candidates);
  Configure(registration.GetPointer(), request, outcome.pattern, outcome.context);
  RunRegistration(registration.GetPointer(), request, outcome, progress);
  KeepResults(registration.GetPointer(), outcome);
  outcome.registration = registration;
}

/** The outputs, each under a temporary name until all are written: no partial outputs. */
class OutputWriter
{
public:
  OutputWriter(const Request & request, Outcome & outcome)
    : m_Request(request)
    , m_Outcome(outcome)
  {}
  ~OutputWriter()
  {
    for (const auto & f : m_Files)
    {
      DiscardTemporary(f.first); // left only when a later step failed
    }
  }

  void
  Transform()
  {
    itk::WriteRigidTransformFile(m_Outcome.imageFromRobot, this->Temporary(m_Request.outputTransform));
    m_Outcome.context.outputs.emplace_back("transform", m_Request.outputTransform);
    m_Outcome.context.outputs.emplace_back("transform_direction", "image_from_robot");
  }

  // The input put into robot coordinates, the filter's transform as it is, in the input's
  // pixel type: by default its own voxels copied onto its own axes moved (--resampleGrid).
  void
  Volume()
  {
    itk::VisitCurveFiducialImage(m_Outcome.image, [this](const auto * image) { this->Volume(image); });
  }

  template <typename TImage>
  void
  Volume(const TImage * image)
  {
    using Resampler = itk::ResampleIntoRobotFrameImageFilter<TImage>;
    auto resampler = Resampler::New();
    resampler->SetInput(image);
    resampler->SetTransformInput(m_Outcome.transformOutput);
    resampler->SetGridAxes(m_Request.resampleGrid == "robot" ? Resampler::GridAxesEnum::Robot
                                                             : Resampler::GridAxesEnum::Input);
    resampler->SetIsotropicSpacing(m_Request.resampleSpacing);
    if (m_Request.resampleRegion != "input")
    {
      const auto box = m_Request.resampleRegion == "frame"
                         ? itk::FrameBoxInRobot(m_Outcome.pattern, m_Outcome.context.robotFromDevice)
                         : itk::BoxInRobot(m_Request.region, m_Outcome.imageFromRobot.Inverse());
      resampler->SetClipBox(typename Resampler::PointType(box.first.data()),
                            typename Resampler::PointType(box.second.data()));
    }
    // Slab by slab: memory holds the input and one slab of the grid, never the whole grid.
    itk::WriteImageStreamed(resampler.GetPointer(),
                            this->Temporary(m_Request.outputVolume),
                            itk::VolumeCompressionFromString(m_Request.volumeCompression));
    m_Outcome.context.outputs.emplace_back("resampled_volume", m_Request.outputVolume);
  }

  void
  QCPicture()
  {
    const RegistrationContext & context = m_Outcome.context;
    itk::CurveFiducialQCOptions qc;
    for (std::size_t k = 0; k < m_Outcome.slices.size(); ++k)
    {
      qc.sliceNames.push_back(k < context.sliceIds.size()
                                ? context.sliceIds[k]
                                : std::to_string(k < context.sliceIndices.size() ? context.sliceIndices[k] : int(k)));
    }
    auto picture =
      itk::RenderCurveFiducialQCPicture(m_Outcome.image, m_Outcome.pattern, m_Outcome.slices, m_Outcome.result, qc);
    itk::WriteCurveFiducialQCPicture(picture, this->Temporary(m_Request.qcPicture));
    m_Outcome.context.qcPictures.push_back(m_Request.qcPicture);
  }

  // The DICOM spatial registration object, in the input series' study.
  void
  RegistrationObject()
  {
    const RobotOutputs & robot = m_Request.robot;
    const std::string    uid =
      WriteRegistrationObject(robot,
                              m_Request.input,
                              m_Request.seriesUID,
                              m_Outcome.imageFromRobot,
                              this->Temporary(robot.registrationObject),
                              m_Outcome.image ? itk::SliceFiles(m_Outcome.image) : std::vector<std::string>());
    m_Outcome.context.outputs.emplace_back("registration_object", robot.registrationObject);
    m_Outcome.context.outputs.emplace_back("robot_frame_of_reference_uid", uid);
  }

  void
  Report(double elapsedSeconds)
  {
    m_Outcome.context.outputs.emplace_back("report", m_Request.outputReport);
    m_Outcome.context.elapsedSeconds = elapsedSeconds;
    WriteRegistrationReport(m_Outcome.pattern,
                            m_Outcome.slices,
                            m_Outcome.result,
                            m_Outcome.context,
                            this->Temporary(m_Request.outputReport));
  }

  void
  Commit()
  {
    CommitFiles(m_Files);
    m_Files.clear();
  }

private:
  std::string
  Temporary(const std::string & path)
  {
    m_Files.emplace_back(TemporarySibling(path), path);
    return m_Files.back().first;
  }

  const Request &                                  m_Request;
  Outcome &                                        m_Outcome;
  std::vector<std::pair<std::string, std::string>> m_Files;
};

double
SecondsSince(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// All the outputs asked for; with `diagnosticsOnly` (an ambiguous result) only the report and
// the QC picture, never a transform or what is made with one.
void
WriteOutputs(const Request & request, Outcome & outcome, ProgressReporter & progress,
             std::chrono::steady_clock::time_point start, bool diagnosticsOnly = false)
{
  progress.StartStage("Writing", diagnosticsOnly ? "Writing the report and the QC picture" : "Writing the outputs");
  try
  {
    OutputWriter write(request, outcome);
    if (!request.outputTransform.empty() && !diagnosticsOnly)
    {
      write.Transform();
    }
    progress.Update(0.2);
    if (!request.outputVolume.empty() && !diagnosticsOnly)
    {
      write.Volume();
    }
    progress.Update(0.6);
    if (!request.qcPicture.empty())
    {
      write.QCPicture();
    }
    if (!request.robot.registrationObject.empty() && !diagnosticsOnly)
    {
      write.RegistrationObject();
    }
    if (!request.outputReport.empty())
    {
      write.Report(SecondsSince(start));
    }
    write.Commit();
  }
  catch (const ToolError &)
  {
    throw;
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ToolError(ExitOutputFailed, std::string("cannot write the outputs: ") + e.GetDescription());
  }
  catch (const std::exception & e)
  {
    throw ToolError(ExitOutputFailed, std::string("cannot write the outputs: ") + e.what());
  }
  outcome.context.elapsedSeconds = SecondsSince(start);
  progress.EndStage();
}

/** One registration run: check, read, register, write. */
void
Run(const Request & request, ProgressReporter & progress, Outcome & outcome)
{
  const auto start = std::chrono::steady_clock::now();
  CheckOutputs(request);
  CheckOutputsAreNotInputs(request);
  outcome.pattern = LoadRequestedPattern(request);
  outcome.context = ContextFromRequest(request);
  if (!request.points.empty())
  {
    RegisterPoints(request, progress, outcome);
  }
  else
  {
    RegisterImage(request, progress, outcome);
  }
  if (outcome.result.status == PoseStatus::Ambiguous)
  {
    WriteOutputs(request, outcome, progress, start, true);
  }
  RefuseDoubtfulPose(outcome.context.input, outcome.slices, outcome.result);
  WriteOutputs(request, outcome, progress, start);
  // Last: the robot gets only a registration that converged and whose files are written.
  if (!request.robot.igtlServer.empty() && outcome.result.Succeeded())
  {
    const FitCounts    counts = CountFit(outcome.slices, outcome.result);
    std::ostringstream status;
    status << "converged: rms " << outcome.result.rmsResidual << " mm, " << counts.pointsUsed << " of "
           << counts.pointsFound << " points in " << counts.slicesUsed << " slices";
    SendToRobot(request.robot, outcome.imageFromRobot, status.str());
    outcome.context.outputs.emplace_back("igtl_server", request.robot.igtlServer);
  }
}

Request
RequestFromArguments(const Arguments & args)
{
  Request r;
  r.input = args.GetString("inputVolume");
  r.seriesUID = args.GetString("seriesUID");
  r.points = args.GetString("pointsFile");
  r.patternSource = args.GetString("pattern");
  if (args.Has("regionOfInterest"))
  {
    r.hasRegion = true;
    r.region = args.GetRegion("regionOfInterest");
  }
  r.algorithm = args.GetString("algorithm");
  r.frameAxis = args.GetString("frameAxis");
  r.noiseSigma = args.GetDouble("noiseSigma");
  r.timeLimit = args.GetDouble("timeLimit");
  r.robotFromDeviceFile = args.GetString("robotFromDevice");
  r.targets = args.GetPoints("targets");
  r.outputTransform = args.GetString("outputTransform");
  r.outputReport = args.GetString("outputReport");
  r.outputVolume = args.GetString("outputVolume");
  r.qcPicture = args.GetString("qcPicture");
  r.resampleSpacing = args.GetDouble("resampleSpacing");
  r.resampleRegion = args.GetString("resampleRegion");
  r.resampleGrid = args.GetString("resampleGrid");
  r.volumeCompression = args.GetString("volumeCompression");
  if (r.resampleRegion == "roi" && !r.hasRegion)
  {
    throw ToolError(ExitBadArguments,
                    "--resampleRegion roi needs --roi (the region of interest to clip the volume to)");
  }
  if (!r.input.empty() && !r.points.empty())
  {
    throw ToolError(ExitBadArguments, "give --input (an image) or --points (a points file), not both");
  }
  if (!r.seriesUID.empty() && r.input.empty())
  {
    throw ToolError(ExitBadArguments, "--seriesUID selects a series of a DICOM directory given with --input");
  }
  r.robot = RobotOutputsFromArguments(args, r.input, r.points);
  return r;
}

// The image with the frame, or a points file.
void
AddInputParameters(ParameterTable & t)
{
  Parameter p;
  t.AddGroup("Input", "The image with the frame, or a points file instead of an image.");
  t.Add({ "inputVolume",
          "input",
          'i',
          ParameterType::Image,
          "input",
          "Input volume",
          "A DICOM directory, one DICOM file, or a volume file (NRRD, NIfTI, MetaImage)." });
  t.Add({ "seriesUID",
          "seriesUID",
          0,
          ParameterType::String,
          "",
          "DICOM series UID",
          "The Series Instance UID to read when the DICOM directory holds several series." });
  p = { "pointsFile",
        "points",
        0,
        ParameterType::File,
        "input",
        "Points file",
        "Instead of an image: a CSV file with the header slice,x,y,z (LPS mm, one slice id per image plane), optional "
        "fiducial (pattern names) and nx,ny,nz (plane normal)." };
  p.fileExtensions = ".csv";
  t.Add(p);
  p = { "pattern",
        "pattern",
        'p',
        ParameterType::String,
        "",
        "Pattern",
        "The fiducial pattern: a built-in name (" + FiducialPattern::BuiltInNamesText() +
          ") or a pattern file (.json)." };
  p.defaultValue = "paper";
  t.Add(p);
  t.Add({ "regionOfInterest",
          "roi",
          0,
          ParameterType::Region,
          "",
          "Region of interest",
          "Only look for fiducials inside this box: centre and half-widths, LPS mm." });
}

// How the pose is found.
void
AddRegistrationParameters(ParameterTable & t)
{
  Parameter p;
  t.AddGroup("Registration", "How the pose is found.");
  p = { "algorithm",
        "algorithm",
        'a',
        ParameterType::StringEnumeration,
        "",
        "Algorithm",
        "robust: needs no labels or start, rejects stray blobs, uses every slice (default); paper1, paper2: the seed "
        "paper's algorithms 1 and 2 (local: started by Horn on the given labels, or else from the robust solver's "
        "labels and pose)." };
  p.defaultValue = "robust";
  p.elements = { "robust", "paper1", "paper2" };
  t.Add(p);
  p = { "frameAxis",
        "frameAxis",
        0,
        ParameterType::StringEnumeration,
        "",
        "Frame axis faces",
        "Which way the frame's +z axis faces in the patient (LPS: superior = +z, left = +x, posterior = +y). Decides "
        "between the poses a symmetric frame (e.g. the Z-frame) cannot tell apart; none: report them as ambiguous." };
  p.defaultValue = "none";
  p.elements = { "none", "superior", "inferior", "anterior", "posterior", "left", "right" };
  t.Add(p);
  p = { "noiseSigma",
        "noise",
        0,
        ParameterType::Float,
        "",
        "Centroid noise (mm)",
        "The centroid noise per in-plane axis, if known; 0 estimates it from the residuals." };
  p.defaultValue = "0";
  p.hasMinimum = true;
  p.minimum = 0;
  p.hasMaximum = true;
  p.maximum = 10;
  p.step = 0.05;
  t.Add(p);
  p = {
    "timeLimit",
    "timeLimit",
    0,
    ParameterType::Float,
    "",
    "Time limit (s)",
    "How long the search for the frame may run before it gives up (exit 8); 0: no limit. It also ends after a fixed "
    "number of hypotheses, the same on every machine."
  };
  p.defaultValue = std::to_string(static_cast<int>(DefaultTimeLimit));
  p.hasMinimum = true;
  p.minimum = 0;
  p.hasMaximum = true;
  p.maximum = 3600;
  p.step = 10;
  t.Add(p);
  p = { "robotFromDevice",
        "robotFromDevice",
        0,
        ParameterType::Transform,
        "input",
        "Robot from device",
        "The calibration robot_from_device (ITK transform file); without it the robot frame is the device frame." };
  p.fileExtensions = ".tfm,.h5,.mat,.txt";
  t.Add(p);
  p = { "targets",
        "target",
        't',
        ParameterType::Point,
        "",
        "Targets",
        "Points in the image (LPS mm) where the report predicts the target registration error." };
  p.multiple = true;
  t.Add(p);
}

// The input resampled into robot coordinates, and how.
void
AddResampledVolumeParameters(ParameterTable & t)
{
  Parameter p;
  p = { "outputVolume",
        "outputVolume",
        0,
        ParameterType::Image,
        "output",
        "Volume in robot coordinates",
        "The input resampled onto a grid in robot coordinates." };
  p.reference = "inputVolume";
  t.Add(p);
  p = { "resampleSpacing",
        "resampleSpacing",
        0,
        ParameterType::Float,
        "",
        "Resampled spacing (mm)",
        "An isotropic spacing for --outputVolume (interpolated); 0 keeps the input's spacing (--resampleGrid input: "
        "the input's own voxels, copied; robot: each robot axis that of the image axis nearest it)." };
  p.defaultValue = "0";
  p.hasMinimum = true;
  p.minimum = 0;
  p.hasMaximum = true;
  p.maximum = 10;
  p.step = 0.1;
  t.Add(p);
  p = { "resampleRegion",
        "resampleRegion",
        0,
        ParameterType::StringEnumeration,
        "",
        "Resampled region",
        "What --outputVolume covers: input, the whole input (its footprint in robot coordinates); frame, the box "
        "of the frame's fiducials and 10 mm around them; roi, the --roi box." };
  p.defaultValue = "input";
  p.elements = { "input", "frame", "roi" };
  t.Add(p);
  p = { "resampleGrid",
        "resampleGrid",
        0,
        ParameterType::StringEnumeration,
        "",
        "Resampled grid",
        "The grid of --outputVolume: input (the default), the input's own voxels placed in robot coordinates, "
        "copied without interpolation: the same size, spacing and values, its axes turned with the frame (what "
        "3D Slicer does when it hardens a transform); robot, a grid along the robot's axes (index axes = robot "
        "axes), each voxel interpolated: the bounding box of the turned input, several times its voxels when "
        "the frame is turned." };
  p.defaultValue = "input";
  p.elements = { "input", "robot" };
  t.Add(p);
  p = { "volumeCompression",
        "volumeCompression",
        0,
        ParameterType::StringEnumeration,
        "",
        "Volume compression",
        "How --outputVolume is compressed: none (fastest, the default), fast (gzip level 1: a fraction of the "
        "resampling's time), small (gzip level 6: several times the resampling's time for a few per cent "
        "less on noisy CT)." };
  p.defaultValue = "none";
  p.elements = { "none", "fast", "small" };
  t.Add(p);
}

// What is written.
void
AddOutputParameters(ParameterTable & t)
{
  Parameter p;
  t.AddGroup("Output",
             "What is written; nothing is written when the registration fails, only the report and the QC "
             "picture when it is ambiguous.");
  p = { "outputTransform",
        "outputTransform",
        'o',
        ParameterType::Transform,
        "output",
        "Output transform",
        "image_from_robot as an ITK transform file (.tfm, .h5, .mat): resamples the image into robot coordinates, "
        "and is what 3D Slicer expects." };
  p.fileExtensions = ".tfm,.h5,.mat,.txt";
  p.reference = "inputVolume";
  t.Add(p);
  p = { "outputReport",
        "report",
        'r',
        ParameterType::File,
        "output",
        "Report",
        "The JSON report (schema curve-fiducial-registration-report/1, docs/report-schema.md)." };
  p.fileExtensions = ".json";
  t.Add(p);
  AddResampledVolumeParameters(t);
  p = { "qcPicture",
        "qcPicture",
        'q',
        ParameterType::File,
        "output",
        "QC picture",
        "A PNG montage of the slices used: the image, the detected centroids, the registered frame's predicted "
        "crossings, labelled, and the rejected blobs. Check it before trusting the transform." };
  p.fileExtensions = ".png";
  t.Add(p);
}

// Progress reporting.
void
AddAdvancedParameters(ParameterTable & t)
{
  Parameter p;
  t.AddGroup("Advanced", "Progress reporting.", true);
  p = { "progress",
        "progress",
        0,
        ParameterType::StringEnumeration,
        "",
        "Progress",
        "auto: 3D Slicer's filter-progress lines when run by Slicer or when standard output is not a terminal, "
        "else a progress bar on standard error; slicer, bar or none to choose." };
  p.defaultValue = "auto";
  p.elements = { "auto", "slicer", "bar", "none" };
  t.Add(p);
}

} // namespace

void
RunDemoRegistration(const Arguments & args, ProgressReporter & progress, DemoRegistration & demo)
{
  Request request = RequestFromArguments(args);
  request.input = demo.input;
  if (request.targets.empty())
  {
    request.targets = demo.targets;
  }
  request.outputTransform = args.Has("outputTransform") ? request.outputTransform : demo.outputTransform;
  request.outputReport = args.Has("outputReport") ? request.outputReport : demo.outputReport;
  request.qcPicture = args.Has("qcPicture") ? request.qcPicture : demo.qcPicture;
  Outcome outcome;
  Run(request, progress, outcome);
  demo.targets = request.targets;
  demo.outputTransform = request.outputTransform;
  demo.outputReport = request.outputReport;
  demo.qcPicture = request.qcPicture;
  demo.summary = RegistrationSummary(outcome.pattern, outcome.slices, outcome.result, outcome.context);
  demo.result = outcome.result;
}

void
CommitFiles(const std::vector<std::pair<std::string, std::string>> & temporaryToFinal)
{
  for (std::size_t i = 0; i < temporaryToFinal.size(); ++i)
  {
    try
    {
      // Flushed, renamed, the directory flushed: the outputs are on the disk when we exit 0.
      CommitTemporary(temporaryToFinal[i].first, temporaryToFinal[i].second);
    }
    catch (const std::exception & e)
    {
      for (std::size_t j = i + 1; j < temporaryToFinal.size(); ++j)
      {
        DiscardTemporary(temporaryToFinal[j].first);
      }
      throw ToolError(ExitOutputFailed, e.what());
    }
  }
}

ParameterTable
RegistrationParameters()
{
  ParameterTable t;
  t.executable = "CurveFiducialRegistration";
  t.title = "Curve Fiducial Registration";
  t.category = "Registration";
  t.description =
    "Registers a CT or MR image (or fiducial centroids measured elsewhere) to a surgical robot through the "
    "line and helix fiducials of a frame fixed to it. Writes image_from_robot as an ITK transform file "
    "(load it in 3D Slicer), a JSON report and optional QC pictures. With no arguments: a demo on a phantom.";
  t.acknowledgements =
    "After Lee, Shin, An and Joo, Numerical Algorithms of Image Registration for Intra-Cavity Surgical Robots.";

  AddInputParameters(t);
  AddRegistrationParameters(t);
  AddOutputParameters(t);
  AddRobotOutputParameters(t);
  AddRegistrationReturnParameters(t);

  AddAdvancedParameters(t);
  return t;
}

int
RunRegistrationTool(int argc, const char * const * argv, const DemoFunction & demo)
{
  return RunTool(
    RegistrationParameters(),
    argc,
    argv,
    [&demo](const Arguments & args, ReturnValues & values) -> int {
      const ProgressReporter::Mode mode = ProgressReporter::ModeFromString(args.GetString("progress"));
      // Only a bare call is the demo: 3D Slicer always passes the defaults, and must never get
      // the demo phantom's transform back for a missing input.
      if (args.tokens == 0)
      {
        return demo(args, mode);
      }
      Outcome outcome;
      try
      {
        if (!args.Has("inputVolume") && !args.Has("pointsFile"))
        {
          throw ToolError(ExitBadArguments,
                          "no input: give --input (a DICOM directory, a DICOM file or a volume file) or "
                          "--points (a points file); the demo runs only without any argument");
        }
        const Request    request = RequestFromArguments(args);
        ProgressReporter progress(mode, { { "Reading", 2 }, { "Registering", 4 }, { "Writing", 1 } });
        Run(request, progress, outcome);
      }
      catch (const ToolError & e)
      {
        if (outcome.registration)
        {
          SetRegistrationReturnValues(values, outcome.slices, outcome.result, outcome.context);
        }
        SetFailureReturnValues(values, e);
        throw;
      }
      SetRegistrationReturnValues(values, outcome.slices, outcome.result, outcome.context);
      std::cout << RegistrationSummary(outcome.pattern, outcome.slices, outcome.result, outcome.context) << std::endl;
      return ExitSuccess;
    },
    false);
}

} // namespace cli
} // namespace cfr
