/*=========================================================================
 *  CurveFiducialRegistration — libFuzzer target: DICOM slices with their tags mutated, through the
 *  header check, and then, when the check passes the file, through what reaches GDCM (ITK's
 *  GDCMImageIO reading it). Neither may crash or abort: GDCM's assertions are the bugs sought.
 *
 *  The custom mutator edits the inputs as DICOM: it lists the top-level data elements of the file
 *  (implicit or explicit VR little endian) and replaces one element's value by a value that tests
 *  a rule (0, 1, 32, 65535, "0\0", "nan", "1e308", SOP classes, …), removes it, inserts a tag the
 *  seeds lack (overlays, LUTs, frames, …), or damages its VR or length; now and then it leaves the
 *  bytes to libFuzzer's own mutations.
 *=========================================================================*/
#include "itkDicomHeaderCheck.h"
#include "itkDicomSeriesScan.h"

#include "itkGDCMImageIO.h"
#include "itkImage.h"
#include "itkImageFileReader.h"

#include "gdcmTrace.h"

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <sys/mman.h>
#include <unistd.h>

extern "C" std::size_t
LLVMFuzzerMutate(std::uint8_t * data, std::size_t size, std::size_t maxSize);

namespace
{
// The input as a file GDCM can open by name, without touching the disk.
std::string
AsFile(const std::uint8_t * data, std::size_t size)
{
  static const int fd = ::memfd_create("cfr-dicom-fuzz", 0);
  if (fd < 0 || ::ftruncate(fd, 0) != 0 || ::pwrite(fd, data, size, 0) != static_cast<ssize_t>(size))
  {
    std::abort();
  }
  return "/proc/self/fd/" + std::to_string(fd);
}

struct Element
{
  std::size_t   start = 0;  // the tag
  std::size_t   header = 0; // tag, VR, length
  std::size_t   length = 0; // of the value
  std::uint16_t group = 0, element = 0;
  bool          longLength = true; // a 32-bit length field
};

std::uint16_t
U16(const std::uint8_t * p)
{
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}

bool
IsExplicit(const std::uint8_t * data, std::size_t size)
{
  // The phantom seeds name their transfer syntax right after the meta group's first elements:
  // every syntax but implicit VR little endian ("1.2.840.10008.1.2" and its pad) is explicit.
  const std::string text(reinterpret_cast<const char *>(data), size < 400 ? size : 400);
  const std::size_t at = text.find("1.2.840.10008.1.2");
  return at != std::string::npos && at + 17 < text.size() && text[at + 17] == '.';
}

// The top-level elements after the file meta group (defined lengths only; a sequence is one element).
std::vector<Element>
ListElements(const std::uint8_t * data, std::size_t size)
{
  std::vector<Element> list;
  if (size < 132 || std::memcmp(data + 128, "DICM", 4) != 0)
  {
    return list;
  }
  const bool  dataSetExplicit = IsExplicit(data, size);
  std::size_t pos = 132;
  while (pos + 8 <= size)
  {
    Element e;
    e.start = pos;
    e.group = U16(data + pos);
    e.element = U16(data + pos + 2);
    const bool explicitVR = e.group == 0x0002 || dataSetExplicit;
    if (explicitVR)
    {
      const std::string vr(reinterpret_cast<const char *>(data + pos + 4), 2);
      e.longLength =
        vr == "OB" || vr == "OW" || vr == "SQ" || vr == "UN" || vr == "UT" || vr == "OF" || vr == "UC" || vr == "UR";
      if (e.longLength)
      {
        if (pos + 12 > size)
        {
          break;
        }
        e.header = 12;
        e.length = U16(data + pos + 8) | (static_cast<std::size_t>(U16(data + pos + 10)) << 16);
      }
      else
      {
        e.header = 8;
        e.length = U16(data + pos + 6);
      }
    }
    else
    {
      e.header = 8;
      e.length = U16(data + pos + 4) | (static_cast<std::size_t>(U16(data + pos + 6)) << 16);
    }
    if (e.length == 0xFFFFFFFFu || pos + e.header + e.length > size)
    {
      break;
    }
    list.push_back(e);
    pos += e.header + e.length;
  }
  return list;
}

// Rewrite an element's length field: 32-bit at byte 8 (explicit, long form), 32-bit at byte 4
// (implicit) or 16-bit at byte 6 (explicit, short form).
void
SetLength(std::vector<std::uint8_t> & bytes, const Element & e, std::size_t length)
{
  const std::size_t at = e.header == 12 ? e.start + 8 : (e.longLength ? e.start + 4 : e.start + 6);
  const int         width = e.longLength ? 4 : 2;
  for (int i = 0; i < width; ++i)
  {
    bytes[at + i] = static_cast<std::uint8_t>(length >> (8 * i));
  }
}

// Values that test the header rules (binary US values and text).
std::string
InterestingValue(std::mt19937 & rng, std::size_t oldLength)
{
  static const std::uint16_t         shorts[] = { 0,  1,  2,  3,  7,   8,   12,   15,    16,    17,   24,
                                                  31, 32, 33, 64, 255, 256, 4096, 32767, 32768, 65535 };
  static const char * const          texts[] = { "0",
                                                 "1",
                                                 "-1",
                                                 "0\\0",
                                                 "1\\1",
                                                 "0.5\\0.5",
                                                 "-0.5\\0.5",
                                                 "1e308\\1e308",
                                                 "nan\\nan",
                                                 "inf",
                                                 "1e-320",
                                                 "",
                                                 "1\\0\\0\\0\\1\\0",
                                                 "1\\0\\0\\1\\0\\0",
                                                 "0\\0\\0\\0\\0\\0",
                                                 "2\\0\\0\\0\\2\\0",
                                                 "1\\0\\0",
                                                 "0\\0\\0",
                                                 "1e7\\0\\0",
                                                 "x\\y\\z",
                                                 "MONOCHROME2",
                                                 "RGB",
                                                 "PALETTE COLOR",
                                                 "YBR_FULL",
                                                 "1.2.840.10008.5.1.4.1.1.2",
                                                 "1.2.840.10008.5.1.4.1.1.4",
                                                 "1.2.840.10008.5.1.4.1.1.481.2",
                                                 "1.2.840.10008.5.1.4.1.1.2.1",
                                                 "1.2.840.10008.5.1.4.1.1.7",
                                                 "1.2.840.10008.1.2",
                                                 "1.2.840.10008.1.2.1",
                                                 "1.2.840.10008.1.2.2",
                                                 "1.2.840.10008.1.2.1.99",
                                                 "1.2.840.10008.1.2.4.50",
                                                 "1.2.840.10008.1.2.4.51",
                                                 "1.2.840.10008.1.2.4.57",
                                                 "1.2.840.10008.1.2.4.70",
                                                 "1.2.840.10008.1.2.4.80",
                                                 "1.2.840.10008.1.2.4.81",
                                                 "1.2.840.10008.1.2.4.90",
                                                 "1.2.840.10008.1.2.4.91",
                                                 "1.2.840.10008.1.2.5",
                                                 "2",
                                                 "100000",
                                                 "1e6",
                                                 "-1e6" };
  std::uniform_int_distribution<int> pick(0, 3);
  switch (pick(rng))
  {
    case 0: {
      const std::uint16_t v = shorts[std::uniform_int_distribution<std::size_t>(0, std::size(shorts) - 1)(rng)];
      return std::string{ static_cast<char>(v & 0xFF), static_cast<char>(v >> 8) };
    }
    case 1: {
      std::string t = texts[std::uniform_int_distribution<std::size_t>(0, std::size(texts) - 1)(rng)];
      if (t.size() % 2)
      {
        t += ' ';
      }
      return t;
    }
    case 2: {
      // The old value's length, random bytes.
      std::string r(oldLength < 64 ? oldLength : 64, '\0');
      for (char & c : r)
      {
        c = static_cast<char>(rng());
      }
      return r;
    }
    default: {
      const std::uint32_t v = static_cast<std::uint32_t>(rng());
      return std::string(reinterpret_cast<const char *>(&v), 4);
    }
  }
}

// Tags the phantom slices lack, which GDCM's image reader interprets.
const std::uint32_t InsertedTags[] = { 0x00280006, 0x00280008, 0x00280034, 0x00281101, 0x00281201, 0x00283000,
                                       0x00283010, 0x00282110, 0x00280120, 0x00281050, 0x00281051, 0x60000010,
                                       0x60000011, 0x60000100, 0x60000102, 0x60003000, 0x00180088, 0x00200013,
                                       0x00280009, 0x00281052, 0x00281053, 0x00080008, 0x00880200 };

std::vector<std::uint8_t>
MutateAsDicom(const std::uint8_t * data, std::size_t size, unsigned seed)
{
  std::mt19937               rng(seed);
  std::vector<std::uint8_t>  bytes(data, data + size);
  const std::vector<Element> elements = ListElements(data, size);
  if (elements.empty())
  {
    return bytes;
  }
  const Element & e = elements[std::uniform_int_distribution<std::size_t>(0, elements.size() - 1)(rng)];
  const bool      explicitVR = e.group == 0x0002 || IsExplicit(data, size);
  switch (std::uniform_int_distribution<int>(0, 9)(rng))
  {
    case 0: // remove the element
      bytes.erase(bytes.begin() + e.start, bytes.begin() + e.start + e.header + e.length);
      break;
    case 1: // damage its length field
    {
      static const std::size_t lengths[] = { 0, 1, 2, 3, 4, 6, 13, 0xFFFF, 0xFFFFFFFFu, 0x7FFFFFFF };
      std::size_t length = lengths[std::uniform_int_distribution<std::size_t>(0, std::size(lengths) - 1)(rng)];
      if (!e.longLength && e.header == 8 && explicitVR)
      {
        length &= 0xFFFF;
      }
      SetLength(bytes, e, length);
      break;
    }
    case 2: // damage its VR (explicit) or its tag
    {
      static const char * const vrs[] = { "SQ", "UN", "OB", "OW", "US", "DS", "UI", "XX", "ox" };
      const char *              vr = vrs[std::uniform_int_distribution<std::size_t>(0, std::size(vrs) - 1)(rng)];
      if (explicitVR)
      {
        bytes[e.start + 4] = static_cast<std::uint8_t>(vr[0]);
        bytes[e.start + 5] = static_cast<std::uint8_t>(vr[1]);
      }
      else
      {
        bytes[e.start + 2] = static_cast<std::uint8_t>(rng());
      }
      break;
    }
    case 3: // insert a tag the seed lacks, in tag order, with an interesting value
    {
      const std::uint32_t tag =
        InsertedTags[std::uniform_int_distribution<std::size_t>(0, std::size(InsertedTags) - 1)(rng)];
      const std::uint16_t g = static_cast<std::uint16_t>(tag >> 16), el = static_cast<std::uint16_t>(tag);
      std::string         value = InterestingValue(rng, 2);
      if (value.size() % 2)
      {
        value += '\0';
      }
      std::size_t at = bytes.size();
      for (const Element & x : elements)
      {
        if (x.group > g || (x.group == g && x.element > el))
        {
          at = x.start;
          break;
        }
      }
      std::vector<std::uint8_t> item = { static_cast<std::uint8_t>(g),
                                         static_cast<std::uint8_t>(g >> 8),
                                         static_cast<std::uint8_t>(el),
                                         static_cast<std::uint8_t>(el >> 8) };
      if (explicitVR)
      {
        const char * vr = (g == 0x6000 && el == 0x3000) || el == 0x1201    ? "OW"
                          : (el == 0x0200 || el == 0x3000 || el == 0x3010) ? "SQ"
                                                                           : "US";
        item.insert(item.end(), { static_cast<std::uint8_t>(vr[0]), static_cast<std::uint8_t>(vr[1]) });
        if (vr[0] == 'O' || vr[0] == 'S')
        {
          item.insert(item.end(), { 0, 0 });
          for (int i = 0; i < 4; ++i)
          {
            item.push_back(static_cast<std::uint8_t>(value.size() >> (8 * i)));
          }
        }
        else
        {
          item.insert(item.end(),
                      { static_cast<std::uint8_t>(value.size()), static_cast<std::uint8_t>(value.size() >> 8) });
        }
      }
      else
      {
        for (int i = 0; i < 4; ++i)
        {
          item.push_back(static_cast<std::uint8_t>(value.size() >> (8 * i)));
        }
      }
      item.insert(item.end(), value.begin(), value.end());
      bytes.insert(bytes.begin() + at, item.begin(), item.end());
      break;
    }
    case 4: // cut the file
      bytes.resize(std::uniform_int_distribution<std::size_t>(0, bytes.size())(rng));
      break;
    default: // a new value
    {
      if (e.group == 0x7FE0)
      {
        break; // the pixel data's length matters, not their values: the length mutation covers it
      }
      const std::string         value = InterestingValue(rng, e.length);
      std::vector<std::uint8_t> out(bytes.begin(), bytes.begin() + e.start + e.header);
      out.insert(out.end(), value.begin(), value.end());
      out.insert(out.end(), bytes.begin() + e.start + e.header + e.length, bytes.end());
      if (!e.longLength && e.header == 8 && explicitVR && value.size() > 0xFFFF)
      {
        break;
      }
      SetLength(out, e, value.size());
      bytes.swap(out);
    }
  }
  return bytes;
}
} // namespace

