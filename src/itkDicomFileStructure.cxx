/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomFileStructure.h"

#include "itkDicomTransferSyntax.h"

#include "gdcmDicts.h"
#include "gdcmGlobal.h"
#include "gdcmVR.h"

#include <algorithm>
#include <cstdio>
#include <iterator>
#include <cstring>

#include <zlib.h> // the system zlib, as ITK's ITKZLIB module links it

namespace itk
{
namespace
{
constexpr std::uint32_t Undefined = 0xFFFFFFFFu;
constexpr int           MaxDepth = 16;
constexpr std::uint64_t LargestInflated = 512u << 20;

struct NeedMore
{};
struct Malformed
{
  std::string what;
};

std::string
TagText(std::uint16_t group, std::uint16_t element)
{
  char text[16];
  std::snprintf(text, sizeof text, "(%04X,%04X)", group, element);
  return text;
}

// The VRs: whether their explicit encoding has two reserved bytes and a 32-bit length, and the
// size of one binary value (a length must be a multiple of it; 0 for text).
struct VRInfo
{
  char     name[3];
  bool     longForm;
  unsigned valueSize;
};
const VRInfo VRs[] = { { "AE", false, 0 }, { "AS", false, 0 }, { "AT", false, 4 }, { "CS", false, 0 },
                       { "DA", false, 0 }, { "DS", false, 0 }, { "DT", false, 0 }, { "FL", false, 4 },
                       { "FD", false, 8 }, { "IS", false, 0 }, { "LO", false, 0 }, { "LT", false, 0 },
                       { "OB", true, 0 },  { "OD", true, 0 },  { "OF", true, 0 },  { "OL", true, 0 },
                       { "OV", true, 0 },  { "OW", true, 0 },  { "PN", false, 0 }, { "SH", false, 0 },
                       { "SL", false, 4 }, { "SQ", true, 0 },  { "SS", false, 2 }, { "ST", false, 0 },
                       { "SV", true, 8 },  { "TM", false, 0 }, { "UC", true, 0 },  { "UI", false, 0 },
                       { "UL", false, 4 }, { "UN", true, 0 },  { "UR", true, 0 },  { "US", false, 2 },
                       { "UT", true, 0 },  { "UV", true, 8 } };

// Image attributes GDCM reads through gdcm::Attribute, which asserts on a VR other than the
// standard's (or UN), and that the header check's fields do not cover: checked here.
struct ImageAttribute
{
  std::uint16_t group, element;
  char          vr[3];
};
const ImageAttribute ImageAttributes[] = {
  { 0x0018, 0x0088, "DS" }, { 0x0018, 0x1164, "DS" }, { 0x0018, 0x2010, "DS" },
  { 0x0028, 0x0009, "AT" }, { 0x0028, 0x0034, "IS" }, { 0x3004, 0x000C, "DS" }
};

// The VR an image attribute must have, or empty when the tag is not one of them or vr is right:
// the listed tags and every tag of the Image Pixel group (0028), against GDCM's own dictionary.
std::string
WrongImageAttributeVR(std::uint16_t group, std::uint16_t element, const char * vr)
{
  const gdcm::VR found = gdcm::VR::GetVRType(std::string(vr, 2).c_str());
  if (found == gdcm::VR::UN)
  {
    return std::string();
  }
  for (const ImageAttribute & a : ImageAttributes)
  {
    if (a.group == group && a.element == element)
    {
      return vr[0] == a.vr[0] && vr[1] == a.vr[1] ? std::string() : std::string(a.vr);
    }
  }
  // The header check names these unsigned 16-bit fields itself (RequireUnsigned), by their names.
  static const std::uint16_t fields[] = { 0x0002, 0x0010, 0x0011, 0x0100, 0x0101, 0x0102, 0x0103 };
  if (group != 0x0028 || std::find(std::begin(fields), std::end(fields), element) != std::end(fields))
  {
    return std::string();
  }
  const gdcm::VR expected = gdcm::Global::GetInstance().GetDicts().GetDictEntry(gdcm::Tag(group, element)).GetVR();
  if (expected == gdcm::VR::INVALID || expected.Compatible(found))
  {
    return std::string();
  }
  return gdcm::VR::GetVRString(expected);
}

const VRInfo *
FindVR(const char * vr)
{
  for (const VRInfo & v : VRs)
  {
    if (vr[0] == v.name[0] && vr[1] == v.name[1])
    {
      return &v;
    }
  }
  return nullptr;
}

class Walker
{
public:
  Walker(const unsigned char * data, std::uint64_t size, std::uint64_t fileSize, DicomFileStructure & out)
    : m_Data(data)
    , m_Size(size < fileSize ? size : fileSize)
    , m_FileSize(fileSize)
    , m_Out(out)
  {}

