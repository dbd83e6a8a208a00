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
#include "cfrFileOutputs.h"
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
Exists(const std::string & path)
{
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

// The largest pattern the tool takes: 200 fiducials register in about a minute of one core
// (README, "Large patterns"), the default time limit; the pattern's twins grow as its square.
constexpr std::size_t MaxPatternFiducials = 200;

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
  std::string          frameFacing; // "<fiducial or axis>=<direction>", or empty
  double               noiseSigma = 0;
  double               timeLimit = DefaultTimeLimit; // seconds; 0: none
  std::string          robotFromDeviceFile;
  std::vector<Vector3> targets;
  RegistrationOutputs  outputs; // read and checked before the work, written after it
};

// ---- The steps of a run, in order -------------------------------------------------------

// The resampled volume's grid, before any pixel is read (itk::ResampledGridRefusal).
void
CheckResampledGrid(const Request & request, const Outcome & outcome, const itk::ImageBase<3> * input)
{
  const ResampledVolume * volume = RequestedVolume(request.outputs);
  if (!volume)
  {
    return;
  }
  itk::ResampledGridRequest grid;
  grid.grid = volume->grid;
  grid.gridName = GridAxesName(volume->grid);
  grid.regionName = ResampleRegionName(volume->region);
  grid.spacing = volume->spacing;
  grid.outputPath = volume->path;
  if (volume->region == ResampleRegion::Frame)
  {
    const auto box = itk::FrameBoxInRobot(outcome.pattern, outcome.context.robotFromDevice);
    for (unsigned d = 0; d < 3; ++d)
    {
      grid.clipExtent[d] = box.second(d) - box.first(d);
    }
  }
  else if (volume->region == ResampleRegion::Roi)
  {
    grid.clipExtent.fill(2 * request.region.radius.norm()); // the box's diagonal, however it is turned
  }
  const std::string refusal = itk::ResampledGridRefusal(input, grid);
  if (!refusal.empty())
  {
    throw ToolError(ExitBadArguments, refusal);
  }
}

// A built-in name is an argument; a file that does not parse is an input. A pattern over
// MaxPatternFiducials is refused before any work: the search's steps grow as its square.
FiducialPattern
LoadRequestedPattern(const Request & request)
{
  FiducialPattern pattern;
  try
  {
    pattern = LoadPattern(request.patternSource);
  }
  catch (const PatternError & e)
  {
    throw ToolError(Exists(request.patternSource) ? ExitUnreadableInput : ExitBadArguments,
                    std::string("--pattern: ") + e.what() +
                      "; give a built-in name or a pattern file (docs/pattern-format.md)");
  }
  if (pattern.size() > MaxPatternFiducials)
  {
    throw ToolError(ExitBadArguments,
                    "--pattern " + request.patternSource + ": " + std::to_string(pattern.size()) +
                      " fiducials, over the limit of " + std::to_string(MaxPatternFiducials) +
                      " the tool registers within its time limit (the search grows as the square of the "
                      "fiducials); give a frame of at most " +
                      std::to_string(MaxPatternFiducials) + " fiducials");
  }
  return pattern;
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
  if (!request.frameFacing.empty())
  {
    OrientationHint hint;
    try
    {
      hint = FacingHint(pattern, request.frameFacing);
    }
    catch (const std::invalid_argument & e)
    {
      throw ToolError(ExitBadArguments, std::string("--frameFacing: ") + e.what());
    }
    registration->AddOrientationHint(hint.deviceAxis, hint.imageDirection);
  }
}

// What the failure messages name.
RegistrationAsked
Asked(const Request & request, const Outcome & outcome)
{
  return { outcome.context.input, outcome.pattern,   request.patternSource,
           request.hasRegion,     request.timeLimit, request.points.empty() };
}

// What a refused registration found, for the outputs written on a refusal and the summary.
template <typename TRegistration>
void
KeepRefused(const TRegistration * registration, itk::ProcessObject * filter, Outcome & outcome)
{
  outcome.slices = registration->GetCandidates()->ToObservations();
  outcome.result = registration->GetResult();
  outcome.registration = filter;
}

