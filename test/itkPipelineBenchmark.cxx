/*=========================================================================
 *  CurveFiducialRegistration — the registration's stages against a bare read of the same
 *  DICOM series, each in its own process (a benchmark to run by hand, not a test).
 *
 *  CurveFiducialPipelineBenchmark [--size nx ny nz] [--spacing sx sy sz] [--runs n]
 *                                 [--threads t] [--work dir] [--keep | --reuse]
 *    Renders a CT phantom (the paper's frame, tilted, in tissue with bones, calcifications,
 *    air bubbles and 20 HU noise), writes it as a DICOM series (and as phantom.nrrd), then
 *    runs n times, in turn, child processes of this program on that series:
 *      --bare DIR            the yardstick: the files listed and sorted once (gdcm::IPPSorter),
 *                            each read by gdcm::ImageReader, its stored pixels into one buffer;
 *      --itk-short DIR       ITK's ImageSeriesReader<short> + GDCMImageIO (for reference);
 *      --pipeline DIR OUT    the registration stage by stage, as the tool runs it: read (in
 *                            the stored type), detect, solve, write transform + report,
 *                            resample + write volume (in the type read; the default grid,
 *                            then --resampleGrid robot's);
 *      --streamed DIR OUT    the registration as the tool runs it without --outputVolume:
 *                            each slice detected as it is decoded, no volume
 *                            (StreamCurveFiducialImageSlices), then solve, write;
 *      --streamed-kept DIR OUT  the registration as the tool runs it with --outputVolume:
 *                            the same stream, each slice also kept in the volume
 *                            (DicomSeriesVolumeKeeper), then solve, write, resample + write;
 *      the tool itself       CurveFiducialRegistration on the series, without and with
 *                            --outputVolume (whole processes: CPU and peak RSS as the kernel
 *                            counts them, start-up included).
 *    Each child measures each stage: CPU (getrusage, every thread, plus its live child
 *    processes from /proc: the header check's GDCM worker), wall time, and peak RSS
 *    (VmHWM, reset at the stage's start by writing 5 to /proc/self/clear_refs, so each stage's
 *    peak is its own, with whatever the earlier stages still hold). The parent prints the
 *    median of each figure over the runs, and each stage's CPU as a ratio to the bare read's
 *    and to the ITK read's of the same run (run together, so the machine's load cancels out).
 *    --keep leaves the work directory; --reuse runs on the series a kept one holds (same size
 *    and spacing). --threads sets ITK's default number of threads in the children.
 *
 *  CurveFiducialPipelineBenchmark --detect FILE [--short] [--dump]
 *    Detection alone on a volume file (as float, or converted to short first), between
 *    CALLGRIND_ZERO_STATS and CALLGRIND_DUMP_STATS: under
 *    `valgrind --tool=callgrind` the dump callgrind.out.<pid>.1 counts detection only.
 *    --dump prints every candidate to full precision (to compare two builds' detections).
 *
 *  CurveFiducialPipelineBenchmark --to-dicom FILE DIR
 *    A volume file written as an MR DICOM series (to run --stream-detect on a real MR).
 *
 *  CurveFiducialPipelineBenchmark --stream-detect DIR
 *    Each slice of a DICOM series detected as it is decoded; every candidate printed as
 *    --dump prints it (to compare with `--detect DIR --dump`, the volume's detection).
 *
 *  CurveFiducialPipelineBenchmark --coverage FILE
 *    How much of each slice a coarse pass with a provable bound on the top-hat would still
 *    leave to the exact search (see Coverage below); a measurement, not a timing.
 *=========================================================================*/
#include "cfrRegistrationReport.h"
#include "itkCrossingBiasCorrection.h"
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialPixelTypes.h"
#include "itkCurveFiducialPhantomGenerator.h"
#include "itkCurveFiducialRegistrationFilter.h"
#include "itkCurveFiducialTransformFile.h"
#include "itkDicomSeriesTypedSliceConsumer.h"
#include "itkDicomSeriesVolumeKeeper.h"
#include "itkFiducialCandidateDetector.h"
#include "itkResampleIntoRobotFrameImageFilter.h"
#include "itkStreamedImageFileWriter.h"

#include "itkCastImageFilter.h"
#include "itkGDCMImageIO.h"
#include "itkGDCMSeriesFileNames.h"
#include "itkImageSeriesReader.h"

#include "gdcmIPPSorter.h"
#include "gdcmImageReader.h"

#if __has_include(<valgrind/callgrind.h>)
#  include <valgrind/callgrind.h>
#else
#  define CALLGRIND_ZERO_STATS
#  define CALLGRIND_DUMP_STATS_AT(name)
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <tuple>
#include <fstream>
#include <iterator>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

extern char ** environ;