  void
  Walk()
  {
    const std::uint64_t         start = FileMeta();
    const DicomTransferSyntax * syntax = FindDicomTransferSyntax(m_Out.transferSyntax);
    if (!syntax)
    {
      m_Out.unsupported = true;
      throw Malformed{ "Transfer Syntax UID (0002,0010) " + m_Out.transferSyntax +
                       " is not one GDCM " GDCM_VERSION " decodes here (docs/dicom-input.md lists them); convert the "
                       "file to explicit VR little endian, e.g. dcmconv +te or gdcmconv --raw" };
    }
    m_Out.explicitVR = syntax->explicitVR;
    m_Out.bigEndian = syntax->bigEndian;
    m_Out.deflated = syntax->deflated;
    m_Encapsulated = syntax->codec != DicomTransferSyntax::Codec::Native;
    m_BigEndian = syntax->bigEndian; // the file meta group is little endian whatever the syntax
    if (!syntax->deflated)
    {
      Elements(start, 0, false, m_Out.explicitVR, 0, true);
      return;
    }
    // Walked inflated, as GDCM parses it: the walk's rules then hold for what GDCM reads.
    const std::string inflated = Inflate(start);
    m_Data = reinterpret_cast<const unsigned char *>(inflated.data());
    m_Size = m_FileSize = inflated.size();
    if (m_FileSize < 8)
    {
      throw Malformed{ "the deflated data set inflates to " + std::to_string(m_FileSize) + " bytes: no data element" };
    }
    Elements(0, 0, false, true, 0, true);
    m_Data = nullptr; // the inflated bytes end here; offsets stay those of the inflated data set
  }

private:
  // `n` bytes at `at` must be in the buffer; beyond it but in the file, ask for more.
  void
  Need(std::uint64_t at, std::uint64_t n, const char * what)
  {
    if (at + n <= m_Size)
    {
      return;
    }
    if (at + n <= m_FileSize)
    {
      throw NeedMore{};
    }
    throw Malformed{ std::string("the file ends inside ") + what + " at byte " + std::to_string(at) };
  }
  std::uint16_t
  U16(std::uint64_t at) const
  {
    return m_BigEndian ? static_cast<std::uint16_t>((m_Data[at] << 8) | m_Data[at + 1])
                       : static_cast<std::uint16_t>(m_Data[at] | (m_Data[at + 1] << 8));
  }
  std::uint32_t
  U32(std::uint64_t at) const
  {
    return m_BigEndian ? (static_cast<std::uint32_t>(U16(at)) << 16) | U16(at + 2)
                       : static_cast<std::uint32_t>(U16(at)) | (static_cast<std::uint32_t>(U16(at + 2)) << 16);
  }

