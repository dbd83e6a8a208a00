/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomHeaderCheck.h"

#include "itkDicomEnhancedImage.h"
#include "itkDicomGdcmProbe.h"

#include "itkDicomCodestreamCheck.h"
#include "itkDicomDataSetFields.h"
#include "itkDicomFileStructure.h"
#include "itkDicomTransferSyntax.h"

#include "gdcmDataSet.h"
#include "gdcmReader.h"
#include "gdcmTrace.h"
#include "gdcmUIDs.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include <sys/stat.h>

namespace itk
{
namespace
{
using Effect = DicomFault::Effect;

// The walk reads the beginning of a file and more only when the header is longer.
constexpr std::uint64_t FirstRead = 64 * 1024;
constexpr std::uint64_t LargestHeader = 64 * 1024 * 1024;

constexpr double LargestPixelSpacing = 1000; // mm
constexpr double CoordinateLimit = 1e6;      // mm, as for points files
constexpr double RescaleLimit = 1e6;
constexpr double OrientationTolerance = 1e-3;
constexpr double MostFrames = 65535; // of one multi-frame file

const char * const CtImage = "1.2.840.10008.5.1.4.1.1.2";
const char * const MrImage = "1.2.840.10008.5.1.4.1.1.4";
const char * const PetImage = "1.2.840.10008.5.1.4.1.1.128";

using Fields = DicomDataSetFields;

// GDCM's own warnings about a file it can read are noise here: the check names what matters.
class QuietGdcm
{
public:
  QuietGdcm()
    : m_Warning(gdcm::Trace::GetWarningFlag())
    , m_Error(gdcm::Trace::GetErrorFlag())
  {
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
  }
  ~QuietGdcm()
  {
    gdcm::Trace::SetWarning(m_Warning);
    gdcm::Trace::SetError(m_Error);
  }
  QuietGdcm(const QuietGdcm &) = delete;
  QuietGdcm &
  operator=(const QuietGdcm &) = delete;

private:
  bool m_Warning, m_Error;
};

class Checker
{
public:
  explicit Checker(DicomSliceHeader & header)
    : m_Header(header)
  {}

  void
  Fault(Effect effect, const std::string & field, const std::string & what)
  {
    m_Header.faults.push_back({ m_Header.file, field, what, effect });
  }

  // The file's bytes up to its pixel data; false (with a fault) when it is no well-formed DICOM file.
  bool
  ReadStructure(std::string & buffer, DicomFileStructure & structure)
  {
    struct stat st;
    if (::stat(m_Header.file.c_str(), &st) != 0)
    {
      Fault(Effect::LeaveOut, "", std::string("cannot be read: ") + std::strerror(errno));
      return false;
    }
    if (!S_ISREG(st.st_mode))
    {
      Fault(Effect::LeaveOut, "", "is not a regular file");
      return false;
    }
    m_Header.fileSize = static_cast<std::uint64_t>(st.st_size);
    if (m_Header.fileSize == 0)
    {
      Fault(Effect::LeaveOut, "", "is empty (0 bytes)");
      return false;
    }
    std::ifstream in(m_Header.file, std::ios::binary);
    if (!in)
    {
      Fault(Effect::LeaveOut, "", std::string("cannot be opened: ") + std::strerror(errno));
      return false;
    }
    for (std::uint64_t want = FirstRead;; want *= 4)
    {
      const std::uint64_t size = std::min(want, m_Header.fileSize);
      const std::size_t   had = buffer.size();
      buffer.resize(size);
      in.read(&buffer[had], static_cast<std::streamsize>(size - had));
      if (static_cast<std::uint64_t>(in.gcount()) != size - had)
      {
        Fault(Effect::LeaveOut,
              "",
              "cannot be read to its end (" + std::to_string(had + in.gcount()) + " of " +
                std::to_string(m_Header.fileSize) + " bytes)");
        return false;
      }
      structure = WalkDicomFile(reinterpret_cast<const unsigned char *>(buffer.data()), size, m_Header.fileSize);
      if (!structure.needMore)
      {
        break;
      }
      if (size >= LargestHeader)
      {
        Fault(Effect::LeaveOut, "", "has a header longer than 64 MB; not an image slice");
        return false;
      }
    }
    if (!structure.WellFormed())
    {
      Fault(Effect::LeaveOut, "", (structure.unsupported ? "" : "is not a well-formed DICOM file: ") + structure.fault);
      return false;
    }
    m_Header.isDicom = true;
    m_Header.transferSyntax = structure.transferSyntax;
    m_Header.encapsulated = structure.encapsulated;
    m_Header.pixelDataLength = structure.pixelDataLength;
    return true;
  }

