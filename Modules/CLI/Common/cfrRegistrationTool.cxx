/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRegistrationTool.h"

#include "cfrFileUtilities.h"

#include "cfrOrientationChoice.h"
#include "cfrFileOutputs.h"
#include "cfrPatternFile.h"
#include "cfrPointsFile.h"
#include "cfrProgressReporter.h"
#include "cfrRegistrationReport.h"
#include "cfrRegistrationReturns.h"
#include "cfrRobotOutputs.h"
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialImageRegistrationFilter.h"
#include "itkCurveFiducialPhantomGenerator.h"
#include "itkCurveFiducialPixelTypes.h"
#include "itkCurveFiducialTransformFile.h"
#include "itkDicomSeriesVolumeKeeper.h"
#include "itkResampleIntoRobotFrameImageFilter.h"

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
constexpr double Pi = 3.14159265358979323846;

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

// DICOM Part 10 files carry "DICM" after a 128-byte preamble, whatever their name.
bool
IsDicomFile(const std::string & path)
{
  std::ifstream in(path, std::ios::binary);
  char          magic[132] = {};
  return in.read(magic, sizeof magic) && std::string(magic + 128, 4) == "DICM";
}

std::string
Directory(const std::string & path)
{
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : (slash == 0 ? std::string("/") : path.substr(0, slash));
}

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
  RegistrationOutputs  outputs; // read and checked before the work, written after it
};

// ---- The steps of a run, in order -------------------------------------------------------