namespace
{
namespace fs = std::filesystem;

// ---- measuring inside a child -------------------------------------------------------------

/** The CPU seconds of this process's children that are still running, from /proc/PID/stat
 * (getrusage counts a child only once it is reaped). The header check's GDCM worker is one: it
 * reads every header of the series and lives until the process exits. */
double
LiveChildrenCpuSeconds()
{
  const long      ticks = ::sysconf(_SC_CLK_TCK);
  double          seconds = 0;
  std::error_code error;
  for (const auto & entry : fs::directory_iterator("/proc", error))
  {
    const std::string name = entry.path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos)
    {
      continue;
    }
    std::ifstream in(entry.path() / "stat");
    std::string   stat;
    std::getline(in, stat);
    const std::size_t close = stat.rfind(')'); // the command name may hold spaces
    if (close == std::string::npos)
    {
      continue;
    }
    std::istringstream fields(stat.substr(close + 2));
    std::string        field;
    long               ppid = 0, utime = 0, stime = 0;
    for (int k = 3; k <= 15 && fields >> field; ++k) // fields 3 (state) … 15 (stime), as proc(5) numbers them
    {
      if (k == 4)
      {
        ppid = std::atol(field.c_str());
      }
      else if (k == 14)
      {
        utime = std::atol(field.c_str());
      }
      else if (k == 15)
      {
        stime = std::atol(field.c_str());
      }
    }
    if (ppid == long(::getpid()))
    {
      seconds += double(utime + stime) / double(ticks);
    }
  }
  return seconds;
}


double
CpuSeconds()
{
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec) +
         LiveChildrenCpuSeconds();
}

/** A field of /proc/self/status in KiB (VmHWM, VmRSS). */
long
StatusKiB(const std::string & field)
{
  std::ifstream in("/proc/self/status");
  std::string   line;
  while (std::getline(in, line))
  {
    if (line.rfind(field + ":", 0) == 0)
    {
      return std::atol(line.c_str() + field.size() + 1);
    }
  }
  return -1;
}

/** One stage's CPU, wall time and peak RSS; prints "stage NAME cpu wall peakKiB" on stop. */
class StageMeter
{
public:
  void
  Start()
  {
    // Resets VmHWM to the current RSS (Linux ≥ 4.0): the peak read at Stop is this stage's.
    std::ofstream("/proc/self/clear_refs") << "5";
    m_Cpu = CpuSeconds();
    m_Wall = std::chrono::steady_clock::now();
  }
  void
  Stop(const std::string & name) const
  {
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - m_Wall).count();
    std::cout << "stage " << name << " " << CpuSeconds() - m_Cpu << " " << wall << " " << StatusKiB("VmHWM")
              << std::endl;
  }

private:
  double                                m_Cpu = 0;
  std::chrono::steady_clock::time_point m_Wall;
};

// ---- the children -------------------------------------------------------------------------

/** The yardstick: one sorted listing, GDCM's reader, the stored pixels into one buffer. */
int
BareRead(const std::string & directory)
{
  StageMeter meter;
  meter.Start();
  gdcm::Directory listing;
  listing.Load(directory);
  gdcm::IPPSorter sorter;
  sorter.SetComputeZSpacing(false);
  if (!sorter.Sort(listing.GetFilenames()) || sorter.GetFilenames().empty())
  {
    std::cerr << "cannot sort the DICOM files of " << directory << "\n";
    return EXIT_FAILURE;
  }
  const std::vector<std::string> & files = sorter.GetFilenames();
  std::vector<char>                volume;
  std::size_t                      sliceBytes = 0;
  for (std::size_t k = 0; k < files.size(); ++k)
  {
    gdcm::ImageReader reader;
    reader.SetFileName(files[k].c_str());
    if (!reader.Read())
    {
      std::cerr << "cannot read " << files[k] << "\n";
      return EXIT_FAILURE;
    }
    const gdcm::Image & image = reader.GetImage();
    if (k == 0)
    {
      sliceBytes = image.GetBufferLength();
      volume.resize(sliceBytes * files.size()); // every page touched by the copies below
      std::cout << "info stored " << image.GetPixelFormat().GetScalarTypeAsString() << " " << volume.size()
                << std::endl;
    }
    if (image.GetBufferLength() != sliceBytes || !image.GetBuffer(volume.data() + k * sliceBytes))
    {
      std::cerr << "slice " << files[k] << " differs from the first\n";
      return EXIT_FAILURE;
    }
  }
  meter.Stop("bare");
  return EXIT_SUCCESS;
}

/** ITK's series reader into short, for reference (it parses every header again). */
int
ItkShortRead(const std::string & directory)
{
  StageMeter meter;
  meter.Start();
  auto names = itk::GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(false);
  names->SetDirectory(directory);
  auto reader = itk::ImageSeriesReader<itk::Image<short, 3>>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  reader->SetFileNames(names->GetFileNames(names->GetSeriesUIDs().front()));
  reader->Update();
  meter.Stop("itk-short");
  return EXIT_SUCCESS;
}

/** The stages after detection: solve, then write the transform and the report into `out`;
 * the stage names get `suffix`. */
itk::CurveFiducialRegistrationFilter::Pointer
SolveAndWrite(const itk::FiducialCandidateSet * candidates, const std::string & directory, const std::string & out,
              StageMeter & meter, const std::string & suffix)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  meter.Start();
  auto registration = itk::CurveFiducialRegistrationFilter::New();
  registration->SetCandidates(candidates);
  registration->SetPattern(pattern);
  registration->Update();
  meter.Stop("solve" + suffix);
  std::cout << "info status" << suffix << " " << cfr::ToString(registration->GetResult().status) << std::endl;

  meter.Start();
  itk::WriteRigidTransformFile(registration->GetImageFromRobot(), out + "/image_from_robot" + suffix + ".tfm");
  cfr::RegistrationContext context;
  context.input = directory;
  context.inputKind = "dicom-directory";
  cfr::WriteRegistrationReport(
    pattern, candidates->ToObservations(), registration->GetResult(), context, out + "/report" + suffix + ".json");
  meter.Stop("write" + suffix);
  return registration;
}