  void
  CheckSopClass(const Fields & f)
  {
    m_Header.sopClassUID = f.Text(0x0008, 0x0016);
    const std::string & uid = m_Header.sopClassUID;
    if (uid.empty())
    {
      Fault(Effect::LeaveOut, "SOP Class UID (0008,0016)", "missing: not a DICOM image object");
      return;
    }
    if (uid != CtImage && uid != MrImage && uid != PetImage && !IsMultiFrameImageSopClass(uid))
    {
      gdcm::UIDs   known;
      const char * name = known.SetFromUID(uid.c_str()) ? known.GetName() : nullptr;
      Fault(Effect::LeaveOut,
            "SOP Class UID (0008,0016)",
            uid + " (" + (name ? name : "unknown") + ") is not a CT, MR or PET image (nor an Enhanced CT or MR)");
    }
  }

  std::optional<unsigned>
  RequireUnsigned(const Fields & f, std::uint16_t element, const char * name)
  {
    const std::optional<unsigned> v = f.UnsignedShort(0x0028, element);
    if (!v)
    {
      char field[64];
      std::snprintf(field, sizeof field, "%s (0028,%04X)", name, element);
      Fault(Effect::LeaveOut, field, f.Find(0x0028, element) ? "is not one unsigned 16-bit value (VR US)" : "missing");
    }
    return v;
  }

  // Number of Frames: 1 … 65535 for an Enhanced image (its frames are slices), else absent or 1.
  unsigned
  CheckFrameCount(const Fields & f)
  {
    const std::vector<double> frames = f.Numbers(0x0028, 0x0008);
    const bool                multiFrame = IsMultiFrameImageSopClass(m_Header.sopClassUID);
    if (multiFrame &&
        !(frames.size() == 1 && frames[0] >= 1 && frames[0] <= MostFrames && frames[0] == std::trunc(frames[0])))
    {
      Fault(Effect::LeaveOut,
            "Number of Frames (0028,0008)",
            "\"" + f.Text(0x0028, 0x0008) + "\": an Enhanced image needs 1 to 65535 frames");
      return 1;
    }
    if (!multiFrame && !frames.empty() && !(frames.size() == 1 && frames[0] == 1))
    {
      Fault(Effect::LeaveOut,
            "Number of Frames (0028,0008)",
            "\"" + f.Text(0x0028, 0x0008) + "\": only single-frame slices are read");
    }
    return multiFrame ? static_cast<unsigned>(frames[0]) : 1;
  }

