/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomCodestreamCheck.h"

#include <cstdio>

namespace itk
{
namespace
{
using Codec = DicomTransferSyntax::Codec;

struct Fault
{
  std::string what;
};

std::string
Hex(unsigned marker)
{
  char text[8];
  std::snprintf(text, sizeof text, "FF%02X", marker & 0xFFu);
  return text;
}

/** A codestream's bytes, big endian, every read inside [0, end). */
class Bytes
{
public:
  Bytes(const unsigned char * data, std::uint64_t length)
    : m_Data(data)
    , m_End(length)
  {
    // A codestream of odd length is padded to an even fragment with one zero byte.
    if (m_End >= 3 && m_Data[m_End - 1] == 0 && !(m_Data[m_End - 2] == 0xFF && m_Data[m_End - 1] == 0xD9))
    {
      --m_End;
    }
  }
  std::uint64_t
  End() const
  {
    return m_End;
  }
  void
  Need(std::uint64_t at, std::uint64_t n, const std::string & what) const
  {
    if (at + n > m_End)
    {
      throw Fault{ what + " at byte " + std::to_string(at) + " runs past the codestream's end (" +
                   std::to_string(m_End) + " bytes: truncated?)" };
    }
  }
  unsigned
  U8(std::uint64_t at) const
  {
    return m_Data[at];
  }
  unsigned
  U16(std::uint64_t at) const
  {
    return (unsigned(m_Data[at]) << 8) | m_Data[at + 1];
  }
  std::uint32_t
  U32(std::uint64_t at) const
  {
    return (std::uint32_t(U16(at)) << 16) | U16(at + 2);
  }
  bool
  EndsWithEndMarker() const
  {
    return m_End >= 2 && U16(m_End - 2) == 0xFFD9;
  }

private:
  const unsigned char * m_Data;
  std::uint64_t         m_End;
};

void
CheckShape(const char * header, std::uint64_t rows, std::uint64_t columns, unsigned components, unsigned precision,
           const DicomFrameShape & shape)
{
  const std::string in = std::string("its ") + header + " declares ";
  if (rows != shape.rows || columns != shape.columns)
  {
    throw Fault{ in + std::to_string(rows) + " rows × " + std::to_string(columns) + " columns, the header " +
                 std::to_string(shape.rows) + " × " + std::to_string(shape.columns) };
  }
  if (components != 1)
  {
    throw Fault{ in + std::to_string(components) + " components; a CT/MR slice has one" };
  }
  if (precision < 2 || precision > shape.bitsAllocated)
  {
    throw Fault{ in + "a precision of " + std::to_string(precision) + " bits, with Bits Allocated " +
                 std::to_string(shape.bitsAllocated) };
  }
}

bool
IsJpegFrameHeader(unsigned m)
{
  return m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
}

// JPEG (ISO 10918-1) or JPEG-LS (ISO 14495-1): SOI, marker segments up to the first scan, EOI.
void
CheckJpeg(const Bytes & b, bool ls, const DicomFrameShape & shape)
{
  const char * family = ls ? "JPEG-LS" : "JPEG";
  b.Need(0, 4, std::string("its ") + family + " codestream");
  if (b.U16(0) != 0xFFD8)
  {
    throw Fault{ std::string("its codestream does not start with the ") + family + " SOI marker (FFD8)" };
  }
  if (!b.EndsWithEndMarker())
  {
    throw Fault{ std::string("its ") + family + " codestream does not end with the EOI marker (FFD9): truncated?" };
  }
  bool frameHeader = false;
  for (std::uint64_t pos = 2; pos + 2 <= b.End() - 2;)
  {
    if (b.U8(pos) != 0xFF)
    {
      throw Fault{ std::string("its ") + family + " codestream has no marker at byte " + std::to_string(pos) };
    }
    const unsigned m = b.U8(pos + 1);
    if (m == 0xFF || (m >= 0xD0 && m <= 0xD7) || m == 0x01)
    {
      pos += m == 0xFF ? 1 : 2; // a fill byte, or a marker without a segment
      continue;
    }
    if (m == 0xD8 || m == 0xD9)
    {
      throw Fault{ std::string("its ") + family + " codestream has " + Hex(m) + " at byte " + std::to_string(pos) +
                   " before any scan" };
    }
    b.Need(pos, 4, "the marker segment " + Hex(m));
    const unsigned length = b.U16(pos + 2);
    b.Need(pos + 2, length < 2 ? 2 : length, "the marker segment " + Hex(m));
    if ((ls && IsJpegFrameHeader(m)) || (!ls && m == 0xF7))
    {
      throw Fault{ "its frame header " + Hex(m) + " is not of the transfer syntax's " + family };
    }
    if (IsJpegFrameHeader(m) || m == 0xF7)
    {
      if (length < 8)
      {
        throw Fault{ "its frame header " + Hex(m) + " is " + std::to_string(length) + " bytes, shorter than 8" };
      }
      CheckShape(ls ? "JPEG-LS frame header (SOF55)" : "JPEG frame header (SOF)",
                 b.U16(pos + 5),
                 b.U16(pos + 7),
                 b.U8(pos + 9),
                 b.U8(pos + 4),
                 shape);
      frameHeader = true;
    }
    if (m == 0xDA)
    {
      if (!frameHeader)
      {
        throw Fault{ std::string("its ") + family + " scan (SOS) comes before any frame header" };
      }
      return; // entropy-coded data follow, to the EOI checked above
    }
    pos += 2 + length;
  }
  throw Fault{ std::string("its ") + family + " codestream has no scan (SOS)" };
}

// JPEG 2000 (ISO 15444-1 Annex A): SOC, SIZ, the main header, tile-parts to the EOC.
void
CheckJpeg2000(const Bytes & b, const DicomFrameShape & shape)
{
  b.Need(0, 4, "its JPEG 2000 codestream");
  if (b.U16(0) != 0xFF4F || b.U16(2) != 0xFF51)
  {
    throw Fault{ "its codestream does not start with the JPEG 2000 SOC and SIZ markers (FF4F FF51; a JP2 file is "
                 "not a DICOM codestream)" };
  }
  b.Need(4, 2, "the SIZ marker segment");
  const unsigned lsiz = b.U16(4);
  if (lsiz < 41)
  {
    throw Fault{ "its SIZ marker segment is " + std::to_string(lsiz) + " bytes, shorter than 41" };
  }
  b.Need(4, lsiz, "the SIZ marker segment");
  const std::uint32_t xsiz = b.U32(8), ysiz = b.U32(12), x0 = b.U32(16), y0 = b.U32(20);
  if (x0 >= xsiz || y0 >= ysiz)
  {
    throw Fault{ "its SIZ marker puts the image offset past the image's size" };
  }
  CheckShape("JPEG 2000 SIZ marker", ysiz - y0, xsiz - x0, b.U16(40), (b.U8(42) & 0x7Fu) + 1, shape);
  if (!b.EndsWithEndMarker())
  {
    throw Fault{ "its JPEG 2000 codestream does not end with the EOC marker (FFD9): truncated?" };
  }
  std::uint64_t pos = 4 + lsiz;
  for (; pos + 4 <= b.End() && b.U16(pos) != 0xFF90; pos += 2 + b.U16(pos + 2))
  {
    if (b.U8(pos) != 0xFF || b.U16(pos + 2) < 2)
    {
      throw Fault{ "its JPEG 2000 main header has no marker segment at byte " + std::to_string(pos) };
    }
    b.Need(pos + 2, b.U16(pos + 2), "the marker segment " + Hex(b.U8(pos + 1)));
  }
  const std::uint64_t eoc = b.End() - 2;
  if (pos >= eoc)
  {
    throw Fault{ "its JPEG 2000 codestream has no tile-part (SOT) before the EOC" };
  }
  while (pos < eoc)
  {
    b.Need(pos, 12, "a JPEG 2000 tile-part header");
    if (b.U16(pos) != 0xFF90 || b.U16(pos + 2) != 10)
    {
      throw Fault{ "its JPEG 2000 codestream has no tile-part (SOT) at byte " + std::to_string(pos) };
    }
    const std::uint32_t psot = b.U32(pos + 6);
    if (psot == 0)
    {
      return; // the last tile-part, to the EOC
    }
    if (psot < 14 || pos + psot > eoc)
    {
      throw Fault{ "its JPEG 2000 tile-part at byte " + std::to_string(pos) + " declares " + std::to_string(psot) +
                   " bytes, past the EOC at byte " + std::to_string(eoc) + " (truncated or a wrong length)" };
    }
    pos += psot;
  }
}
} // namespace

std::string
CompressedFrameFault(Codec codec, const unsigned char * frame, std::uint64_t length, const DicomFrameShape & shape)
{
  const Bytes bytes(frame, length);
  try
  {
    switch (codec)
    {
      case Codec::Jpeg:
      case Codec::JpegLs:
        CheckJpeg(bytes, codec == Codec::JpegLs, shape);
        break;
      case Codec::Jpeg2000:
        CheckJpeg2000(bytes, shape);
        break;
      default:
        break;
    }
  }
  catch (const Fault & f)
  {
    return f.what;
  }
  return "";
}

} // namespace itk
