/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomSeriesScan.h"

#include "itkDicomEnhancedImage.h"
#include "itkDicomStudyFolder.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <sstream>

#include <unistd.h>

namespace itk
{
namespace
{
namespace fs = std::filesystem;
using Effect = DicomFault::Effect;

constexpr double      DirectionTolerance = 1e-4;
constexpr double      SpacingTolerance = 1e-4;  // relative
constexpr double      PositionTolerance = 1e-3; // mm along the normal
constexpr double      StepTolerance = 0.01;     // relative: steps that differ more are uneven
constexpr double      ShiftTolerance = 0.01;    // mm across the plane per slice
constexpr std::size_t MostWarnings = 12;        // of one kind, then a count

std::string
Millimetres(double v, int digits = 3)
{
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

std::string
Size(std::uint64_t bytes)
{
  std::ostringstream os;
  if (bytes < (1u << 20))
  {
    os << (bytes + 1023) / 1024 << " KiB";
  }
  else if (bytes < (1u << 30))
  {
    os << (bytes >> 20) << " MiB";
  }
  else
  {
    os << std::fixed << std::setprecision(1) << static_cast<double>(bytes) / (1u << 30) << " GiB";
  }
  return os.str();
}

std::string
Triple(const cfr::Vector3 & v)
{
  std::ostringstream os;
  os << std::setprecision(6) << v.x() << "\\" << v.y() << "\\" << v.z();
  return os.str();
}

[[noreturn]] void
Refuse(const std::string & message)
{
  throw DicomInputRefused(message);
}

// The index of the slice whose value most others share (under `same`): the series' reference.
std::size_t
Majority(const std::vector<DicomSliceHeader> &                                           slices,
         const std::function<bool(const DicomSliceHeader &, const DicomSliceHeader &)> & same)
{
  std::size_t best = 0, bestCount = 0;
  for (std::size_t i = 0; i < slices.size(); ++i)
  {
    const std::size_t n = static_cast<std::size_t>(
      std::count_if(slices.begin(), slices.end(), [&](const DicomSliceHeader & s) { return same(slices[i], s); }));
    if (n > bestCount)
    {
      best = i;
      bestCount = n;
    }
  }
  return best;
}

bool
SameSize(const DicomSliceHeader & a, const DicomSliceHeader & b)
{
  return a.rows == b.rows && a.columns == b.columns;
}

bool
SameOrientation(const DicomSliceHeader & a, const DicomSliceHeader & b)
{
  return (a.rowDirection - b.rowDirection).norm() <= DirectionTolerance &&
         (a.columnDirection - b.columnDirection).norm() <= DirectionTolerance;
}

bool
SameSpacing(const DicomSliceHeader & a, const DicomSliceHeader & b)
{
  return std::abs(a.rowSpacing - b.rowSpacing) <= SpacingTolerance * a.rowSpacing &&
         std::abs(a.columnSpacing - b.columnSpacing) <= SpacingTolerance * a.columnSpacing;
}

std::string
SpacingText(const DicomSliceHeader & s)
{
  std::ostringstream os;
  os << s.rowSpacing << "\\" << s.columnSpacing;
  return os.str();
}

// Every slice must agree with the majority in size, orientation and spacing.
void
RequireAgreement(const std::vector<DicomSliceHeader> & slices)
{
  struct Rule
  {
    const char * field;
    bool (*same)(const DicomSliceHeader &, const DicomSliceHeader &);
    std::function<std::string(const DicomSliceHeader &)> text;
  };
  const Rule rules[] = {
    { "Rows (0028,0010) × Columns (0028,0011)",
      SameSize,
      [](const DicomSliceHeader & s) { return std::to_string(s.rows) + " × " + std::to_string(s.columns); } },
    { "Image Orientation Patient (0020,0037)",
      SameOrientation,
      [](const DicomSliceHeader & s) { return Triple(s.rowDirection) + "\\" + Triple(s.columnDirection); } },
    { "Pixel Spacing (0028,0030)", SameSpacing, [](const DicomSliceHeader & s) { return SpacingText(s); } },
  };
  for (const Rule & rule : rules)
  {
    const DicomSliceHeader & reference = slices[Majority(slices, rule.same)];
    for (const DicomSliceHeader & s : slices)
    {
      if (!rule.same(reference, s))
      {
        const auto agreeing = std::count_if(
          slices.begin(), slices.end(), [&](const DicomSliceHeader & o) { return rule.same(reference, o); });
        Refuse(s.file + ": " + rule.field + ": " + rule.text(s) + ", where " + std::to_string(agreeing) + " of the " +
               std::to_string(slices.size()) + " slices have " + rule.text(reference) + " (e.g. " + reference.file +
               "): one series of slices must share it; remove the odd slice from the directory");
      }
    }
  }
}

// Slices at one position: a copied file collapses to one, two different slices refuse.
std::vector<DicomSliceHeader>
CollapseDuplicates(std::vector<DicomSliceHeader> sorted, std::vector<double> & positions,
                   std::vector<DicomFault> & warnings)
{
  std::vector<DicomSliceHeader> kept;
  std::vector<double>           keptPositions;
  for (std::size_t k = 0; k < sorted.size(); ++k)
  {
    if (!kept.empty() && std::abs(positions[k] - keptPositions.back()) <= PositionTolerance)
    {
      const DicomSliceHeader & first = kept.back();
      if (!first.sopInstanceUID.empty() && first.sopInstanceUID == sorted[k].sopInstanceUID &&
          first.frameNumber == sorted[k].frameNumber) // two frames of one file are two slices
      {
        warnings.push_back({ sorted[k].file,
                             "SOP Instance UID (0008,0018)",
                             "a copy of " + first.file + " (the same instance, at the same position): left out",
                             Effect::Warning });
        continue;
      }
      Refuse(sorted[k].file + ": Image Position Patient (0020,0032): at " + Millimetres(positions[k]) +
             " mm along the normal, as " + first.file +
             " (another instance): two slices at one position (two echoes, phases or "
             "acquisitions in one series?); keep one of them in the directory");
    }
    kept.push_back(std::move(sorted[k]));
    keptPositions.push_back(positions[k]);
  }
  positions = keptPositions;
  return kept;
}

void
WarnAboutSteps(const DicomSeriesSlices & series, std::vector<DicomFault> & warnings)
{
  const std::size_t n = series.slices.size();
  if (n < 3)
  {
    return;
  }
  std::vector<double> steps;
  for (std::size_t k = 1; k < n; ++k)
  {
    steps.push_back(series.positions[k] - series.positions[k - 1]);
  }
  // The series' step: the one most steps share (a few gaps must not pull it as a median would).
  double      typical = steps.front();
  std::size_t shared = 0;
  for (double step : steps)
  {
    const auto n = static_cast<std::size_t>(std::count_if(
      steps.begin(), steps.end(), [&](double other) { return std::abs(other - step) <= StepTolerance * step; }));
    if (n > shared || (n == shared && step < typical))
    {
      typical = step;
      shared = n;
    }
  }
  std::size_t uneven = 0;
  for (std::size_t k = 0; k < steps.size(); ++k)
  {
    if (std::abs(steps[k] - typical) <= StepTolerance * typical)
    {
      continue;
    }
    if (++uneven > MostWarnings)
    {
      continue;
    }
    const double missing = std::round(steps[k] / typical) - 1;
    std::string  what = "a step of " + Millimetres(steps[k]) + " mm after " + series.slices[k].file + " (at " +
                       Millimetres(series.positions[k]) + " mm), where the series steps " + Millimetres(typical) +
                       " mm";
    what += missing >= 1 ? ": a gap (" + std::to_string(static_cast<long>(missing)) + " slice(s) missing?)"
                         : ": uneven spacing";
    warnings.push_back({ series.slices[k + 1].file,
                         "Image Position Patient (0020,0032)",
                         what + "; each slice is placed at its own position",
                         Effect::Warning });
  }
  if (uneven > MostWarnings)
  {
    warnings.push_back({ series.slices.front().file,
                         "Image Position Patient (0020,0032)",
                         std::to_string(uneven - MostWarnings) + " more uneven steps",
                         Effect::Warning });
  }
}

void
WarnAboutTilt(const DicomSeriesSlices & series, std::vector<DicomFault> & warnings)
{
  const std::size_t n = series.slices.size();
  if (n < 2)
  {
    return;
  }
  // The origins' motion across the plane: a tilted gantry (or a moving table) shears the stack.
  const cfr::Vector3 along = series.slices.back().position - series.slices.front().position;
  const cfr::Vector3 across = along - along.dot(series.normal) * series.normal;
  const double       height = series.positions.back() - series.positions.front();
  if (across.norm() / static_cast<double>(n - 1) <= ShiftTolerance || height <= 0)
  {
    return;
  }
  const double degrees = std::atan2(across.norm(), height) * 180 / 3.14159265358979323846;
  warnings.push_back({ series.slices.front().file,
                       "Image Position Patient (0020,0032)",
                       "the slice origins move " + Millimetres(across.norm(), 2) +
                         " mm across the slice plane over the series (gantry tilt " + Millimetres(degrees, 2) +
                         "°?); each slice is placed at its own position",
                       Effect::Warning });
}

void
RequireMemory(const DicomSeriesSlices & series, const DicomReadLimits & limits)
{
  const std::uint64_t decode = MultiFrameDecodeBytes(series.slices);
  const std::string   shortfall = MemoryShortfall(series.floatBytes + decode, limits);
  if (!shortfall.empty())
  {
    const DicomSliceHeader & s = series.slices.front();
    Refuse(s.file + ": Rows (0028,0010) × Columns (0028,0011): " + std::to_string(s.rows) + " × " +
           std::to_string(s.columns) + " × " + std::to_string(series.slices.size()) + " slices as float" +
           (decode > 0 ? " (and the multi-frame file decoded whole)" : "") + " " + shortfall +
           "; crop the series or use a machine with more memory");
  }
}
} // namespace

std::vector<DicomSeriesSummary>
DicomDirectoryScan::Series() const
{
  std::vector<DicomSeriesSummary> list;
  std::vector<std::string>        lastFile; // of each series: a multi-frame file's frames follow each other
  for (const DicomSliceHeader & f : files)
  {
    if (!f.isImage || f.seriesInstanceUID.empty())
    {
      continue;
    }
    const std::string key = f.SeriesKey();
    auto it = std::find_if(list.begin(), list.end(), [&](const DicomSeriesSummary & s) { return s.uid == key; });
    if (it == list.end())
    {
      list.push_back({ key, f.seriesDescription, f.modality, 0 });
      lastFile.emplace_back();
      it = list.end() - 1;
    }
    std::string & last = lastFile[static_cast<std::size_t>(it - list.begin())];
    it->numberOfFiles += f.frameNumber == 0 || f.file != last ? 1 : 0;
    it->numberOfFrames += f.frameNumber > 0 ? 1 : 0;
    last = f.file;
  }
  return list;
}

std::vector<DicomFault>
DicomDirectoryScan::FilesOutsideSeries() const
{
  std::vector<DicomFault> outside;
  for (const DicomSliceHeader & f : files)
  {
    if (!f.isImage || f.seriesInstanceUID.empty())
    {
      outside.push_back({ f.file, "", "left out, in no image series: " + f.FirstFaultDetail(), Effect::Warning });
    }
  }
  return outside;
}

DicomDirectoryScan
ScanDicomDirectory(const std::string & directory)
{
  DicomDirectoryScan scan;
  scan.directory = directory;
  scan.files = ReadDicomSliceHeaders(ListDicomInputFiles(directory)); // subfolders, a DICOMDIR's files
  return scan;
}

std::vector<std::string>
DicomSeriesSlices::FileNames() const
{
  std::vector<std::string> names;
  for (const DicomSliceHeader & s : slices)
  {
    names.push_back(s.file);
  }
  return names;
}

std::vector<cfr::ImagePlane>
DicomSeriesSlices::Planes() const
{
  std::vector<cfr::ImagePlane> planes;
  for (const DicomSliceHeader & s : slices)
  {
    planes.push_back(s.Plane());
  }
  return planes;
}

namespace
{
// Lossy compression moves voxel values, so the report says which the pixels went through.
void
WarnAboutLossyCompression(const DicomSeriesSlices & series, std::vector<DicomFault> & warnings)
{
  std::size_t              lossy = 0;
  const DicomSliceHeader * first = nullptr;
  for (const DicomSliceHeader & s : series.slices)
  {
    if (!s.lossyCompression.empty())
    {
      first = first ? first : &s;
      ++lossy;
    }
  }
  if (first)
  {
    warnings.push_back({ first->file,
                         "Transfer Syntax UID (0002,0010)",
                         "lossy compression: " + first->lossyCompression + " (" + std::to_string(lossy) + " of " +
                           std::to_string(series.slices.size()) +
                           " slices); the voxels are not the scanner's, the fiducials' centroids may move",
                         Effect::Warning });
  }
}
} // namespace

DicomSeriesSlices
CheckDicomSeries(const std::vector<DicomSliceHeader> & files, const std::string & uid, const DicomReadLimits & limits)
{
  DicomSeriesSlices             series;
  std::vector<DicomSliceHeader> usable;
  series.uid = uid;
  for (const DicomSliceHeader & f : files)
  {
    if (f.LeftOut())
    {
      series.warnings.push_back({ f.file, "", "left out: " + f.FirstFaultDetail(), Effect::Warning });
    }
    else if (!f.Usable())
    {
      Refuse(f.FirstFault() + "; the series is refused (one slice placed wrongly would move the registration)");
    }
    else
    {
      usable.push_back(f);
    }
  }
  if (usable.empty())
  {
    std::string why;
    for (std::size_t i = 0; i < files.size() && i < 3; ++i)
    {
      why += "\n  " + files[i].FirstFault();
    }
    Refuse("no usable slice in the series " + uid + " (" + std::to_string(files.size()) + " file(s)):" + why +
           (files.size() > 3 ? "\n  ..." : ""));
  }
  RequireAgreement(usable);
  series.normal = usable.front().Normal();
  std::vector<double> positions;
  for (const DicomSliceHeader & s : usable)
  {
    positions.push_back(s.position.dot(series.normal));
  }
  std::vector<std::size_t> order(usable.size());
  for (std::size_t i = 0; i < order.size(); ++i)
  {
    order[i] = i;
  }
  std::stable_sort(
    order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return positions[a] < positions[b]; });
  std::vector<DicomSliceHeader> sorted;
  std::vector<double>           sortedPositions;
  for (std::size_t i : order)
  {
    sorted.push_back(usable[i]);
    sortedPositions.push_back(positions[i]);
  }
  series.slices = CollapseDuplicates(std::move(sorted), sortedPositions, series.warnings);
  series.positions = sortedPositions;
  WarnAboutSteps(series, series.warnings);
  WarnAboutTilt(series, series.warnings);
  WarnAboutLossyCompression(series, series.warnings);
  const DicomSliceHeader & first = series.slices.front();
  series.floatBytes = static_cast<std::uint64_t>(first.rows) * first.columns * series.slices.size() * sizeof(float);
  RequireMemory(series, limits);
  return series;
}

DicomSeriesSlices
SelectDicomSeries(const DicomDirectoryScan & scan, const std::string & uid, const DicomReadLimits & limits)
{
  std::vector<DicomSliceHeader> files;
  for (const DicomSliceHeader & f : scan.files)
  {
    if (f.isImage && f.SeriesKey() == uid)
    {
      files.push_back(f);
    }
  }
  if (files.empty())
  {
    Refuse("the directory \"" + scan.directory + "\" holds no image series with UID " + uid);
  }
  DicomSeriesSlices             series = CheckDicomSeries(files, uid, limits);
  const std::vector<DicomFault> outside = scan.FilesOutsideSeries();
  series.warnings.insert(series.warnings.begin(), outside.begin(), outside.end());
  return series;
}

std::uint64_t
AvailableMemory()
{
  std::uint64_t available = 0;
  std::ifstream meminfo("/proc/meminfo");
  for (std::string line; std::getline(meminfo, line);)
  {
    if (line.rfind("MemAvailable:", 0) == 0)
    {
      available = std::strtoull(line.c_str() + 13, nullptr, 10) * 1024; // kB
      break;
    }
  }
  if (available == 0)
  {
    available =
      static_cast<std::uint64_t>(::sysconf(_SC_AVPHYS_PAGES)) * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
  }
  // A container's limit (cgroup v2) less what the container already uses, when a limit is set.
  std::uint64_t limit = 0, used = 0;
  if (std::ifstream("/sys/fs/cgroup/memory.max") >> limit && std::ifstream("/sys/fs/cgroup/memory.current") >> used)
  {
    available = std::min(available, limit > used ? limit - used : 0);
  }
  return available;
}

std::string
MemoryShortfall(std::uint64_t bytes, const DicomReadLimits & limits)
{
  const std::uint64_t available = limits.availableMemory > 0 ? limits.availableMemory : AvailableMemory();
  if (static_cast<double>(bytes) <= limits.memoryFraction * static_cast<double>(available))
  {
    return {};
  }
  return "need " + Size(bytes) + ", more than " + std::to_string(static_cast<long>(limits.memoryFraction * 100)) +
         "% of the " + Size(available) + " available";
}

} // namespace itk
