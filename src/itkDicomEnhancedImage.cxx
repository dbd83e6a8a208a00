/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomEnhancedImage.h"

#include "itkDicomDataSetFields.h"

#include "itkMacro.h"

#include "gdcmDataSet.h"
#include "gdcmImageReader.h"
#include "gdcmSequenceOfItems.h"
#include "gdcmTrace.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <mutex>
#include <sstream>

namespace itk
{
namespace
{
using Effect = DicomFault::Effect;

constexpr double LargestPixelSpacing = 1000; // mm, as for single-frame slices
constexpr double CoordinateLimit = 1e6;      // mm
constexpr double RescaleLimit = 1e6;
constexpr double OrientationTolerance = 1e-3;
constexpr double SameOrientation = 1e-4; // as the series check compares slices

const char * const MultiFrameClasses[] = {
  "1.2.840.10008.5.1.4.1.1.2.1", // Enhanced CT Image Storage
  "1.2.840.10008.5.1.4.1.1.4.1", // Enhanced MR Image Storage
  "1.2.840.10008.5.1.4.1.1.2.2", // Legacy Converted Enhanced CT Image Storage
  "1.2.840.10008.5.1.4.1.1.4.4", // Legacy Converted Enhanced MR Image Storage
};

std::string
Bytes(const gdcm::DataSet & ds, const gdcm::Tag & tag)
{
  return DicomDataSetFields(ds).Bytes(tag.GetGroup(), tag.GetElement());
}

std::vector<double>
Numbers(const gdcm::DataSet & ds, const gdcm::Tag & tag)
{
  return DicomDataSetFields(ds).Numbers(tag.GetGroup(), tag.GetElement());
}

// The items of a sequence (empty when absent or not a sequence).
gdcm::SmartPointer<gdcm::SequenceOfItems>
Sequence(const gdcm::DataSet & ds, const gdcm::Tag & tag)
{
  if (!ds.FindDataElement(tag))
  {
    return nullptr;
  }
  try
  {
    return ds.GetDataElement(tag).GetValueAsSQ();
  }
  catch (const std::exception &)
  {
    return nullptr;
  }
}

// The data set of a functional group (a sequence of one item) of a frame's item, else of the shared item.
const gdcm::DataSet *
Group(const gdcm::DataSet * frame, const gdcm::DataSet * shared, std::uint16_t group, std::uint16_t element)
{
  for (const gdcm::DataSet * ds : { frame, shared })
  {
    if (!ds)
    {
      continue;
    }
    const auto sq = Sequence(*ds, gdcm::Tag(group, element));
    if (sq && sq->GetNumberOfItems() >= 1)
    {
      return &sq->GetItem(1).GetNestedDataSet();
    }
  }
  return nullptr;
}

/** One frame's functional groups read into its header, with what is wrong named for the frame. */
class FrameReader
{
public:
  FrameReader(DicomSliceHeader & frame, const gdcm::DataSet * item, const gdcm::DataSet * shared)
    : m_Frame(frame)
    , m_Item(item)
    , m_Shared(shared)
  {}

  void
  Fault(Effect effect, const std::string & field, const std::string & what)
  {
    m_Frame.faults.push_back(
      { m_Frame.file, "frame " + std::to_string(m_Frame.frameNumber) + ": " + field, what, effect });
  }

  // The numbers of an element of a functional group; empty, with a fault, unless `count` finite ones.
  std::vector<double>
  Field(std::uint16_t sg, std::uint16_t se, const char * sequence, std::uint16_t g, std::uint16_t e, const char * name,
        std::size_t count)
  {
    char field[160];
    std::snprintf(field, sizeof field, "%s (%04X,%04X) > %s (%04X,%04X)", sequence, sg, se, name, g, e);
    const gdcm::DataSet * ds = Group(m_Item, m_Shared, sg, se);
    const gdcm::Tag       tag(g, e);
    const auto            v = ds ? Numbers(*ds, tag) : std::vector<double>();
    bool                  ok = v.size() == count;
    for (double x : v)
    {
      ok = ok && std::isfinite(x);
    }
    if (!ok)
    {
      const std::string text = ds ? DicomTrim(Bytes(*ds, tag)) : std::string();
      Fault(Effect::RefuseSeries,
            field,
            text.empty() ? std::string("missing: the frame's place is unknown")
                         : "\"" + text + "\": not " + std::to_string(count) + " numbers");
      return {};
    }
    return v;
  }