/** The stages after the read, on the image in the type it was read in. */
template <typename ImageType>
void
PipelineStages(const ImageType * image, const std::string & directory, const std::string & out, StageMeter & meter)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  meter.Start();
  auto detector = itk::FiducialCandidateDetector<ImageType>::New();
  detector->SetInput(image);
  detector->SetPattern(pattern);
  detector->Update();
  meter.Stop("detect");
  std::cout << "info candidates " << detector->GetOutput()->GetNumberOfCandidates() << std::endl;

  const auto registration = SolveAndWrite(detector->GetOutput(), directory, out, meter, "");
  // The composite filter's crossing-bias step: offsets and crowding at the pose, the second solve.
  {
    meter.Start();
    const cfr::CrossingBiasCorrection bias =
      itk::PredictCandidateCrossingBias(image, 0.0, pattern, *detector->GetOutput(), registration->GetResult());
    auto second = itk::CurveFiducialRegistrationFilter::New();
    second->SetCandidates(itk::ApplyCrossingBiasCorrection(*detector->GetOutput(), bias));
    second->SetPattern(pattern);
    second->Update();
    meter.Stop("bias");
    std::cout << "info crossing-bias " << bias.corrected << " moved (largest " << bias.largest << " mm), "
              << bias.crowdedPoints << " crowded left out" << std::endl;
  }
  // For comparison: detection inside the region a user would draw around the frame (the
  // frame's box, as registered, 10 mm around its fiducials).
  {
    const auto [lo, hi] = itk::FrameBoxInRobot(pattern, cfr::RigidTransform()); // device coordinates
    const cfr::RigidTransform imageFromDevice = registration->GetImageFromDevice();
    cfr::OrientedBox          roi;
    roi.center = imageFromDevice(0.5 * (lo + hi));
    roi.radius = 0.5 * (hi - lo);
    roi.axes = imageFromDevice.R;
    meter.Start();
    auto inside = itk::FiducialCandidateDetector<ImageType>::New();
    inside->SetInput(image);
    inside->SetPattern(pattern);
    inside->SetRegionOfInterest(roi);
    inside->Update();
    meter.Stop("detect-roi");
    std::cout << "info roi-candidates " << inside->GetOutput()->GetNumberOfCandidates() << std::endl;
  }

  meter.Start();
  auto resampler = itk::ResampleIntoRobotFrameImageFilter<ImageType>::New();
  resampler->SetInput(image);
  resampler->SetTransform(registration->GetTransform());
  itk::WriteImageStreamed(resampler.GetPointer(), out + "/resampled.nrrd", itk::VolumeCompression::None);
  meter.Stop("resample");
  const auto size = resampler->GetOutput()->GetLargestPossibleRegion().GetSize();
  std::cout << "info resampled " << size[0] << "x" << size[1] << "x" << size[2] << std::endl;
  // The former default, --resampleGrid robot: the robot-axis bounding box, interpolated.
  resampler = nullptr;
  meter.Start();
  auto robot = itk::ResampleIntoRobotFrameImageFilter<ImageType>::New();
  robot->SetInput(image);
  robot->SetTransform(registration->GetTransform());
  robot->SetGridAxes(itk::ResampleIntoRobotFrameImageFilterEnums::GridAxes::Robot);
  itk::WriteImageStreamed(robot.GetPointer(), out + "/resampled-robot.nrrd", itk::VolumeCompression::None);
  meter.Stop("resample-robot");
  const auto robotSize = robot->GetOutput()->GetLargestPossibleRegion().GetSize();
  std::cout << "info resampled-robot " << robotSize[0] << "x" << robotSize[1] << "x" << robotSize[2] << std::endl;
}

/** The registration as the tool runs it, stage by stage; its outputs go to `out`. */
int
Pipeline(const std::string & directory, const std::string & out)
{
  StageMeter meter;
  meter.Start();
  itk::ImageBase<3>::Pointer image = itk::ReadCurveFiducialImageInStoredType(directory);
  meter.Stop("read");
  std::cout << "info read-children-cpu " << LiveChildrenCpuSeconds() << std::endl; // in the read row too
  itk::VisitCurveFiducialImage(image, [&](const auto * typed) {
    using PixelType = typename std::remove_pointer_t<decltype(typed)>::PixelType;
    std::cout << "info read-as "
              << (std::is_same<PixelType, short>::value            ? "short"
                  : std::is_same<PixelType, unsigned short>::value ? "unsigned-short"
                                                                   : "float")
              << std::endl;
    PipelineStages(typed, directory, out, meter);
  });
  return EXIT_SUCCESS;
}

/** Every candidate to full precision, a line each (to compare two detections byte for byte). */
void
DumpCandidates(const itk::FiducialCandidateSet * candidates)
{
  for (const itk::FiducialCandidateSlice & s : candidates->GetSlices())
  {
    for (const itk::FiducialCandidate & c : s.candidates)
    {
      std::printf("%d %.17g %.17g %.17g %.17g %.17g %.17g\n",
                  s.sliceIndex,
                  c.position[0],
                  c.position[1],
                  c.position[2],
                  c.area,
                  c.roundness,
                  c.meanIntensity);
    }
  }
}