  void
  CheckPixelModule(const Fields & f)
  {
    const unsigned frames = this->CheckFrameCount(f);
    const auto     samples = RequireUnsigned(f, 0x0002, "Samples per Pixel");
    if (samples && *samples != 1)
    {
      Fault(Effect::LeaveOut,
            "Samples per Pixel (0028,0002)",
            std::to_string(*samples) + ": a colour image, not a CT/MR slice");
    }
    m_Header.photometric = f.Text(0x0028, 0x0004);
    if (m_Header.photometric != "MONOCHROME1" && m_Header.photometric != "MONOCHROME2")
    {
      Fault(Effect::LeaveOut,
            "Photometric Interpretation (0028,0004)",
            "\"" + m_Header.photometric + "\": a CT/MR slice is MONOCHROME1 or MONOCHROME2");
    }
    const auto rows = RequireUnsigned(f, 0x0010, "Rows");
    const auto columns = RequireUnsigned(f, 0x0011, "Columns");
    const auto allocated = RequireUnsigned(f, 0x0100, "Bits Allocated");
    const auto stored = RequireUnsigned(f, 0x0101, "Bits Stored");
    const auto high = RequireUnsigned(f, 0x0102, "High Bit");
    const auto representation = RequireUnsigned(f, 0x0103, "Pixel Representation");
    if (rows && *rows == 0)
    {
      Fault(Effect::LeaveOut, "Rows (0028,0010)", "0: no pixels");
    }
    if (columns && *columns == 0)
    {
      Fault(Effect::LeaveOut, "Columns (0028,0011)", "0: no pixels");
    }
    if (allocated && *allocated != 8 && *allocated != 16 && *allocated != 32)
    {
      Fault(Effect::LeaveOut, "Bits Allocated (0028,0100)", std::to_string(*allocated) + ": 8, 16 or 32 are read");
    }
    if (allocated && stored && (*stored == 0 || *stored > *allocated))
    {
      Fault(Effect::LeaveOut,
            "Bits Stored (0028,0101)",
            std::to_string(*stored) + " with Bits Allocated " + std::to_string(*allocated) +
              ": must be 1 to Bits Allocated");
    }
    else if (allocated && stored && *allocated == 32 && *stored != 32)
    {
      // GDCM masks unused high bits of 16-bit pixels only; for 32 it asserts.
      Fault(Effect::LeaveOut,
            "Bits Stored (0028,0101)",
            std::to_string(*stored) + " with Bits Allocated 32: 32-bit pixels must store 32 bits");
    }
    if (stored && high && *high + 1 != *stored)
    {
      Fault(Effect::LeaveOut,
            "High Bit (0028,0102)",
            std::to_string(*high) + " with Bits Stored " + std::to_string(*stored) + ": must be Bits Stored − 1");
    }
    if (representation && *representation > 1)
    {
      Fault(Effect::LeaveOut, "Pixel Representation (0028,0103)", std::to_string(*representation) + ": must be 0 or 1");
    }
    m_Header.rows = rows.value_or(0);
    m_Header.columns = columns.value_or(0);
    m_Header.samplesPerPixel = samples.value_or(0);
    m_Header.numberOfFrames = frames;
    m_Header.bitsAllocated = allocated.value_or(0);
    m_Header.bitsStored = stored.value_or(0);
    m_Header.highBit = high.value_or(0);
    m_Header.pixelRepresentation = representation.value_or(0);
  }

  void
  CheckPixelData(const DicomFileStructure & structure, const std::string & buffer)
  {
    if (!structure.hasPixelData)
    {
      Fault(Effect::LeaveOut, "Pixel Data (7FE0,0010)", "missing");
      return;
    }
    if (m_Header.faults.size() > 0 || structure.encapsulated)
    {
      if (structure.encapsulated && structure.pixelDataLength == 0)
      {
        Fault(Effect::LeaveOut, "Pixel Data (7FE0,0010)", "the compressed fragments are empty");
      }
      else if (m_Header.faults.empty() && structure.transferSyntax == "1.2.840.10008.1.2.5")
      {
        CheckRleFrame(structure, buffer);
      }
      else if (m_Header.faults.empty())
      {
        CheckCompressedFrame(structure, buffer);
      }
      return; // the sizes are not known to be sane, or are compressed
    }
    const std::uint64_t declared = m_Header.DeclaredPixelBytes();
    if (structure.pixelDataLength != declared && structure.pixelDataLength != declared + (declared % 2))
    {
      Fault(Effect::LeaveOut,
            "Pixel Data (7FE0,0010)",
            "holds " + std::to_string(structure.pixelDataLength) +
              " bytes, but Rows × Columns × Bits Allocated / 8 = " + std::to_string(m_Header.rows) + " × " +
              std::to_string(m_Header.columns) + " × " + std::to_string(m_Header.bitsAllocated / 8) + " declare " +
              std::to_string(declared));
    }
    else if (structure.pixelDataAvailable < structure.pixelDataLength)
    {
      Fault(Effect::LeaveOut,
            "Pixel Data (7FE0,0010)",
            "the file ends " + std::to_string(structure.pixelDataAvailable) + " bytes into " +
              std::to_string(structure.pixelDataLength) + " bytes of pixel data (truncated)");
    }
  }