  void
  ReadSpacing()
  {
    const auto s = Field(0x0028, 0x9110, "Pixel Measures Sequence", 0x0028, 0x0030, "Pixel Spacing", 2);
    if (s.empty())
    {
      return;
    }
    m_Frame.rowSpacing = s[0];
    m_Frame.columnSpacing = s[1];
    if (!(s[0] > 0 && s[1] > 0 && s[0] <= LargestPixelSpacing && s[1] <= LargestPixelSpacing))
    {
      Fault(Effect::RefuseSeries,
            "Pixel Measures Sequence (0028,9110) > Pixel Spacing (0028,0030)",
            "the spacings must be positive (and at most 1000 mm)");
    }
    const gdcm::DataSet * measures = Group(m_Item, m_Shared, 0x0028, 0x9110);
    const auto            thickness = Numbers(*measures, gdcm::Tag(0x0018, 0x0050));
    if (thickness.size() == 1 && std::isfinite(thickness[0]) && thickness[0] > 0)
    {
      m_Frame.sliceThickness = thickness[0];
    }
  }

  void
  ReadPlane()
  {
    const auto p = Field(0x0020, 0x9113, "Plane Position Sequence", 0x0020, 0x0032, "Image Position Patient", 3);
    if (!p.empty())
    {
      m_Frame.position = cfr::Vector3(p[0], p[1], p[2]);
      if (m_Frame.position.cwiseAbs().maxCoeff() > CoordinateLimit)
      {
        Fault(Effect::RefuseSeries,
              "Plane Position Sequence (0020,9113) > Image Position Patient (0020,0032)",
              "beyond ±1e6 mm");
      }
    }
    const auto o = Field(0x0020, 0x9116, "Plane Orientation Sequence", 0x0020, 0x0037, "Image Orientation Patient", 6);
    if (o.empty())
    {
      return;
    }
    const cfr::Vector3 row(o[0], o[1], o[2]), column(o[3], o[4], o[5]);
    if (std::abs(row.norm() - 1) > OrientationTolerance || std::abs(column.norm() - 1) > OrientationTolerance ||
        std::abs(row.dot(column)) > OrientationTolerance)
    {
      Fault(Effect::RefuseSeries,
            "Plane Orientation Sequence (0020,9116) > Image Orientation Patient (0020,0037)",
            "not two unit vectors at right angles");
      return;
    }
    m_Frame.rowDirection = row.normalized();
    m_Frame.columnDirection = (column - column.dot(m_Frame.rowDirection) * m_Frame.rowDirection).normalized();
  }

  // Absent: stored values are the values (an Enhanced MR has none).
  void
  ReadRescale()
  {
    const gdcm::DataSet * ds = Group(m_Item, m_Shared, 0x0028, 0x9145);
    if (!ds)
    {
      return;
    }
    for (const auto & [element, name, value] :
         { std::tuple<std::uint16_t, const char *, double *>{ 0x1052, "Rescale Intercept", &m_Frame.rescaleIntercept },
           std::tuple<std::uint16_t, const char *, double *>{ 0x1053, "Rescale Slope", &m_Frame.rescaleSlope } })
    {
      const auto v = Numbers(*ds, gdcm::Tag(0x0028, element));
      if (v.empty())
      {
        continue;
      }
      if (v.size() != 1 || !std::isfinite(v[0]) || std::abs(v[0]) > RescaleLimit || (element == 0x1053 && v[0] == 0))
      {
        char field[96];
        std::snprintf(
          field, sizeof field, "Pixel Value Transformation Sequence (0028,9145) > %s (0028,%04X)", name, element);
        Fault(Effect::LeaveOut, field, "must be one finite number within ±1e6, a slope not 0");
        continue;
      }
      *value = v[0];
    }
  }