/** Each slice handed to a detector of the grid's pixel type as it is decoded. */
class StreamedDetection : public itk::DicomSeriesTypedSliceConsumer<StreamedDetection>
{
public:
  void
  Begin(itk::ImageBase<3> * grid) override
  {
    itk::VisitCurveFiducialImage(grid, [this](const auto * image) {
      using ImageType = std::remove_cv_t<std::remove_pointer_t<decltype(image)>>;
      auto detector = itk::FiducialCandidateDetector<ImageType>::New();
      detector->SetInput(image);
      detector->SetPattern(cfr::FiducialPattern::Paper());
      detector->BeginSlices();
      std::get<typename itk::FiducialCandidateDetector<ImageType>::Pointer>(m_Detectors) = detector;
      m_End = [detector] { return detector->EndSlices(); };
    });
  }
  template <typename TPixel>
  void
  ConsumeSlice(itk::IndexValueType k, const TPixel * pixels)
  {
    std::get<DetectorPointer<TPixel>>(m_Detectors)->AddSlice(k, pixels);
  }
  itk::FiducialCandidateSet::Pointer
  End()
  {
    return m_End();
  }

private:
  template <typename TPixel>
  using DetectorPointer = typename itk::FiducialCandidateDetector<itk::Image<TPixel, 3>>::Pointer;
  std::tuple<DetectorPointer<short>, DetectorPointer<unsigned short>, DetectorPointer<float>> m_Detectors;
  std::function<itk::FiducialCandidateSet::Pointer()>                                         m_End;
};

/** The registration as the tool runs it without --outputVolume: each slice detected as it is
 * decoded (StreamCurveFiducialImageSlices), no volume; then solve and write. `out` empty: only
 * the candidates, dumped. */
int
Streamed(const std::string & directory, const std::string & out, bool dump)
{
  StageMeter meter;
  meter.Start();
  StreamedDetection                consumer;
  const itk::ImageBase<3>::Pointer grid = itk::StreamCurveFiducialImageSlices(directory, "", consumer);
  if (!grid)
  {
    std::cerr << directory << ": not a DICOM series that can be streamed (a volume file, or it widens to float)\n";
    return EXIT_FAILURE;
  }
  const itk::FiducialCandidateSet::Pointer candidates = consumer.End();
  meter.Stop("stream");
  std::cout << "info read-children-cpu-stream " << LiveChildrenCpuSeconds() << std::endl;
  if (dump)
  {
    DumpCandidates(candidates);
    std::cout << candidates->GetNumberOfCandidates() << " candidates\n";
    return EXIT_SUCCESS;
  }
  SolveAndWrite(candidates, directory, out, meter, "-stream");
  return EXIT_SUCCESS;
}

/** The registration as the tool runs it with --outputVolume: the stream of Streamed with the
 * slices kept in the volume (DicomSeriesVolumeKeeper), then solve, write, and the volume
 * resampled on the default grid (out/resampled-keep.nrrd, to compare with the stored read's). */
int
StreamedKept(const std::string & directory, const std::string & out)
{
  StageMeter meter;
  meter.Start();
  StreamedDetection                consumer;
  itk::DicomSeriesVolumeKeeper     keeper(consumer);
  const itk::ImageBase<3>::Pointer volume = itk::StreamCurveFiducialImageSlices(directory, "", keeper);
  if (!volume)
  {
    std::cerr << directory << ": not a DICOM series that can be streamed (a volume file, or it widens to float)\n";
    return EXIT_FAILURE;
  }
  const itk::FiducialCandidateSet::Pointer candidates = consumer.End();
  meter.Stop("stream-keep");
  const auto registration = SolveAndWrite(candidates, directory, out, meter, "-keep");
  itk::VisitCurveFiducialImage(volume, [&](const auto * image) {
    using ImageType = std::remove_cv_t<std::remove_pointer_t<decltype(image)>>;
    meter.Start();
    auto resampler = itk::ResampleIntoRobotFrameImageFilter<ImageType>::New();
    resampler->SetInput(image);
    resampler->SetTransform(registration->GetTransform());
    itk::WriteImageStreamed(resampler.GetPointer(), out + "/resampled-keep.nrrd", itk::VolumeCompression::None);
    meter.Stop("resample-keep");
  });
  return EXIT_SUCCESS;
}

/** Detection alone, counted by callgrind between ZERO_STATS and DUMP_STATS. */
int
DetectOnly(const std::string & file, bool asShort, bool dump)
{
  using FloatImage = itk::CurveFiducialImageType;
  using ShortImage = itk::Image<short, 3>;
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  FloatImage::Pointer        image = itk::ReadCurveFiducialImage(file);
  std::size_t                candidates = 0;
  const auto                 detect = [&](const auto * input) {
    using InputType = std::remove_cv_t<std::remove_pointer_t<decltype(input)>>;
    auto detector = itk::FiducialCandidateDetector<InputType>::New();
    detector->SetInput(input);
    detector->SetPattern(pattern);
    CALLGRIND_ZERO_STATS;
    detector->Update();
    CALLGRIND_DUMP_STATS_AT("detect");
    candidates = detector->GetOutput()->GetNumberOfCandidates();
    if (dump)
    {
      DumpCandidates(detector->GetOutput());
    }
  };
  if (asShort)
  {
    auto cast = itk::CastImageFilter<FloatImage, ShortImage>::New();
    cast->SetInput(image);
    cast->Update();
    ShortImage::Pointer input = cast->GetOutput();
    image = nullptr;
    detect(input.GetPointer());
  }
  else
  {
    detect(image.GetPointer());
  }
  std::cout << candidates << " candidates\n";
  return EXIT_SUCCESS;
}