  // The file meta group: explicit VR little endian, group 0002, defined lengths. Returns where
  // the data set begins.
  std::uint64_t
  FileMeta()
  {
    if (m_FileSize < 132)
    {
      throw Malformed{ "not a DICOM Part 10 file (" + std::to_string(m_FileSize) +
                       " bytes, shorter than the 128-byte preamble and \"DICM\")" };
    }
    Need(0, 132, "the preamble");
    if (std::memcmp(m_Data + 128, "DICM", 4) != 0)
    {
      throw Malformed{ "no \"DICM\" at byte 128: not a DICOM Part 10 file" };
    }
    std::uint64_t pos = 132;
    while (true)
    {
      if (pos + 2 > m_FileSize)
      {
        break;
      }
      Need(pos, 2, "the file meta group");
      if (U16(pos) != 0x0002)
      {
        break;
      }
      Need(pos, 8, "a file meta element");
      const std::uint16_t element = U16(pos + 2);
      const char *        vr = reinterpret_cast<const char *>(m_Data + pos + 4);
      const VRInfo *      info = FindVR(vr);
      if (!info)
      {
        throw Malformed{ "file meta element " + TagText(2, element) +
                         " has no valid VR: the file meta group must be explicit VR little endian" };
      }
      if (vr[0] == 'S' && vr[1] == 'Q')
      {
        throw Malformed{ "file meta element " + TagText(2, element) + " has VR SQ (GDCM asserts on a sequence there)" };
      }
      std::uint64_t header = 8, length = U16(pos + 6);
      if (info->longForm)
      {
        Need(pos, 12, "a file meta element");
        header = 12;
        length = U32(pos + 8);
      }
      if (length == Undefined)
      {
        throw Malformed{ "file meta element " + TagText(2, element) + " has an undefined length" };
      }
      Need(pos + header, length, "the file meta group");
      if (element == 0x0010)
      {
        std::string uid(reinterpret_cast<const char *>(m_Data + pos + header), length);
        while (!uid.empty() && (uid.back() == '\0' || uid.back() == ' '))
        {
          uid.pop_back();
        }
        m_Out.transferSyntax = uid;
      }
      pos += header + length;
    }
    if (m_Out.transferSyntax.empty())
    {
      throw Malformed{ "no Transfer Syntax UID (0002,0010) in the file meta group" };
    }
    // GDCM reads a tag after the meta group and asserts when the file ends there.
    if (pos + 8 > m_FileSize)
    {
      throw Malformed{ "no data set after the file meta group" };
    }
    return pos;
  }

  // The data set after the file meta group (from `start`), inflated (raw deflate, RFC 1951, as
  // PS3.5 A.5 has it); the whole file must be in the buffer. At most LargestInflated bytes.
  std::string
  Inflate(std::uint64_t start)
  {
    if (m_Size < m_FileSize)
    {
      throw NeedMore{};
    }
    z_stream z{};
    if (inflateInit2(&z, -MAX_WBITS) != Z_OK)
    {
      throw Malformed{ "zlib cannot start inflating the deflated data set" };
    }
    std::string out;
    z.next_in = const_cast<unsigned char *>(m_Data + start);
    z.avail_in = static_cast<uInt>(m_FileSize - start);
    int status = Z_OK;
    while (status == Z_OK)
    {
      if (out.size() >= LargestInflated)
      {
        inflateEnd(&z);
        throw Malformed{ "the deflated data set inflates to more than " + std::to_string(LargestInflated >> 20) +
                         " MB; not an image slice" };
      }
      const std::size_t had = out.size();
      out.resize(had + (1u << 20));
      z.next_out = reinterpret_cast<unsigned char *>(&out[had]);
      z.avail_out = 1u << 20;
      status = inflate(&z, Z_NO_FLUSH);
      out.resize(had + (1u << 20) - z.avail_out);
    }
    inflateEnd(&z);
    if (status != Z_STREAM_END)
    {
      throw Malformed{ "the deflated data set does not inflate (zlib: " +
                       std::string(z.msg                   ? z.msg
                                   : status == Z_BUF_ERROR ? "it ends early"
                                                           : "corrupt") +
                       ")" };
    }
    return out;
  }

  // A data element's tag, VR (explicit VR only) and value length as its header declares them.
  struct ElementHeader
  {
    std::uint16_t  group, element;
    std::string    tag;
    char           vr[2];
    const VRInfo * info; // explicit VR only
    std::uint64_t  size, length;

    bool
    IsPixelData() const
    {
      return group == 0x7FE0 && element == 0x0010;
    }
    bool
    HasVR(const char * name) const
    {
      return std::memcmp(vr, name, 2) == 0;
    }
  };