// The resampled volume's grid, before the registration: it depends on the pose, so it is
// judged at its largest for any pose (MostRobotFrameGridVoxels), within the filter's limit.
// Written as NRRD it is computed slab by slab; another format may hold it whole in memory.
// `input`: the input's grid (its pixels need not be read yet).
void
CheckResampledGrid(const Request & request, const Outcome & outcome, const itk::ImageBase<3> * input)
{
  const ResampledVolume * volume = RequestedVolume(request.outputs);
  if (!volume)
  {
    return;
  }
  using Resampler = itk::ResampleIntoRobotFrameImageFilter<itk::CurveFiducialImageType>; // its limit, whatever the type
  const auto            grid = volume->grid;
  constexpr double      unbounded = std::numeric_limits<double>::infinity();
  std::array<double, 3> clip = { unbounded, unbounded, unbounded };
  if (volume->region == ResampleRegion::Frame)
  {
    const auto box = itk::FrameBoxInRobot(outcome.pattern, outcome.context.robotFromDevice);
    for (unsigned d = 0; d < 3; ++d)
    {
      clip[d] = box.second(d) - box.first(d);
    }
  }
  else if (volume->region == ResampleRegion::Roi)
  {
    clip.fill(2 * request.region.radius.norm()); // the box's diagonal, however it is turned
  }
  double     pixelBytes = 0;
  const auto voxels = [&](double spacing) {
    double n = 0;
    itk::VisitCurveFiducialImage(input, [&](const auto * image) {
      n = itk::MostRobotFrameGridVoxels(image, grid, spacing, clip);
      pixelBytes = sizeof(*image->GetBufferPointer());
    });
    return n;
  };
  const std::string & path = volume->path;
  const bool          wholeInMemory = path.size() < 5 || path.compare(path.size() - 5, 5, ".nrrd") != 0;
  const auto          fits = [&](double spacing) {
    const double n = voxels(spacing);
    return n <= Resampler::MaximumNumberOfVoxels &&
           (!wholeInMemory || itk::MemoryShortfall(static_cast<std::uint64_t>(n * pixelBytes)).empty());
  };
  if (fits(volume->spacing))
  {
    return;
  }
  // The smallest isotropic spacing that fits, to two digits, rounded up.
  double lo = 1e-6, hi = 1e6;
  for (int i = 0; i < 100 && hi / lo > 1.001; ++i)
  {
    const double mid = std::sqrt(lo * hi);
    (fits(mid) ? hi : lo) = mid;
  }
  const double       unit = std::pow(10.0, std::floor(std::log10(hi)) - 1);
  std::ostringstream what;
  what << "--resampleSpacing " << volume->spacing << " mm";
  if (volume->spacing == 0)
  {
    what << " (the input's spacing)";
  }
  what << ": the volume resampled into robot coordinates (--resampleGrid " << GridAxesName(grid)
       << ", --resampleRegion " << ResampleRegionName(volume->region) << ") could need ";
  if (std::isfinite(voxels(volume->spacing)))
  {
    what << std::setprecision(3) << voxels(volume->spacing) << " voxels, whatever the pose; ";
  }
  else
  {
    what << "more voxels than can be counted; ";
  }
  if (voxels(volume->spacing) > Resampler::MaximumNumberOfVoxels)
  {
    what << "more than " << Resampler::MaximumNumberOfVoxels << " are refused";
  }
  else
  {
    what << volume->path << " is not .nrrd, so the whole grid is held in memory: "
         << itk::MemoryShortfall(static_cast<std::uint64_t>(voxels(volume->spacing) * pixelBytes));
  }
  what << "; give --resampleSpacing " << std::ceil(hi / unit) * unit << " or more"
       << (volume->region == ResampleRegion::Input ? ", or clip it with --resampleRegion frame" : "");
  throw ToolError(ExitBadArguments, what.str());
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

// The input read whole, or, given a consumer, slice by slice into it (null when it must be read
// whole after all: a volume file, or a series that needs float after its first slice).
ImagePointer
ReadInputImage(const Request & request, ProgressReporter & progress, RegistrationContext & context,
               itk::DicomSeriesSliceConsumer * consumer = nullptr)
{
  if (!Exists(request.input))
  {
    throw ToolError(
      ExitUnreadableInput,
      "--input " + request.input +
        " does not exist; give a DICOM directory, a DICOM file or a volume file (NRRD, NIfTI, MetaImage)");
  }
  progress.StartStage("Reading",
                      "Reading " + request.input +
                        (consumer ? " and detecting the fiducial cross-sections slice by slice" : ""));
  ImagePointer image;
  try
  {
    itk::Command::Pointer command = progress.MakeCommand();
    image = consumer ? itk::StreamCurveFiducialImageSlices(request.input, request.seriesUID, *consumer, command)
                     : itk::ReadCurveFiducialImageInStoredType(request.input, request.seriesUID, command);
  }
  catch (const ToolError &)
  {
    throw; // the consumer's refusal of the grid (CheckResampledGrid), with its own exit code
  }
  catch (const itk::ExceptionObject & e)
  {
    const std::string what = e.GetDescription();
    throw ToolError(ExitUnreadableInput,
                    "--input " + request.input + ": " + what +
                      (what.find("Series Instance UID") != std::string::npos ? "(give it with --seriesUID)" : ""));
  }
  catch (const std::exception & e)
  {
    throw ToolError(ExitUnreadableInput, "--input " + request.input + ": " + e.what());
  }
  progress.EndStage();
  if (!image)
  {
    return image;
  }
  // What the read warned about goes to the user now and into the report.
  context.inputWarnings = itk::ReadWarnings(image);
  for (const std::string & w : context.inputWarnings)
  {
    std::cerr << "CurveFiducialRegistration: warning: " << w << std::endl;
  }
  context.input = request.input;
  context.seriesUID = request.seriesUID;
  context.inputKind =
    IsDirectory(request.input) ? "dicom-directory" : (IsDicomFile(request.input) ? "dicom-file" : "volume");
  return image;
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

// What both registration filters take alike.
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

std::string
Seconds(double seconds)
{
  std::ostringstream out;
  out << seconds << " s";
  return out.str();
}

// What to do when the search ended unfinished: more time only when the time limit ended it.
std::string
BudgetAdvice(const Request & request, const SearchSummary & search)
{
  const std::string roi = "restrict --roi to the frame, and check that the frame is in the slices given";
  if (request.timeLimit > 0 && search.spent.rfind("the time limit", 0) == 0)
  {
    return "; allow more time with --timeLimit (now " + Seconds(request.timeLimit) + "), or " + roi;
  }
  return "; " + roi;
}

std::string
RegionHint(const Request & request, const FiducialPattern & pattern)
{
  return "; check that the frame is in the image, the pattern (--pattern " + pattern.GetName() + ", tube " +
         std::to_string(pattern.GetTubeDiameter()) + " mm) and the region (--roi)";
}

// Runs the registration; each way it can end without a pose becomes its own exit code.
template <typename TRegistration>
void
RunRegistration(TRegistration * registration, const Request & request, const FiducialPattern & pattern,
                const RegistrationContext & context, ProgressReporter & progress, const std::string & comment)
{
  progress.StartStage("Registering", comment);
  registration->AddObserver(itk::ProgressEvent(), progress.MakeCommand());
  try
  {
    registration->Update();
  }
  catch (const itk::CurveFiducialRegistrationException &)
  {
    const itk::FiducialCandidateSet * candidates = registration->GetCandidates();
    const std::size_t                 found = candidates->GetNumberOfCandidates();
    if (found == 0)
    {
      throw ToolError(ExitNoFiducials,
                      context.input + ": no fiducial cross-sections found" +
                        std::string(request.hasRegion ? " inside the region of interest" : "") +
                        RegionHint(request, pattern));
    }
    const PoseResult & result = registration->GetResult();
    const std::string  counts =
      " (" + std::to_string(found) + " candidates in " + std::to_string(candidates->GetSlices().size()) + " slices)";
    switch (result.status)
    {
      case PoseStatus::NoFrame:
        throw ToolError(ExitNoFiducials,
                        context.input + ": " + result.message + counts +
                          "; check that the frame is in the slices given (and inside --roi) and that --pattern " +
                          pattern.GetName() + " is the frame imaged");
      case PoseStatus::PatternMismatch:
        throw ToolError(ExitRegistrationFailed,
                        context.input + ": " + result.message + counts + " Check --pattern (" + pattern.GetName() +
                          "), and --noise if given");
      case PoseStatus::BudgetSpent:
        throw ToolError(ExitSearchSpent,
                        context.input + ": " + result.message + counts + BudgetAdvice(request, result.search));
      default:
        throw ToolError(ExitRegistrationFailed,
                        context.input + ": the registration " + ToString(result.status) + ": " + result.message +
                          counts + "; check --pattern, --roi and that the whole frame is imaged");
    }
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ToolError(ExitNoFiducials, "--input " + context.input + ": fiducial detection failed: " + e.GetDescription());
  }
  progress.EndStage();
}

// A pose the filter output but the tool will not write: ambiguous (the report and the QC picture,
// which show every pose, are written first by the caller) or not converged.
void
RefuseDoubtfulPose(const Outcome & outcome)
{
  const PoseResult & result = outcome.result;
  if (result.status == PoseStatus::Ambiguous)
  {
    throw ToolError(
      ExitRegistrationAmbiguous,
      outcome.context.input + ": the registration is ambiguous: " + result.message + " (" +
        std::to_string(result.alternatives.size() + 1) +
        " poses fit about equally well; the report lists them, no transform is written); if the frame is "
        "symmetric, say which way its +z axis faces with --frameAxis (e.g. superior); else image more of the "
        "frame or restrict --roi");
  }
  if (!result.Succeeded())
  {
    std::size_t found = 0;
    for (const SliceObservation & s : outcome.slices)
    {
      found += s.points.size();
    }
    throw ToolError(ExitRegistrationFailed,
                    outcome.context.input + ": the registration " + ToString(result.status) + ": " + result.message +
                      " (" + std::to_string(found) + " candidates in " + std::to_string(outcome.slices.size()) +
                      " slices); check --pattern, --roi and that the whole frame is imaged");
  }
}

template <typename TRegistration>
void
KeepResults(const TRegistration * registration, Outcome & outcome)
{
  outcome.slices = registration->GetCandidates()->ToObservations();
  outcome.result = registration->GetResult();
  outcome.registration = const_cast<TRegistration *>(registration);
  outcome.imageFromRobot = registration->GetImageFromRobot();
  outcome.transformOutput = const_cast<TRegistration *>(registration)->GetTransformOutput();
}

template <typename TImage>
using ImageRegistration = itk::CurveFiducialImageRegistrationFilter<TImage>;

// The composite filter (detection and registration) on the image, in its type, configured.
template <typename TImage>
typename ImageRegistration<TImage>::Pointer
MakeImageRegistration(const TImage * image, const Request & request, const Outcome & outcome)
{
  auto registration = ImageRegistration<TImage>::New();
  registration->SetInput(image);
  Configure(registration.GetPointer(), request, outcome.pattern, outcome.context);
  if (request.hasRegion)
  {
    registration->SetRegionOfInterest(request.region);
  }
  return registration;
}

// The composite filter's update (detection, unless done slice by slice, and the pose), kept.
template <typename TImage>
void
SolveImageRegistration(ImageRegistration<TImage> * registration, const Request & request, ProgressReporter & progress,
                       Outcome & outcome, const std::string & comment)
{
  RunRegistration(registration, request, outcome.pattern, outcome.context, progress, comment);
  // A DICOM slice is named by its file.
  const std::vector<std::string> files = itk::SliceFiles(outcome.image);
  for (const itk::FiducialCandidateSlice & s : registration->GetCandidates()->GetSlices())
  {
    outcome.context.sliceIndices.push_back(s.sliceIndex);
    if (s.sliceIndex >= 0 && static_cast<std::size_t>(s.sliceIndex) < files.size())
    {
      outcome.context.sliceIds.push_back(std::filesystem::path(files[s.sliceIndex]).filename().string());
    }
  }
  KeepResults(registration, outcome);
}

/** Detection while the series is decoded: the composite filter of the grid's pixel type fed
 * each slice as it arrives (BeginSlices, AddSlice); the volume is held only if kept around it
 * (itk::DicomSeriesVolumeKeeper). The resampled grid is judged first, as the stored read does. */
class StreamedRegistration : public itk::DicomSeriesSliceConsumer
{
public:
  StreamedRegistration(const Request & request, const Outcome & outcome)
    : m_Request(request)
    , m_Outcome(outcome)
  {}

  void
  Begin(itk::ImageBase<3> * grid) override
  {
    CheckResampledGrid(m_Request, m_Outcome, grid); // before any slice is decoded
    itk::VisitCurveFiducialImage(grid, [this](const auto * image) {
      auto registration = MakeImageRegistration(image, m_Request, m_Outcome);
      registration->BeginSlices();
      this->Filter(image) = registration;
    });
  }
  void
  Slice(itk::IndexValueType k, const short * pixels) override
  {
    m_Short->AddSlice(k, pixels);
  }
  void
  Slice(itk::IndexValueType k, const unsigned short * pixels) override
  {
    m_UnsignedShort->AddSlice(k, pixels);
  }
  void
  Slice(itk::IndexValueType k, const float * pixels) override
  {
    m_Float->AddSlice(k, pixels);
  }

  /** The pose from the slices' candidates (outcome.image: the grid given to Begin). */
  void
  Solve(ProgressReporter & progress, Outcome & outcome)
  {
    itk::VisitCurveFiducialImage(outcome.image, [&](const auto * image) {
      SolveImageRegistration(this->Filter(image).GetPointer(),
                             m_Request,
                             progress,
                             outcome,
                             "Solving for the pose (" + m_Request.algorithm + ")");
    });
  }

private:
  template <typename TPixel>
  using Filter3 = ImageRegistration<itk::Image<TPixel, 3>>;

  typename Filter3<short>::Pointer &
  Filter(const itk::Image<short, 3> *)
  {
    return m_Short;
  }
  typename Filter3<unsigned short>::Pointer &
  Filter(const itk::Image<unsigned short, 3> *)
  {
    return m_UnsignedShort;
  }
  typename Filter3<float>::Pointer &
  Filter(const itk::Image<float, 3> *)
  {
    return m_Float;
  }

  const Request &                  m_Request;
  const Outcome &                  m_Outcome;
  Filter3<short>::Pointer          m_Short;
  Filter3<unsigned short>::Pointer m_UnsignedShort;
  Filter3<float>::Pointer          m_Float;
};

void
RegisterImage(const Request & request, ProgressReporter & progress, Outcome & outcome)
{
  // A DICOM input is detected slice by slice as it is decoded (the same candidates, less than
  // half the CPU of reading the volume first; docs/performance.md, session 6); a resampled
  // volume or a QC picture needs the pixels after the pose: the slices are then also kept in the
  // volume as they stream (the stored read's volume, read once; session 7).
  if (IsDirectory(request.input) || IsDicomFile(request.input))
  {
    StreamedRegistration         streamed(request, outcome);
    itk::DicomSeriesVolumeKeeper keeper(streamed);
    const bool                   keep = request.outputs.NeedImage();
    outcome.image = ReadInputImage(
      request, progress, outcome.context, keep ? static_cast<itk::DicomSeriesSliceConsumer *>(&keeper) : &streamed);
    if (outcome.image)
    {
      streamed.Solve(progress, outcome);
      return;
    }
  } // a series that widens to float after its first slice: its partial slices released, read whole
  outcome.image = ReadInputImage(request, progress, outcome.context);
  CheckResampledGrid(request, outcome, outcome.image);
  itk::VisitCurveFiducialImage(outcome.image, [&](const auto * image) {
    auto registration = MakeImageRegistration(image, request, outcome);
    SolveImageRegistration(registration.GetPointer(),
                           request,
                           progress,
                           outcome,
                           "Detecting the fiducial cross-sections and solving for the pose (" + request.algorithm +
                             ")");
  });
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
  RunRegistration(registration.GetPointer(),
                  request,
                  outcome.pattern,
                  outcome.context,
                  progress,
                  "Solving for the pose (" + request.algorithm + ")");
  KeepResults(registration.GetPointer(), outcome);
}

RunInputs
InputsOf(const Request & request)
{
  return { request.input,     request.seriesUID, request.points, request.patternSource, request.robotFromDeviceFile,
           request.hasRegion, request.region };
}

/** One registration run: check, read, register, write. */
void
Run(const Request & request, ProgressReporter & progress, Outcome & outcome)
{
  const auto start = std::chrono::steady_clock::now();
  request.outputs.Check(InputsOf(request)); // a typo in an output path should not cost a long detection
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
    request.outputs.Write(outcome, progress, start, true);
  }
  RefuseDoubtfulPose(outcome);
  request.outputs.Write(outcome, progress, start, false);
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

double
RotationAngleDegrees(const Matrix3 & a, const Matrix3 & b)
{
  return VectorFromRotation(a.transpose() * b).norm() * 180 / Pi;
}

// The demo's directory: a new one in $TMPDIR (or /tmp).
std::string
DemoDirectory()
{
  const char * tmp = std::getenv("TMPDIR");
  std::string  pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/CurveFiducialDemo-XXXXXX";
  if (!mkdtemp(&pattern[0]))
  {
    throw ToolError(ExitOutputFailed,
                    "cannot create a temporary directory in " + Directory(pattern) +
                      "; set TMPDIR to a writable directory");
  }
  return pattern;
}

// A tilted, rolled, shifted frame in a CT: the truth the registration must recover.
RigidTransform
DemoImageFromDevice()
{
  RigidTransform imageFromDevice;
  imageFromDevice.R =
    (Eigen::AngleAxisd(35 * Pi / 180, Vector3::UnitZ()) * Eigen::AngleAxisd(12 * Pi / 180, Vector3::UnitX()))
      .toRotationMatrix();
  imageFromDevice.b = Vector3(12.0, -8.0, 40.0);
  return imageFromDevice;
}

// The demo's phantom as a DICOM series and its truth in `directory`; returns the series' directory.
std::string
WriteDemoPhantom(const std::string & directory, itk::CurveFiducialPhantomGenerator * generator,
                 ProgressReporter & progress)
{
  progress.StartStage("Phantom", "Rendering a CT phantom of pattern " + generator->GetPattern().GetName());
  generator->SetModality(itk::CurveFiducialPhantomGenerator::Modality::CT);
  generator->SetSize({ { 112, 112, 48 } });
  generator->SetSpacing(Vector3(0.7, 0.7, 1.5));
  generator->SetTissue(true);
  generator->SetSeed(2026);
  itk::CurveFiducialImageType::Pointer phantom = generator->Generate();
  progress.Update(0.7);
  const std::string      dicom = directory + "/dicom";
  itk::DicomWriteOptions dicomOptions;
  dicomOptions.seriesDescription = "CurveFiducialRegistration demo phantom";
  itk::WriteDicomSeries(phantom, dicom, dicomOptions);
  generator->WriteTruth(directory + "/truth.json", directory + "/truth_image_from_device.tfm");
  progress.EndStage();
  return dicom;
}

// The recovered pose, and the error at each target, against the phantom's truth.
void
PrintDemoComparison(const RigidTransform & imageFromDevice, const Request & request, const Outcome & outcome)
{
  const RigidTransform estimate = outcome.result.deviceFromImage.Inverse();
  std::cout << std::fixed << std::setprecision(3);
  std::cout << "Recovered against the truth (image_from_device):\n"
            << "  truth      " << DescribeRigidTransform(imageFromDevice) << "\n"
            << "  recovered  " << DescribeRigidTransform(estimate) << "\n"
            << "  error      rotation " << RotationAngleDegrees(imageFromDevice.R, estimate.R) << " deg, translation "
            << (imageFromDevice.b - estimate.b).norm() << " mm (at the device origin)\n";
  for (std::size_t t = 0; t < request.targets.size(); ++t)
  {
    const Vector3 device = imageFromDevice.Inverse()(request.targets[t]);
    const double  actual = (estimate(device) - imageFromDevice(device)).norm();
    const double  predicted = PredictTargetError(outcome.result, outcome.result.deviceFromImage(request.targets[t]));
    std::cout << "  target " << t + 1 << "   TRE " << actual << " mm (predicted RMS ";
    if (std::isfinite(predicted))
    {
      std::cout << predicted << " mm)\n";
    }
    else
    {
      std::cout << "unavailable)\n";
    }
  }
}

/** The demo: a phantom at a known pose, the whole chain on it, the pose against the truth. */
int
RunDemo(const Arguments & args, ProgressReporter::Mode mode, RegistrationOutputs outputs)
{
  const std::string directory = DemoDirectory();
  std::cout << "CurveFiducialRegistration demo: no input given, so a phantom is made in " << directory << "\n"
            << "(run with --help for the options)\n"
            << std::endl;

  ProgressReporter progress(mode, { { "Phantom", 3 }, { "Reading", 1 }, { "Registering", 4 }, { "Writing", 1 } });
  Arguments        withFiles = args; // the demo's files in its directory, unless given
  for (const auto & [name, file] : { std::pair<std::string, std::string>{ "outputTransform", "/image_from_robot.tfm" },
                                     { "outputReport", "/report.json" },
                                     { "qcPicture", "/qc.png" } })
  {
    if (!args.Has(name))
    {
      withFiles.given[name] = { directory + file };
    }
  }
  Request         request = RequestFromArguments(withFiles, std::move(outputs));
  FiducialPattern pattern;
  try
  {
    pattern = LoadPattern(request.patternSource);
  }
  catch (const PatternError & e)
  {
    throw ToolError(ExitBadArguments, std::string("--pattern: ") + e.what());
  }
  const RigidTransform imageFromDevice = DemoImageFromDevice();
  auto                 generator = itk::CurveFiducialPhantomGenerator::New();
  generator->SetPattern(pattern);
  generator->SetImageFromDevice(imageFromDevice);
  const std::string dicom = WriteDemoPhantom(directory, generator, progress);

  // Targets: the frame's centre and a point 40 mm beyond its tip, as a needle target might be.
  const Vector3              centre = generator->DeviceCenter();
  const std::vector<Vector3> deviceTargets = { centre, centre + Vector3(0, 0, 80) };
  request.input = dicom;
  if (request.targets.empty())
  {
    for (const Vector3 & t : deviceTargets)
    {
      request.targets.push_back(imageFromDevice(t));
    }
  }
  Outcome outcome;
  Run(request, progress, outcome);

  std::cout << RegistrationSummary(outcome.pattern, outcome.slices, outcome.result, outcome.context) << "\n\n";
  PrintDemoComparison(imageFromDevice, request, outcome);
  std::cout << "\nFiles:\n  phantom (DICOM)   " << dicom << "\n  truth             " << directory << "/truth.json, "
            << directory << "/truth_image_from_device.tfm\n  transform         "
            << withFiles.GetString("outputTransform")
            << " (image_from_robot; load it in 3D Slicer)\n  report            " << withFiles.GetString("outputReport")
            << "\n  QC picture        " << withFiles.GetString("qcPicture") << "\n";
  return ExitSuccess;
}
} // namespace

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
RegistrationParameters()
{
  return RegistrationParameters(StandardRegistrationOutputs());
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

  outputs.AddParameters(t);
  AddRegistrationReturnParameters(t, outputs.Failures());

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
  return t;
}

int
RunRegistrationTool(int argc, const char * const * argv)
{
  return RunRegistrationTool(argc, argv, StandardRegistrationOutputs());
}

int
RunRegistrationTool(int argc, const char * const * argv, RegistrationOutputs outputs)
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
      if (args.tokens == 0)
      {
        return RunDemo(args, mode, std::move(outputs));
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