/** How much of each slice a coarse pass with a provable bound would leave to the exact search.
 * A section is a component of the top-hat holding a pixel above seed ≥ m + 8σ (the noise
 * part of the seed threshold), and top-hat ≤ slice − opening by the rectangle alone ≤ slice −
 * erosion by it, pointwise. Each bound is cheaper than the top-hat; the pixels where it exceeds
 * m + 8σ, grown by the detector's region-of-interest margin (the top-hat's context and a
 * section's extent), are what the exact search would still cover. "ideal" grows the true
 * seeds. Also: the noise median and σ of (slice − rectangle opening), the estimate a pass that
 * skipped the turned square would have, against the exact ones. */
int
Coverage(const std::string & file)
{
  using namespace itk::CurveFiducialDetail;
  using ShortImage = itk::Image<short, 3>;
  auto cast = itk::CastImageFilter<itk::CurveFiducialImageType, ShortImage>::New();
  cast->SetInput(itk::ReadCurveFiducialImage(file));
  cast->Update();
  const ShortImage *    image = cast->GetOutput();
  const auto            size = image->GetBufferedRegion().GetSize();
  const auto            spacing = image->GetSpacing();
  const std::size_t     nx = size[0], ny = size[1], n = nx * ny;
  const double          d = cfr::FiducialPattern::Paper().GetTubeDiameter(), tilt = 60 * M_PI / 180;
  const DetectionLimits l = MakeDetectionLimits(spacing[0], spacing[1], d, spacing[2], 60.0);
  const double          marginMm = 2 * (1.75 * d + l.s) + d / std::cos(tilt) + spacing[2] * std::tan(tilt) + 2 * l.s;
  const int             margin = int(std::ceil(marginMm / l.s));
  TopHatBuffers<short>  buffers;
  std::vector<float>    top(n), rectTop(n);
  std::vector<short>    erosion(n), scratch(n), opening(n), mask(n), grown(n), g, h;
  cfr::RankSelector     ranks;
  double                covered[3] = { 0, 0, 0 }, dm = 0, ds = 0;
  for (std::size_t k = 0; k < size[2]; ++k)
  {
    const short * slice = image->GetBufferPointer() + k * n;
    const float   topMax = WhiteTopHat(slice, nx, ny, l.wx, l.wy, l.wd, buffers, top);
    const auto    keep = [slice](std::size_t i) { return slice[i] != 0; };
    const auto    noise = ranks.WholeNumberMedianAndScale(top.data(), n, std::uint32_t(topMax), keep);
    const double  seed = noise.first + 8 * noise.second;
    ExtremeAlongRows<false>(slice, scratch.data(), nx, ny, l.wx, g, h);
    ExtremeAcrossRows<false>(scratch.data(), erosion.data(), nx, ny, l.wy, 0, g, h);
    ExtremeAcrossRows<true>(erosion.data(), scratch.data(), nx, ny, l.wy, 0, g, h);
    ExtremeAlongRows<true>(scratch.data(), opening.data(), nx, ny, l.wx, g, h);
    float rectMax = 0;
    for (std::size_t i = 0; i < n; ++i)
    {
      rectTop[i] = float(std::max(0, int(slice[i]) - int(opening[i])));
      rectMax = std::max(rectMax, rectTop[i]);
    }
    const auto rectNoise = ranks.WholeNumberMedianAndScale(rectTop.data(), n, std::uint32_t(rectMax), keep);
    dm += rectNoise.first - noise.first;
    ds += rectNoise.second - noise.second;
    for (int bound = 0; bound < 3; ++bound) // the true top-hat, slice − rectangle opening, slice − erosion
    {
      for (std::size_t i = 0; i < n; ++i)
      {
        const double b = bound == 0 ? top[i] : bound == 1 ? rectTop[i] : double(slice[i]) - erosion[i];
        if (b < top[i])
        {
          throw std::runtime_error("a bound below the top-hat: the coverage figures would be wrong");
        }
        mask[i] = b > seed;
      }
      ExtremeAlongRows<true>(mask.data(), scratch.data(), nx, ny, 2 * margin + 1, g, h);
      ExtremeAcrossRows<true>(scratch.data(), grown.data(), nx, ny, 2 * margin + 1, 0, g, h);
      covered[bound] += double(std::count(grown.begin(), grown.end(), short(1))) / double(n);
    }
  }
  const double nz = double(size[2]);
  std::printf("%zu slices, windows %d/%d/%d px, margin %d px (%.2f mm)\n",
              std::size_t(size[2]),
              l.wx,
              l.wy,
              l.wd,
              margin,
              marginMm);
  std::printf("share of the slice the exact search would still cover: ideal (true seeds) %.3f, "
              "slice - rectangle opening %.3f, slice - erosion %.3f\n",
              covered[0] / nz,
              covered[1] / nz,
              covered[2] / nz);
  std::printf("noise of slice - rectangle opening minus the exact: median %+.2f, sigma %+.2f (mean over slices)\n",
              dm / nz,
              ds / nz);
  return EXIT_SUCCESS;
}

// ---- the parent ---------------------------------------------------------------------------

/** What one child reported: its stages (cpu, wall, peak KiB), info lines; the whole process's
 * CPU (user + system, every thread), wall time and peak RSS. */
struct ChildReport
{
  std::map<std::string, std::vector<double>> stages;
  std::map<std::string, std::string>         info;
  double                                     cpu = 0, wall = 0;
  long                                       maxRssKiB = 0;
};