  // Data elements from `pos`: to `end`, or (delimited) to an item delimiter, or (top) to the pixel
  // data or the end of the file. Returns the position after them.
  std::uint64_t
  Elements(std::uint64_t pos, std::uint64_t end, bool delimited, bool explicitVR, int depth, bool top)
  {
    while (true)
    {
      if (top && pos == m_FileSize)
      {
        return pos;
      }
      if (!top && !delimited && pos == end)
      {
        return pos;
      }
      Need(pos, 8, "a data element");
      if (U16(pos) == 0xFFFE)
      {
        if (delimited && U16(pos + 2) == 0xE00D)
        {
          return pos + 8;
        }
        throw Malformed{ "item tag " + TagText(U16(pos), U16(pos + 2)) + " where a data element belongs, at byte " +
                         std::to_string(pos) };
      }
      const ElementHeader h = Header(pos, explicitVR, top);
      const std::uint64_t value = pos + h.size;
      if (top && h.IsPixelData())
      {
        // GDCM reads the elements after the pixel data too: walk them as well.
        const std::uint64_t after = PixelData(value, h.length, explicitVR ? std::string(h.vr, 2) : std::string());
        if (after >= m_FileSize)
        {
          return value;
        }
        pos = after;
        continue;
      }
      if (h.length == Undefined)
      {
        pos = UndefinedLengthValue(h, value, explicitVR, depth);
        continue;
      }
      CheckDefinedLength(h, pos, value, !top && !delimited ? end : m_FileSize);
      if (explicitVR && h.HasVR("SQ"))
      {
        Sequence(value, value + h.length, false, explicitVR, depth + 1);
      }
      pos = value + h.length;
    }
  }

  // The header of the data element at `pos` (not an item tag), its VR checked in explicit VR.
  ElementHeader
  Header(std::uint64_t pos, bool explicitVR, bool top)
  {
    ElementHeader h{ U16(pos), U16(pos + 2), TagText(U16(pos), U16(pos + 2)), { 0, 0 }, nullptr, 8, 0 };
    if (h.group == 0x00FF && h.element == 0x4AA5)
    {
      throw Malformed{ "element " + h.tag + " (GDCM reads it as pixel data of a broken writer)" };
    }
    if (!explicitVR)
    {
      h.length = U32(pos + 4);
      return h;
    }
    std::memcpy(h.vr, m_Data + pos + 4, 2);
    h.info = FindVR(h.vr);
    if (!h.info)
    {
      throw Malformed{ "element " + h.tag + " at byte " + std::to_string(pos) + " has no valid VR" };
    }
    if (const std::string expected = top ? WrongImageAttributeVR(h.group, h.element, h.vr) : std::string();
        !expected.empty())
    {
      throw Malformed{ "element " + h.tag + " has VR " + std::string(h.vr, 2) + " where " + expected +
                       " belongs (GDCM asserts on it)" };
    }
    if (h.info->longForm)
    {
      Need(pos, 12, "a data element");
      h.size = 12;
      h.length = U32(pos + 8);
    }
    else
    {
      h.length = U16(pos + 6);
    }
    return h;
  }

  // A value of undefined length below the top: an icon's fragments or a delimited sequence.
  // Returns the position after it.
  std::uint64_t
  UndefinedLengthValue(const ElementHeader & h, std::uint64_t value, bool explicitVR, int depth)
  {
    if (h.IsPixelData())
    {
      return Fragments(value, nullptr); // an icon's compressed pixel data, inside an item
    }
    const bool sequence = !explicitVR || h.HasVR("SQ");
    const bool unknown = explicitVR && h.HasVR("UN");
    if (!sequence && !unknown)
    {
      throw Malformed{ "element " + h.tag + " of VR " + std::string(h.vr, 2) + " has an undefined length" };
    }
    // A UN of undefined length holds implicit VR items (CP 246).
    return Sequence(value, 0, true, unknown ? false : explicitVR, depth + 1);
  }