  // Kept in the header (1 and 0 when absent) so that the pixel read need not parse them again.
  // GDCM's RLE decoder divides by the header's segment count and asserts on a segment that does
  // not end exactly at Rows × Columns bytes (Debian builds it with assertions on): dry-run it first.
  void
  CheckRleFrame(const DicomFileStructure & structure, const std::string & buffer)
  {
    // PS3.5 A.4.2: one fragment per frame of RLE, after the Basic Offset Table.
    if (structure.fragments.size() != 2)
    {
      Fault(Effect::LeaveOut,
            "Pixel Data (7FE0,0010)",
            "holds " + std::to_string(structure.fragments.size() > 0 ? structure.fragments.size() - 1 : 0) +
              " RLE fragments after the offset table; one frame of RLE Lossless is one fragment");
      return;
    }
    const auto [offset, length] = structure.fragments[1];
    if (offset + length > buffer.size())
    {
      Fault(Effect::LeaveOut, "Pixel Data (7FE0,0010)", "its RLE fragment is not all in the file");
      return;
    }
    const std::string fault = RleFrameFault(reinterpret_cast<const unsigned char *>(buffer.data()) + offset,
                                            length,
                                            m_Header.samplesPerPixel * (m_Header.bitsAllocated / 8),
                                            std::uint64_t(m_Header.rows) * m_Header.columns);
    if (!fault.empty())
    {
      Fault(Effect::LeaveOut, "Pixel Data (7FE0,0010)", fault + "; the file is not decoded");
    }
  }

  // A JPEG, JPEG-LS or JPEG 2000 frame's markers against the header, before GDCM's codecs see it:
  // the frame is every fragment after the Basic Offset Table (PS3.5 A.4: one frame, one or more).
  void
  CheckCompressedFrame(const DicomFileStructure & structure, const std::string & buffer)
  {
    const DicomTransferSyntax * syntax = FindDicomTransferSyntax(structure.transferSyntax);
    if (!syntax || structure.fragments.size() < 2)
    {
      Fault(Effect::LeaveOut, "Pixel Data (7FE0,0010)", "holds no compressed frame after the Basic Offset Table");
      return;
    }
    std::string frame;
    for (std::size_t i = 1; i < structure.fragments.size(); ++i)
    {
      const auto [offset, length] = structure.fragments[i];
      if (offset + length > buffer.size())
      {
        Fault(Effect::LeaveOut, "Pixel Data (7FE0,0010)", "its fragments are not all in the file");
        return;
      }
      frame.append(buffer, offset, length);
    }
    const std::string fault = CompressedFrameFault(syntax->codec,
                                                   reinterpret_cast<const unsigned char *>(frame.data()),
                                                   frame.size(),
                                                   { m_Header.rows, m_Header.columns, m_Header.bitsAllocated });
    if (!fault.empty())
    {
      Fault(Effect::LeaveOut,
            "Pixel Data (7FE0,0010)",
            std::string(syntax->name) + ": " + fault + "; the file is not decoded");
    }
  }