ChildReport
RunChild(const std::vector<std::string> & arguments)
{
  int channel[2];
  if (pipe(channel) != 0)
  {
    throw std::runtime_error("pipe failed");
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, channel[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, channel[0]);
  std::vector<char *> argv;
  for (const std::string & a : arguments)
  {
    argv.push_back(const_cast<char *>(a.c_str()));
  }
  argv.push_back(nullptr);
  pid_t      pid = 0;
  const auto start = std::chrono::steady_clock::now();
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0)
  {
    throw std::runtime_error("cannot start " + arguments[0]);
  }
  posix_spawn_file_actions_destroy(&actions);
  close(channel[1]);
  std::string text;
  char        buffer[4096];
  for (ssize_t got; (got = read(channel[0], buffer, sizeof buffer)) > 0;)
  {
    text.append(buffer, std::size_t(got));
  }
  close(channel[0]);
  int    status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
  {
    throw std::runtime_error("child " + arguments[1] + " failed:\n" + text);
  }
  ChildReport        report;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
  {
    std::istringstream words(line);
    std::string        kind, name;
    words >> kind >> name;
    if (kind == "stage")
    {
      double cpu = 0, wall = 0, peak = 0;
      words >> cpu >> wall >> peak;
      report.stages[name] = { cpu, wall, peak };
    }
    else if (kind == "info")
    {
      std::getline(words >> std::ws, report.info[name]);
    }
  }
  report.maxRssKiB = usage.ru_maxrss;
  report.cpu = usage.ru_utime.tv_sec + usage.ru_stime.tv_sec + 1e-6 * (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec);
  report.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

double
Median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? 0.0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

std::string
Machine()
{
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string   line, model = "?";
  while (std::getline(cpuinfo, line))
  {
    if (line.rfind("model name", 0) == 0)
    {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  std::ifstream load("/proc/loadavg");
  std::string   load1;
  load >> load1;
  return model + ", " + std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " cores, " +
         std::to_string(sysconf(_SC_PHYS_PAGES) * (sysconf(_SC_PAGESIZE) / 1024) / (1024 * 1024)) + " GiB, load " +
         load1;
}

struct Options
{
  unsigned     size[3] = { 512, 512, 200 };
  cfr::Vector3 spacing = cfr::Vector3(0.5, 0.5, 1.0);
  int          runs = 3;
  int          threads = 0;
  std::string  work;
  bool         keep = false;
  bool         reuse = false;
};

/** The phantom's pose: image_from_device. */
cfr::RigidTransform
PhantomPose()
{
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R =
    (Eigen::AngleAxisd(0.3, cfr::Vector3(0.6, 0.8, 0)) * Eigen::AngleAxisd(2.0, cfr::Vector3::UnitZ()))
      .toRotationMatrix();
  imageFromDevice.b = cfr::Vector3(3, -4, 5);
  return imageFromDevice;
}

/** The phantom's series (`work`/dicom) and volume (`work`/phantom.nrrd). */
void
WritePhantom(const Options & o)
{
  auto phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetPattern(cfr::FiducialPattern::Paper());
  phantom->SetImageFromDevice(PhantomPose());
  phantom->SetSize({ o.size[0], o.size[1], o.size[2] });
  phantom->SetSpacing(o.spacing);
  phantom->SetTissue(true);
  itk::CurveFiducialImageType::Pointer image = phantom->Generate();
  itk::WriteDicomSeries(image, o.work + "/dicom", {});
  itk::WriteCurveFiducialImage(image, o.work + "/phantom.nrrd", false);
}

/** RMS target registration error over targets within 60 mm of the axis, z 0..75 mm. */
double
RmsTre(const cfr::RigidTransform & estimate, const cfr::RigidTransform & truth)
{
  double sum = 0;
  int    n = 0;
  for (double z = 0; z <= 75; z += 15)
  {
    for (double rho : { 0.0, 30.0, 60.0 })
    {
      for (int k = 0; k < 8; ++k)
      {
        const cfr::Vector3 x(rho * std::cos(k * M_PI / 4), rho * std::sin(k * M_PI / 4), z);
        sum += (estimate(x) - truth(x)).squaredNorm();
        ++n;
      }
    }
  }
  return std::sqrt(sum / n);
}

int
Benchmark(const std::string & self, const Options & o)
{
  if (!o.reuse)
  {
    fs::remove_all(o.work);
  }
  fs::create_directories(o.work + "/out");
  if (o.threads > 0)
  {
    setenv("ITK_GLOBAL_DEFAULT_NUMBER_OF_THREADS", std::to_string(o.threads).c_str(), 1);
  }
  if (!o.reuse || !fs::exists(o.work + "/dicom"))
  {
    WritePhantom(o);
  }
  const cfr::RigidTransform imageFromDevice = PhantomPose();
  const std::string         machineBefore = Machine();

  // Per run: each row's CPU, wall, peak (KiB); ratios to the bare read of the same run.
  const std::vector<std::pair<std::string, std::string>> rows = {
    { "bare", "bare GDCM read, stored type (yardstick)" },
    { "itk-short", "ITK series read into short (reference)" },
    { "read", "read" },
    { "detect", "detect" },
    { "detect-roi", "(detect with --roi around the frame, for comparison)" },
    { "solve", "solve" },
    { "bias", "crossing-bias step: offsets, crowding, second solve" },
    { "write", "write transform + report" },
    { "resample", "resample + write volume (default grid: the input's own buffer written)" },
    { "resample-robot", "resample + write volume, --resampleGrid robot (interpolated)" },
    { "registration", "registration (read … write)" },
    { "stream", "read + detect slice by slice (no volume)" },
    { "registration-stream", "registration, slice by slice (stream … write)" },
    { "stream-keep", "read + detect slice by slice, the volume kept" },
    { "with-volume-stored", "with --outputVolume, through the stored read (read … resample; before the keep)" },
    { "with-volume", "with --outputVolume (all stages: stream + keep, solve, write, resample)" },
    { "with-volume-robot", "with --outputVolume --resampleGrid robot (all stages, through the stored read)" },
    { "tool", "the tool, whole process: registration" },
    { "tool-volume", "the tool, whole process: with --outputVolume" },
  };
  std::map<std::string, std::vector<double>> cpu, wall, peak, ratio, ratioItk;
  std::vector<double>                        processPeak;
  ChildReport                                last, bare;
  for (int run = 0; run < o.runs; ++run)
  {
    bare = RunChild({ self, "--bare", o.work + "/dicom" });
    const ChildReport itkShort = RunChild({ self, "--itk-short", o.work + "/dicom" });
    last = RunChild({ self, "--pipeline", o.work + "/dicom", o.work + "/out" });
    const ChildReport              streamed = RunChild({ self, "--streamed", o.work + "/dicom", o.work + "/out" });
    const ChildReport              kept = RunChild({ self, "--streamed-kept", o.work + "/dicom", o.work + "/out" });
    const std::vector<std::string> tool = { CFR_TOOL_PATH,
                                            "--input",
                                            o.work + "/dicom",
                                            "--outputTransform",
                                            o.work + "/out/tool.tfm",
                                            "--report",
                                            o.work + "/out/tool.json",
                                            "--progress",
                                            "none" };
    std::vector<std::string>       toolVolume = tool;
    toolVolume.insert(toolVolume.end(), { "--outputVolume", o.work + "/out/tool.nrrd" });
    const ChildReport                          registration = RunChild(tool), withVolume = RunChild(toolVolume);
    std::map<std::string, std::vector<double>> s = last.stages;
    s["tool"] = { registration.cpu, registration.wall, double(registration.maxRssKiB) };
    s["tool-volume"] = { withVolume.cpu, withVolume.wall, double(withVolume.maxRssKiB) };
    s["bare"] = bare.stages.at("bare");
    s["itk-short"] = itkShort.stages.at("itk-short");
    for (const ChildReport * child : { &streamed, &kept })
    {
      for (const auto & [name, figures] : child->stages)
      {
        s[name] = figures;
      }
    }
    for (const auto & [total, parts] : std::map<std::string, std::vector<std::string>>{
           { "registration", { "read", "detect", "solve", "write" } },
           { "registration-stream", { "stream", "solve-stream", "write-stream" } },
           { "with-volume-stored", { "read", "detect", "solve", "write", "resample" } },
           { "with-volume", { "stream-keep", "solve-keep", "write-keep", "resample-keep" } },
           { "with-volume-robot", { "read", "detect", "solve", "write", "resample-robot" } } })
    {
      std::vector<double> sum = { 0, 0, 0 };
      for (const std::string & p : parts)
      {
        sum[0] += s.at(p)[0];
        sum[1] += s.at(p)[1];
        sum[2] = std::max(sum[2], s.at(p)[2]);
      }
      s[total] = sum;
    }
    for (const auto & row : rows)
    {
      cpu[row.first].push_back(s.at(row.first)[0]);
      wall[row.first].push_back(s.at(row.first)[1]);
      peak[row.first].push_back(s.at(row.first)[2]);
      ratio[row.first].push_back(s.at(row.first)[0] / s.at("bare")[0]);
      ratioItk[row.first].push_back(s.at(row.first)[0] / s.at("itk-short")[0]);
    }
    processPeak.push_back(double(last.maxRssKiB));
  }

  const std::string stored = bare.info.at("stored");
  const double      volumeBytes = std::atof(stored.substr(stored.find(' ') + 1).c_str());
  const double      MiB = 1024.0 * 1024.0;
  std::printf("CT phantom %ux%ux%u voxels of %g x %g x %g mm as a DICOM series; stored as %s (%.0f MiB); "
              "ITK threads %s; medians of %d runs\n",
              o.size[0],
              o.size[1],
              o.size[2],
              o.spacing[0],
              o.spacing[1],
              o.spacing[2],
              stored.substr(0, stored.find(' ')).c_str(),
              volumeBytes / MiB,
              o.threads > 0 ? std::to_string(o.threads).c_str() : "default",
              o.runs);
  std::printf("machine: %s (before), load %s (after)\n\n",
              machineBefore.c_str(),
              Machine().substr(Machine().rfind(' ') + 1).c_str());
  std::printf("| stage | CPU s | wall s | CPU / bare read | CPU / ITK read | peak RSS MiB | peak / volume |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto & [key, label] : rows)
  {
    std::printf("| %s | %.3f | %.3f | %.2f | %.2f | %.0f | %.2f |\n",
                label.c_str(),
                Median(cpu[key]),
                Median(wall[key]),
                Median(ratio[key]),
                Median(ratioItk[key]),
                Median(peak[key]) / 1024.0,
                Median(peak[key]) * 1024.0 / volumeBytes);
  }
  std::printf("\nwhole pipeline process: peak RSS %.0f MiB (%.2f x the volume); read as %s; %s candidates (%s inside "
              "the frame's region), %s; resampled %s (--resampleGrid robot: %s)\n",
              Median(processPeak) / 1024.0,
              Median(processPeak) * 1024.0 / volumeBytes,
              last.info["read-as"].c_str(),
              last.info["candidates"].c_str(),
              last.info["roi-candidates"].c_str(),
              last.info["status"].c_str(),
              last.info["resampled"].c_str(),
              last.info["resampled-robot"].c_str());
  std::printf("the read row includes the header check's GDCM worker process: %s s of CPU (clock ticks)\n",
              last.info["read-children-cpu"].c_str());
  const cfr::RigidTransform imageFromRobot = itk::ReadRigidTransformFile(o.work + "/out/image_from_robot.tfm");
  std::printf("RMS TRE %.4f mm (targets within 60 mm of the axis, z 0..75 mm)\n",
              RmsTre(imageFromRobot, imageFromDevice));
  const cfr::RigidTransform streamedFromRobot =
    itk::ReadRigidTransformFile(o.work + "/out/image_from_robot-stream.tfm");
  std::printf("slice by slice: the same pose bit for bit: %s\n",
              streamedFromRobot.R == imageFromRobot.R && streamedFromRobot.b == imageFromRobot.b ? "yes" : "NO");
  const cfr::RigidTransform keptFromRobot = itk::ReadRigidTransformFile(o.work + "/out/image_from_robot-keep.tfm");
  const auto                bytes = [](const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  };
  std::printf(
    "the volume kept as it streams: the same pose bit for bit: %s; the same resampled volume, byte for byte: %s\n",
    keptFromRobot.R == imageFromRobot.R && keptFromRobot.b == imageFromRobot.b ? "yes" : "NO",
    bytes(o.work + "/out/resampled-keep.nrrd") == bytes(o.work + "/out/resampled.nrrd") ? "yes" : "NO");
  if (!o.keep)
  {
    fs::remove_all(o.work);
  }
  return EXIT_SUCCESS;
}
} // namespace

int
main(int argc, char * argv[])
{
  const std::vector<std::string> a(argv, argv + argc);
  const std::string              self = fs::canonical("/proc/self/exe").string();
  try
  {
    if (a.size() >= 3 && a[1] == "--bare")
    {
      return BareRead(a[2]);
    }
    if (a.size() >= 3 && a[1] == "--itk-short")
    {
      return ItkShortRead(a[2]);
    }
    if (a.size() >= 4 && a[1] == "--pipeline")
    {
      return Pipeline(a[2], a[3]);
    }
    if (a.size() >= 4 && a[1] == "--streamed")
    {
      return Streamed(a[2], a[3], false);
    }
    if (a.size() >= 4 && a[1] == "--streamed-kept")
    {
      return StreamedKept(a[2], a[3]);
    }
    if (a.size() >= 4 && a[1] == "--to-dicom")
    {
      // A volume file as an MR DICOM series (e.g. the Z-frame MR, to check the streamed read on it).
      itk::DicomWriteOptions options;
      options.modality = "MR";
      itk::WriteDicomSeries(itk::ReadCurveFiducialImage(a[2]), a[3], options);
      return EXIT_SUCCESS;
    }
    if (a.size() >= 3 && a[1] == "--stream-detect")
    {
      return Streamed(a[2], "", true);
    }
    if (a.size() >= 3 && a[1] == "--detect")
    {
      const auto flag = [&](const std::string & f) { return std::find(a.begin() + 3, a.end(), f) != a.end(); };
      return DetectOnly(a[2], flag("--short"), flag("--dump"));
    }
    if (a.size() >= 3 && a[1] == "--coverage")
    {
      return Coverage(a[2]);
    }
    Options o;
    o.work = std::string(CFR_TEST_TEMP) + "/benchmark";
    for (std::size_t i = 1; i < a.size(); ++i)
    {
      if (a[i] == "--size" && i + 3 < a.size())
      {
        for (int d = 0; d < 3; ++d)
        {
          o.size[d] = unsigned(std::stoul(a[++i]));
        }
      }
      else if (a[i] == "--spacing" && i + 3 < a.size())
      {
        for (int d = 0; d < 3; ++d)
        {
          o.spacing[d] = std::stod(a[++i]);
        }
      }
      else if (a[i] == "--runs" && i + 1 < a.size())
      {
        o.runs = std::max(1, std::stoi(a[++i]));
      }
      else if (a[i] == "--threads" && i + 1 < a.size())
      {
        o.threads = std::stoi(a[++i]);
      }
      else if (a[i] == "--work" && i + 1 < a.size())
      {
        o.work = a[++i];
      }
      else if (a[i] == "--keep")
      {
        o.keep = true;
      }
      else if (a[i] == "--reuse")
      {
        o.reuse = o.keep = true;
      }
      else
      {
        std::cerr
          << "usage: " << a[0]
          << " [--size nx ny nz] [--spacing sx sy sz] [--runs n] [--threads t] [--work dir] [--keep | --reuse]\n"
             "       "
          << a[0] << " --detect FILE [--short] [--dump]   (detection alone, for callgrind)\n"
          << "       " << a[0] << " --stream-detect DIR   (each slice detected as decoded; its candidates dumped)\n"
          << "       " << a[0] << " --coverage FILE   (what a provable coarse pass would leave to the exact search)\n";
        return 2;
      }
    }
    return Benchmark(self, o);
  }
  catch (const std::exception & e)
  {
    std::cerr << e.what() << "\n";
    return EXIT_FAILURE;
  }
}