  // A defined length must be even, a multiple of the VR's value size and end within `limit`
  // (the enclosing item's end, else the file's).
  void
  CheckDefinedLength(const ElementHeader & h, std::uint64_t pos, std::uint64_t value, std::uint64_t limit) const
  {
    const std::uint64_t length = h.length;
    if (length % 2 != 0)
    {
      throw Malformed{ "element " + h.tag + " has an odd length (" + std::to_string(length) +
                       "); DICOM values have even lengths" };
    }
    if (const unsigned size = h.info ? h.info->valueSize : 0)
    {
      if (length % size != 0)
      {
        throw Malformed{ "element " + h.tag + " of VR " + std::string(h.vr, 2) + " has " + std::to_string(length) +
                         " bytes, not a multiple of " + std::to_string(size) };
      }
    }
    if (value + length > limit || value + length > m_FileSize)
    {
      throw Malformed{ "element " + h.tag + " at byte " + std::to_string(pos) + " declares " + std::to_string(length) +
                       " bytes, more than " +
                       (value + length > m_FileSize ? std::string("the file") : std::string("its item")) + " holds" };
    }
  }

  // Items from `pos`: to `end`, or (delimited) to a sequence delimiter.
  std::uint64_t
  Sequence(std::uint64_t pos, std::uint64_t end, bool delimited, bool explicitVR, int depth)
  {
    if (depth > MaxDepth)
    {
      throw Malformed{ "sequences nested deeper than " + std::to_string(MaxDepth) };
    }
    while (true)
    {
      if (!delimited && pos == end)
      {
        return pos;
      }
      Need(pos, 8, "a sequence");
      const std::uint16_t group = U16(pos), element = U16(pos + 2);
      const std::uint32_t length = U32(pos + 4);
      if (group == 0xFFFE && element == 0xE0DD && delimited)
      {
        return pos + 8;
      }
      if (group != 0xFFFE || element != 0xE000)
      {
        throw Malformed{ "a sequence holds " + TagText(group, element) + " where an item belongs, at byte " +
                         std::to_string(pos) };
      }
      const std::uint64_t item = pos + 8;
      if (length == Undefined)
      {
        pos = Elements(item, 0, true, explicitVR, depth, false);
        continue;
      }
      if ((!delimited && item + length > end) || item + length > m_FileSize)
      {
        throw Malformed{ "a sequence item at byte " + std::to_string(pos) + " declares " + std::to_string(length) +
                         " bytes, more than its sequence holds" };
      }
      Elements(item, item + length, false, explicitVR, depth, false);
      pos = item + length;
    }
  }

  // Returns the position after the pixel data (the file's size when it is cut short).
  std::uint64_t
  PixelData(std::uint64_t value, std::uint64_t length, const std::string & vr)
  {
    m_Out.hasPixelData = true;
    m_Out.pixelDataOffset = value;
    if (!vr.empty() && vr != "OB" && vr != "OW")
    {
      throw Malformed{ "Pixel Data (7FE0,0010) has VR " + vr + ", not OB or OW" };
    }
    if (length != Undefined)
    {
      if (m_Encapsulated)
      {
        throw Malformed{ "Pixel Data (7FE0,0010) has a defined length in the compressed transfer syntax " +
                         m_Out.transferSyntax };
      }
      m_Out.pixelDataLength = length;
      m_Out.pixelDataAvailable = value + length <= m_FileSize ? length : m_FileSize - value;
      return value + length;
    }
    if (!m_Encapsulated)
    {
      throw Malformed{
        "Pixel Data (7FE0,0010) has an undefined length (compressed fragments) in the uncompressed transfer syntax " +
        m_Out.transferSyntax
      };
    }
    m_Out.encapsulated = true;
    const std::uint64_t after = Fragments(value, &m_Out.pixelDataLength);
    m_Out.pixelDataAvailable = m_Out.pixelDataLength;
    return after;
  }