// The points' registration; each way it can end without a pose becomes its own exit code.
void
RunRegistration(CandidateRegistration * registration, const Request & request, Outcome & outcome,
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
    KeepRefused(registration, registration, outcome);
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
  registration->SetKeepVolume(request.outputs.NeedImage());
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
    if (dynamic_cast<const itk::CurveFiducialRegistrationException *>(&e))
    {
      outcome.image = registration->GetImage(); // the QC picture shows the refused pose on it
      outcome.context.sliceIndices = registration->GetSliceIndices();
      outcome.context.sliceIds = registration->GetSliceIds();
      KeepRefused(registration.GetPointer(), registration->GetRegistrationFilter(), outcome);
    }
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

RunInputs
InputsOf(const Request & request)
{
  return { request.input,     request.seriesUID, request.points, request.patternSource, request.robotFromDeviceFile,
           request.hasRegion, request.region };
}

// The exits of a registration that ran and found no pose to trust: written on as a refusal.
bool
IsRefusal(int code)
{
  return code == ExitNoFiducials || code == ExitRegistrationFailed || code == ExitRegistrationAmbiguous ||
         code == ExitSearchSpent;
}

// A refusal's status name, as --help lists them: exit 4 is "no-fiducials" without any candidate,
// else "no-frame" (the solver's, or too few candidates in an image: FewestFrameCandidates).
std::string
RefusalStatus(int code, const Outcome & outcome)
{
  if (code == ExitNoFiducials)
  {
    return CountFit(outcome.slices, outcome.result).pointsFound == 0 ? "no-fiducials" : ToString(PoseStatus::NoFrame);
  }
  return ToString(outcome.result.status);
}

/** One registration run: check, read, register, write (on a refusal only what shows why). */
void
Run(const Request & request, ProgressReporter & progress, Outcome & outcome)
{
  const auto start = std::chrono::steady_clock::now();
  request.outputs.Check(InputsOf(request)); // a typo in an output path should not cost a long detection
  outcome.pattern = LoadRequestedPattern(request);
  outcome.context = ContextFromRequest(request);
  try
  {
    if (!request.points.empty())
    {
      RegisterPoints(request, progress, outcome);
    }
    else
    {
      RegisterImage(request, progress, outcome);
    }
    RefuseDoubtfulPose(Asked(request, outcome), outcome.slices, outcome.result);
  }
  catch (const ToolError & e)
  {
    if (outcome.registration && IsRefusal(e.GetCode()))
    {
      outcome.context.refusal = { e.GetCode(), RefusalStatus(e.GetCode(), outcome), e.what() };
      request.outputs.Write(outcome, progress, start);
    }
    throw;
  }
  request.outputs.Write(outcome, progress, start);
  request.outputs.HandOn(outcome);
}

Request
RequestFromArguments(const Arguments & args, RegistrationOutputs outputs)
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
  r.frameFacing = args.GetString("frameFacing");
  r.noiseSigma = args.GetDouble("noiseSigma");
  r.timeLimit = args.GetDouble("timeLimit");
  r.robotFromDeviceFile = args.GetString("robotFromDevice");
  r.targets = args.GetPoints("targets");
  if (!r.input.empty() && !r.points.empty())
  {
    throw ToolError(ExitBadArguments, "give --input (an image) or --points (a points file), not both");
  }
  if (!r.seriesUID.empty() && r.input.empty())
  {
    throw ToolError(ExitBadArguments, "--seriesUID selects a series of a DICOM directory given with --input");
  }
  r.outputs = std::move(outputs);
  r.outputs.Read(args, InputsOf(r));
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
          "A DICOM directory (its subfolders searched too), a DICOMDIR, one DICOM file (single-frame, or an Enhanced "
          "CT/MR multi-frame file), or a volume file (NRRD, NIfTI, MetaImage)." });
  t.Add({ "seriesUID",
          "seriesUID",
          0,
          ParameterType::String,
          "",
          "DICOM series UID",
          "The Series Instance UID to read when the DICOM input holds several series; UID#stack for one stack of an "
          "Enhanced file that holds several (the tool lists them)." });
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