  // The lossy compression declared: by the transfer syntax, or by (0028,2110) for pixels that
  // went through one before (a JPEG baseline series converted to explicit VR keeps its loss).
  void
  ReadLossyCompression(const Fields & f, const std::string & transferSyntax)
  {
    const DicomTransferSyntax * syntax = FindDicomTransferSyntax(transferSyntax);
    if (syntax && syntax->lossy)
    {
      m_Header.lossyCompression = syntax->name;
    }
    else if (f.Text(0x0028, 0x2110) == "01")
    {
      const std::string method = f.Text(0x0028, 0x2114);
      m_Header.lossyCompression =
        "Lossy Image Compression (0028,2110) 01" + (method.empty() ? std::string() : " (" + method + ")");
    }
  }

  void
  CheckRescale(const Fields & f)
  {
    for (const auto & [element, name, value] :
         { std::tuple<std::uint16_t, const char *, double *>{
             0x1052, "Rescale Intercept (0028,1052)", &m_Header.rescaleIntercept },
           std::tuple<std::uint16_t, const char *, double *>{
             0x1053, "Rescale Slope (0028,1053)", &m_Header.rescaleSlope } })
    {
      if (!f.Has(0x0028, element))
      {
        continue;
      }
      const std::vector<double> v = f.Numbers(0x0028, element);
      if (v.size() != 1 || !std::isfinite(v[0]) || std::abs(v[0]) > RescaleLimit || (element == 0x1053 && v[0] == 0))
      {
        Fault(Effect::LeaveOut,
              name,
              "\"" + f.Text(0x0028, element) + "\": must be one finite number within ±1e6" +
                (element == 0x1053 ? ", not 0" : ""));
        continue;
      }
      *value = v[0];
    }
  }

  void
  CheckGeometry(const Fields & f)
  {
    const auto field = [&](std::uint16_t group, std::uint16_t element, const char * name, std::size_t count) {
      const std::vector<double> v = f.Numbers(group, element);
      bool                      ok = v.size() == count;
      for (double x : v)
      {
        ok = ok && std::isfinite(x);
      }
      if (!ok)
      {
        Fault(Effect::RefuseSeries,
              name,
              f.Has(group, element) ? "\"" + f.Text(group, element) + "\": not " + std::to_string(count) + " numbers"
                                    : std::string("missing: the slice's place is unknown"));
      }
      return ok ? v : std::vector<double>();
    };
    const std::vector<double> spacing = field(0x0028, 0x0030, "Pixel Spacing (0028,0030)", 2);
    if (!spacing.empty())
    {
      if (!(spacing[0] > 0 && spacing[1] > 0 && spacing[0] <= LargestPixelSpacing && spacing[1] <= LargestPixelSpacing))
      {
        Fault(Effect::RefuseSeries,
              "Pixel Spacing (0028,0030)",
              "\"" + f.Text(0x0028, 0x0030) + "\": the spacings must be positive (and at most 1000 mm)");
      }
      m_Header.rowSpacing = spacing[0];
      m_Header.columnSpacing = spacing[1];
    }
    const std::vector<double> position = field(0x0020, 0x0032, "Image Position Patient (0020,0032)", 3);
    if (!position.empty())
    {
      m_Header.position = cfr::Vector3(position[0], position[1], position[2]);
      if (m_Header.position.cwiseAbs().maxCoeff() > CoordinateLimit)
      {
        Fault(Effect::RefuseSeries,
              "Image Position Patient (0020,0032)",
              "\"" + f.Text(0x0020, 0x0032) + "\": beyond ±1e6 mm");
      }
    }
    const std::vector<double> orientation = field(0x0020, 0x0037, "Image Orientation Patient (0020,0037)", 6);
    if (!orientation.empty())
    {
      const cfr::Vector3 row(orientation[0], orientation[1], orientation[2]);
      const cfr::Vector3 column(orientation[3], orientation[4], orientation[5]);
      if (std::abs(row.norm() - 1) > OrientationTolerance || std::abs(column.norm() - 1) > OrientationTolerance ||
          std::abs(row.dot(column)) > OrientationTolerance)
      {
        Fault(Effect::RefuseSeries,
              "Image Orientation Patient (0020,0037)",
              "\"" + f.Text(0x0020, 0x0037) + "\": not two unit vectors at right angles");
        return;
      }
      // Orthonormalised: the values are written with a few decimals.
      m_Header.rowDirection = row.normalized();
      m_Header.columnDirection = (column - column.dot(m_Header.rowDirection) * m_Header.rowDirection).normalized();
    }
  }