extern "C" int
LLVMFuzzerInitialize(int *, char ***)
{
  // Millions of damaged files: GDCM's and ITK's warnings about each would drown the log.
  gdcm::Trace::WarningOff();
  gdcm::Trace::ErrorOff();
  gdcm::Trace::DebugOff();
  itk::Object::GlobalWarningDisplayOff();
  return 0;
}

extern "C" std::size_t
LLVMFuzzerCustomMutator(std::uint8_t * data, std::size_t size, std::size_t maxSize, unsigned int seed)
{
  if (seed % 8 == 0)
  {
    return LLVMFuzzerMutate(data, size, maxSize); // libFuzzer's byte mutations, now and then
  }
  const std::vector<std::uint8_t> mutated = MutateAsDicom(data, size, seed);
  if (mutated.size() > maxSize)
  {
    return size;
  }
  std::memcpy(data, mutated.data(), mutated.size());
  return mutated.size();
}

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size)
{
  const std::string           path = AsFile(data, size);
  const itk::DicomSliceHeader header = itk::ReadDicomSliceHeader(path);
  if (!header.Usable())
  {
    return 0;
  }
  try
  {
    itk::DicomReadLimits limits;
    limits.availableMemory = std::uint64_t(1) << 30;
    itk::CheckDicomSeries({ header }, header.seriesInstanceUID, limits);
  }
  catch (const itk::DicomInputRefused &)
  {
    return 0;
  }
  // What reaches GDCM: the slice read through ITK's GDCMImageIO, as the reader does.
  using ImageType = itk::Image<float, 3>;
  auto reader = itk::ImageFileReader<ImageType>::New();
  reader->SetImageIO(itk::GDCMImageIO::New());
  reader->SetFileName(path);
  try
  {
    reader->Update();
  }
  catch (const itk::ExceptionObject &)
  {
    // A clean refusal is fine; an assertion or a crash is not.
  }
  return 0;
}