// Which way a symmetric frame faces: the hints that choose among the poses it cannot tell apart.
void
AddOrientationParameters(ParameterTable & t)
{
  Parameter p;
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
  t.Add({ "frameFacing",
          "frameFacing",
          0,
          ParameterType::String,
          "",
          "Fiducial faces",
          "With --frameAxis, for a frame with more symmetries than a half turn (brw): which way one fiducial faces "
          "from the frame's centre, as <fiducial>=<direction> (e.g. localizer3-diagonal=anterior), or a device axis "
          "(x=left, -y=anterior). The pose kept must meet both." });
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
  AddOrientationParameters(t);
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

} // namespace

void
RunDemoRegistration(const Arguments & args, ProgressReporter & progress, DemoRegistration & demo)
{
  Arguments withFiles = args; // the demo's files, unless given
  for (const auto & [name, file] : { std::pair<std::string, std::string *>{ "outputTransform", &demo.outputTransform },
                                     { "outputReport", &demo.outputReport },
                                     { "qcPicture", &demo.qcPicture } })
  {
    if (args.Has(name))
    {
      *file = args.GetString(name);
    }
    withFiles.given[name] = { *file };
  }
  Request request = RequestFromArguments(withFiles, StandardRegistrationOutputs());
  request.input = demo.input;
  if (request.targets.empty())
  {
    request.targets = demo.targets;
  }
  Outcome outcome;
  Run(request, progress, outcome);
  demo.targets = request.targets;
  demo.summary = RegistrationSummary(outcome.pattern, outcome.slices, outcome.result, outcome.context);
  demo.result = outcome.result;
}

RegistrationOutputs
StandardRegistrationOutputs()
{
  RegistrationOutputs outputs;
  outputs.Add(MakeTransformFileOutput());
  outputs.Add(MakeReportOutput());
  outputs.Add(MakeResampledVolumeOutput());
  outputs.Add(MakeQCPictureOutput());
  outputs.Add(MakeOpenIGTLinkOutput());
  outputs.Add(MakeRegistrationObjectOutput());
  return outputs;
}

ParameterTable
RegistrationParameters(const RegistrationOutputs & outputs)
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
  outputs.AddParameters(t);
  AddRegistrationReturnParameters(t, outputs.Failures());

  ProgressReporter::AddParameters(t);
  return t;
}

int
RunRegistrationTool(int argc, const char * const * argv, const DemoFunction & demo, RegistrationOutputs outputs)
{
  const std::vector<EnumName<ExitCode>> failures = outputs.Failures();
  return RunTool(
    RegistrationParameters(outputs),
    argc,
    argv,
    [&](const Arguments & args, ReturnValues & values) -> int {
      const ProgressReporter::Mode mode = ProgressReporter::ModeFromString(args.GetString("progress"));
      // Only a bare call is the demo: 3D Slicer always passes the defaults, and must never get
      // the demo phantom's transform back for a missing input.
      if (args.tokens == 0 && demo)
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
        const Request    request = RequestFromArguments(args, std::move(outputs));
        ProgressReporter progress(mode, { { "Reading", 2 }, { "Registering", 4 }, { "Writing", 1 } });
        Run(request, progress, outcome);
      }
      catch (const ToolError & e)
      {
        if (outcome.registration)
        {
          SetRegistrationReturnValues(values, outcome.slices, outcome.result, outcome.context);
        }
        SetFailureReturnValues(values, e, failures);
        // Once the registration ran its figures stand, whatever ended the run.
        if (outcome.registration)
        {
          std::cout << RegistrationSummary(outcome.pattern, outcome.slices, outcome.result, outcome.context)
                    << std::endl;
        }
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