  void
  ReadIdentity(const Fields & f)
  {
    m_Header.sopInstanceUID = f.Text(0x0008, 0x0018);
    m_Header.modality = f.Text(0x0008, 0x0060);
    m_Header.seriesDescription = f.Text(0x0008, 0x103E);
    m_Header.seriesInstanceUID = f.Text(0x0020, 0x000E);
    const std::vector<double> thickness = f.Numbers(0x0018, 0x0050);
    m_Header.sliceThickness =
      thickness.size() == 1 && std::isfinite(thickness[0]) && thickness[0] > 0 ? thickness[0] : 0;
  }

  void
  RequireSeries()
  {
    if (m_Header.seriesInstanceUID.empty())
    {
      Fault(Effect::LeaveOut, "Series Instance UID (0020,000E)", "missing: the slice belongs to no series");
    }
  }

private:
  DicomSliceHeader & m_Header;
};
} // namespace

std::string
DicomFault::Message() const
{
  return file + ": " + Detail();
}

std::string
DicomFault::Detail() const
{
  return (field.empty() ? std::string() : field + ": ") + what;
}

bool
DicomSliceHeader::LeftOut() const
{
  for (const DicomFault & f : faults)
  {
    if (f.effect == DicomFault::Effect::LeaveOut)
    {
      return true;
    }
  }
  return false;
}

std::string
DicomSliceHeader::FirstFault() const
{
  return faults.empty() ? std::string() : faults.front().Message();
}

std::string
DicomSliceHeader::FirstFaultDetail() const
{
  return faults.empty() ? std::string() : faults.front().Detail();
}

std::uint64_t
DicomSliceHeader::DeclaredPixelBytes() const
{
  return static_cast<std::uint64_t>(rows) * columns * samplesPerPixel * numberOfFrames * (bitsAllocated / 8);
}

cfr::ImagePlane
DicomSliceHeader::Plane() const
{
  cfr::ImagePlane plane;
  plane.origin = position;
  plane.u = rowDirection;
  plane.v = columnDirection;
  return plane;
}

namespace
{
// One file's header checked by our rules, with what GDCM's probe reads when every rule passed.
struct CheckedHeader
{
  DicomSliceHeader              header;
  bool                          toProbe = false;
  GdcmProbeHeader               probe;
  std::vector<DicomSliceHeader> frames; // of a multi-frame file (itkDicomEnhancedImage.h)
};

CheckedHeader
CheckSliceHeader(const std::string & file)
{
  CheckedHeader      checked;
  DicomSliceHeader & header = checked.header;
  header.file = file;
  Checker            check(header);
  std::string        buffer;
  DicomFileStructure structure;
  if (!check.ReadStructure(buffer, structure))
  {
    return checked;
  }
  // GDCM reads the header only: up to the pixel data, from the bytes the walk accepted (a
  // deflated data set whole: its offsets are into it inflated).
  const std::uint64_t headerBytes =
    structure.hasPixelData && !structure.deflated ? structure.pixelDataOffset : buffer.size();
  std::string        headerText = buffer.substr(0, headerBytes);
  std::istringstream stream(headerText);
  gdcm::Reader       reader;
  reader.SetStream(stream);
  const gdcm::Tag pixelData(0x7FE0, 0x0010);
  bool            read = false;
  const QuietGdcm quiet;
  try
  {
    read = reader.ReadUpToTag(pixelData, std::set<gdcm::Tag>{ pixelData });
  }
  catch (const std::exception &)
  {
    read = false;
  }
  if (!read && structure.hasPixelData)
  {
    check.Fault(DicomFault::Effect::LeaveOut, "", "GDCM cannot read its header");
    return checked;
  }
  const Fields fields(reader.GetFile().GetDataSet());
  check.ReadIdentity(fields);
  check.CheckSopClass(fields);
  if (!header.faults.empty())
  {
    return checked; // not an image: its other fields do not matter
  }
  header.isImage = true;
  check.RequireSeries();
  check.CheckPixelModule(fields);
  check.CheckPixelData(structure, buffer);
  if (IsMultiFrameImageSopClass(header.sopClassUID))
  {
    // Each frame's geometry and rescale are in its functional groups, checked per frame.
    checked.frames = header.faults.empty() ? ReadMultiFrameHeaders(fields.DataSet(), header) : checked.frames;
  }
  else
  {
    check.CheckRescale(fields);
    check.CheckGeometry(fields);
  }
  check.ReadLossyCompression(fields, structure.transferSyntax);
  // Last, on a slice every rule of ours passed: GDCM's own reading, where it may abort; compressed
  // and deflated pixels decoded there too, so that no codec dies on a damaged frame in this process.
  checked.toProbe = header.faults.empty();
  const bool decode = structure.encapsulated || structure.deflated;
  checked.probe = { decode ? std::move(buffer) : std::move(headerText),
                    structure.explicitVR,
                    structure.bigEndian,
                    structure.encapsulated,
                    decode,
                    header.DeclaredPixelBytes() };
  return checked;
}

// Each multi-frame file GDCM's probe passed becomes its frames; any other header stays one.
std::vector<DicomSliceHeader>
ExpandMultiFrameHeaders(std::vector<DicomSliceHeader> headers, std::vector<std::vector<DicomSliceHeader>> frames)
{
  std::vector<DicomSliceHeader> expanded;
  for (std::size_t i = 0; i < headers.size(); ++i)
  {
    if (frames[i].empty() || !headers[i].faults.empty())
    {
      expanded.push_back(std::move(headers[i]));
      continue;
    }
    std::move(frames[i].begin(), frames[i].end(), std::back_inserter(expanded));
  }
  return expanded;
}

// Headers held for one probe exchange at most: a series of ordinary headers goes in one.
constexpr std::size_t ProbeBatchBytes = 16u << 20;
} // namespace

std::vector<DicomSliceHeader>
ReadDicomSliceHeaders(const std::vector<std::string> & files)
{
  std::vector<DicomSliceHeader>              headers;
  std::vector<std::vector<DicomSliceHeader>> frames; // of each header, when multi-frame
  std::vector<GdcmProbeHeader>               batch;
  std::vector<std::size_t>                   of; // the header each of the batch is
  std::size_t                                bytes = 0;
  const auto                                 probe = [&] {
    const std::vector<std::string> died = ProbeHeadersWithGdcm(batch);
    for (std::size_t i = 0; i < died.size(); ++i)
    {
      if (!died[i].empty())
      {
        Checker(headers[of[i]])
          .Fault(DicomFault::Effect::LeaveOut, "", died[i] + "; the file is not read (GDCM " GDCM_VERSION ")");
      }
    }
    batch.clear();
    of.clear();
    bytes = 0;
  };
  for (const std::string & file : files)
  {
    CheckedHeader checked = CheckSliceHeader(file);
    headers.push_back(std::move(checked.header));
    frames.push_back(std::move(checked.frames));
    if (checked.toProbe)
    {
      bytes += checked.probe.header.size();
      batch.push_back(std::move(checked.probe));
      of.push_back(headers.size() - 1);
    }
    if (bytes > ProbeBatchBytes)
    {
      probe();
    }
  }
  probe();
  return ExpandMultiFrameHeaders(std::move(headers), std::move(frames));
}

DicomSliceHeader
ReadDicomSliceHeader(const std::string & file)
{
  return ReadDicomSliceHeaders({ file }).front();
}

} // namespace itk