  // Fragments from `pos` (the offset table and the compressed frames, each an item of defined
  // length) to their sequence delimiter; adds their lengths to `total`. Returns the position after.
  std::uint64_t
  Fragments(std::uint64_t pos, std::uint64_t * total)
  {
    while (true)
    {
      Need(pos, 8, "the pixel data fragments");
      const std::uint16_t group = U16(pos), element = U16(pos + 2);
      const std::uint32_t length = U32(pos + 4);
      if (group == 0xFFFE && element == 0xE0DD)
      {
        return pos + 8;
      }
      if (group != 0xFFFE || element != 0xE000 || length == Undefined)
      {
        throw Malformed{ "the pixel data fragments hold " + TagText(group, element) + " at byte " +
                         std::to_string(pos) };
      }
      Need(pos + 8, length, "a pixel data fragment");
      if (total)
      {
        *total += length;
        m_Out.fragments.emplace_back(pos + 8, length);
      }
      pos += 8 + static_cast<std::uint64_t>(length);
    }
  }

  const unsigned char * m_Data;
  std::uint64_t         m_Size;
  std::uint64_t         m_FileSize;
  DicomFileStructure &  m_Out;
  bool                  m_Encapsulated = false;
  bool                  m_BigEndian = false;
};
} // namespace

DicomFileStructure
WalkDicomFile(const unsigned char * data, std::uint64_t size, std::uint64_t fileSize)
{
  DicomFileStructure out;
  try
  {
    Walker(data, size, fileSize, out).Walk();
  }
  catch (const NeedMore &)
  {
    out.needMore = true;
  }
  catch (const Malformed & m)
  {
    out.fault = m.what;
  }
  return out;
}

std::string
RleFrameFault(const unsigned char * frame, std::uint64_t length, unsigned segments, std::uint64_t segmentBytes)
{
  if (length < 64)
  {
    return "its RLE frame is " + std::to_string(length) + " bytes, shorter than the 64-byte RLE header";
  }
  const auto u32 = [frame](std::uint64_t at) {
    return std::uint32_t(frame[at]) | std::uint32_t(frame[at + 1]) << 8 | std::uint32_t(frame[at + 2]) << 16 |
           std::uint32_t(frame[at + 3]) << 24;
  };
  const std::uint32_t declared = u32(0);
  if (declared != segments || segments < 1 || segments > 15)
  {
    return "its RLE header declares " + std::to_string(declared) + " segments; the pixel format needs " +
           std::to_string(segments) + " (Samples per Pixel × Bits Allocated / 8)";
  }
  if (u32(4) != 64)
  {
    return "its first RLE segment starts at byte " + std::to_string(u32(4)) + ", not 64 (right after the RLE header)";
  }
  for (unsigned s = 0; s < segments; ++s)
  {
    const std::uint64_t begin = u32(4 + 4 * s), end = s + 1 < segments ? u32(8 + 4 * s) : length;
    if (end <= begin || end > length)
    {
      return "its RLE segment " + std::to_string(s + 1) + " spans bytes " + std::to_string(begin) + " to " +
             std::to_string(end) + " of a " + std::to_string(length) + "-byte frame";
    }
    // The decoder's loop, counting instead of writing: a control byte, then its literal or repeated byte.
    std::uint64_t at = begin, decoded = 0;
    while (decoded < segmentBytes)
    {
      if (at >= end)
      {
        return "its RLE segment " + std::to_string(s + 1) + " ends after " + std::to_string(decoded) + " of " +
               std::to_string(segmentBytes) + " bytes";
      }
      const auto          n = static_cast<signed char>(frame[at++]);
      const std::uint64_t take = n >= 0 ? std::uint64_t(n) + 1 : n == -128 ? 0 : 1;
      if (at + take > end)
      {
        return "its RLE segment " + std::to_string(s + 1) + " has a run past its end at byte " + std::to_string(at - 1);
      }
      at += take;
      decoded += n >= 0 ? std::uint64_t(n) + 1 : n == -128 ? 0 : std::uint64_t(1 - n);
    }
    if (decoded != segmentBytes)
    {
      return "its RLE segment " + std::to_string(s + 1) + " decodes to " + std::to_string(decoded) +
             " bytes, not the " + std::to_string(segmentBytes) + " of Rows × Columns";
    }
  }
  return "";
}

} // namespace itk