  // Frame Content: the Stack ID and the Dimension Index Values (UL).
  std::string
  ReadFrameContent()
  {
    const gdcm::DataSet * ds = m_Item ? Group(m_Item, nullptr, 0x0020, 0x9111) : nullptr;
    if (!ds)
    {
      return {};
    }
    const std::string index = Bytes(*ds, gdcm::Tag(0x0020, 0x9157));
    for (std::size_t i = 0; i + 4 <= index.size(); i += 4)
    {
      const auto * b = reinterpret_cast<const unsigned char *>(index.data() + i);
      m_Frame.dimensionIndex.push_back(unsigned(b[0]) | unsigned(b[1]) << 8 | unsigned(b[2]) << 16 |
                                       unsigned(b[3]) << 24);
    }
    return DicomTrim(Bytes(*ds, gdcm::Tag(0x0020, 0x9056)));
  }

private:
  DicomSliceHeader &    m_Frame;
  const gdcm::DataSet * m_Item;
  const gdcm::DataSet * m_Shared;
};

// Stacks: by Stack ID, then by orientation within each; named when there are several.
void
AssignStacks(std::vector<DicomSliceHeader> & frames, const std::vector<std::string> & stackIDs)
{
  struct Stack
  {
    std::string  id;
    cfr::Vector3 row, column;
  };
  std::vector<Stack>       stacks;
  std::vector<std::size_t> of(frames.size(), 0);
  for (std::size_t i = 0; i < frames.size(); ++i)
  {
    const DicomSliceHeader & f = frames[i];
    // A frame without a plane (it refuses the series) joins the first stack of its ID.
    const bool placed = std::none_of(
      f.faults.begin(), f.faults.end(), [](const DicomFault & d) { return d.effect == Effect::RefuseSeries; });
    std::size_t s = 0;
    for (; s < stacks.size(); ++s)
    {
      if (stacks[s].id == stackIDs[i] &&
          (!placed || ((stacks[s].row - f.rowDirection).norm() <= SameOrientation &&
                       (stacks[s].column - f.columnDirection).norm() <= SameOrientation)))
      {
        break;
      }
    }
    if (s == stacks.size())
    {
      stacks.push_back({ stackIDs[i], f.rowDirection, f.columnDirection });
    }
    of[i] = s;
  }
  if (stacks.size() < 2)
  {
    return;
  }
  std::map<std::string, int> perID;
  for (const Stack & s : stacks)
  {
    ++perID[s.id];
  }
  std::map<std::string, int> seen;
  std::vector<std::string>   names;
  for (std::size_t s = 0; s < stacks.size(); ++s)
  {
    const int         k = ++seen[stacks[s].id];
    const std::string number = std::to_string(stacks[s].id.empty() ? int(s + 1) : k);
    names.push_back(stacks[s].id.empty()      ? number
                    : perID[stacks[s].id] > 1 ? stacks[s].id + "." + number
                                              : stacks[s].id);
  }
  for (std::size_t i = 0; i < frames.size(); ++i)
  {
    frames[i].stack = names[of[i]];
  }
}
} // namespace

bool
IsMultiFrameImageSopClass(const std::string & sopClassUID)
{
  for (const char * uid : MultiFrameClasses)
  {
    if (sopClassUID == uid)
    {
      return true;
    }
  }
  return false;
}

std::vector<DicomSliceHeader>
ReadMultiFrameHeaders(const gdcm::DataSet & dataSet, DicomSliceHeader & file)
{
  const auto        perFrame = Sequence(dataSet, gdcm::Tag(0x5200, 0x9230));
  const auto        shared = Sequence(dataSet, gdcm::Tag(0x5200, 0x9229));
  const std::size_t items = perFrame ? perFrame->GetNumberOfItems() : 0;
  if (items != file.numberOfFrames)
  {
    file.faults.push_back({ file.file,
                            "Per-frame Functional Groups Sequence (5200,9230)",
                            (perFrame ? "holds " + std::to_string(items) + " items" : std::string("missing")) +
                              " for " + std::to_string(file.numberOfFrames) +
                              " frames: not an Enhanced image that can be placed; export it as single-frame slices",
                            Effect::LeaveOut });
    return {};
  }
  const gdcm::DataSet * sharedItem =
    shared && shared->GetNumberOfItems() >= 1 ? &shared->GetItem(1).GetNestedDataSet() : nullptr;
  std::vector<DicomSliceHeader> frames;
  std::vector<std::string>      stackIDs;
  for (std::size_t i = 0; i < items; ++i)
  {
    DicomSliceHeader frame = file;
    frame.frameNumber = static_cast<unsigned>(i + 1);
    FrameReader read(frame, &perFrame->GetItem(i + 1).GetNestedDataSet(), sharedItem);
    read.ReadSpacing();
    read.ReadPlane();
    read.ReadRescale();
    stackIDs.push_back(read.ReadFrameContent());
    frames.push_back(std::move(frame));
  }
  AssignStacks(frames, stackIDs);
  return frames;
}

std::uint64_t
MultiFrameDecodeBytes(const std::vector<DicomSliceHeader> & slices)
{
  std::uint64_t largest = 0;
  for (const DicomSliceHeader & s : slices)
  {
    largest = s.frameNumber > 0 ? std::max(largest, 2 * s.DeclaredPixelBytes()) : largest;
  }
  return largest;
}

struct DicomMultiFrameDecoder::File
{
  std::mutex        mutex;
  std::size_t       remaining = 0; // frames of the series not copied out yet
  bool              decoded = false;
  std::vector<char> raw;
  gdcm::PixelFormat format;
};

DicomMultiFrameDecoder::DicomMultiFrameDecoder(const std::vector<DicomSliceHeader> & slices)
{
  for (const DicomSliceHeader & s : slices)
  {
    if (s.frameNumber > 0)
    {
      auto & f = m_Files[s.file];
      if (!f)
      {
        f = std::make_unique<File>();
      }
      ++f->remaining;
    }
  }
}

DicomMultiFrameDecoder::~DicomMultiFrameDecoder() = default;

void
DicomMultiFrameDecoder::CopyFrame(const DicomSliceHeader & frame, gdcm::ImageReader & reader, std::vector<char> & raw,
                                  gdcm::PixelFormat & format)
{
  const auto fail = [&](const std::string & what) {
    throw ExceptionObject(__FILE__, __LINE__, frame.file + ": " + what, "DicomMultiFrameDecoder");
  };
  const auto it = m_Files.find(frame.file);
  if (it == m_Files.end() || frame.frameNumber == 0 || frame.frameNumber > frame.numberOfFrames)
  {
    fail("frame " + std::to_string(frame.frameNumber) + " is not a frame of the series");
  }
  File &                      file = *it->second;
  std::lock_guard<std::mutex> lock(file.mutex);
  const std::size_t           pixels = std::size_t(frame.rows) * frame.columns;
  if (!file.decoded)
  {
    reader.SetFileName(frame.file.c_str());
    bool       read = false;
    const bool warnings = gdcm::Trace::GetWarningFlag(), errors = gdcm::Trace::GetErrorFlag();
    gdcm::Trace::WarningOff(); // GDCM's notes on Enhanced geometry it does not use: ours is the frames'
    gdcm::Trace::ErrorOff();
    try
    {
      read = reader.Read(); // the whole file once: every frame's pixels
    }
    catch (const std::exception &)
    {
      read = false;
    }
    gdcm::Trace::SetWarning(warnings);
    gdcm::Trace::SetError(errors);
    if (!read)
    {
      fail("GDCM cannot read its pixel data");
    }
    const gdcm::Image & image = reader.GetImage();
    file.format = image.GetPixelFormat();
    if (file.format.GetSamplesPerPixel() != 1 ||
        image.GetBufferLength() != pixels * frame.numberOfFrames * file.format.GetPixelSize())
    {
      fail("its pixel data decode to " + std::to_string(image.GetBufferLength()) + " bytes, not the " +
           std::to_string(pixels) + " pixels × " + std::to_string(frame.numberOfFrames) + " frames it declares");
    }
    file.raw.resize(image.GetBufferLength());
    if (!image.GetBuffer(file.raw.data()))
    {
      fail("GDCM cannot decode its pixel data");
    }
    file.decoded = true;
  }
  const std::size_t bytes = pixels * file.format.GetPixelSize();
  const auto        begin = file.raw.begin() + static_cast<std::ptrdiff_t>((frame.frameNumber - 1) * bytes);
  raw.assign(begin, begin + static_cast<std::ptrdiff_t>(bytes));
  format = file.format;
  if (file.remaining > 0 && --file.remaining == 0)
  {
    std::vector<char>().swap(file.raw); // the file's last frame of the series: its pixels are of no more use
    file.decoded = false;
  }
}

} // namespace itk
