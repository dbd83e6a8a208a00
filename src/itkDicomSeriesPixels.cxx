/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomSeriesPixels.h"

#include "itkDicomEnhancedImage.h"

#include "itkFirstTouchMemory.h"
#include "itkMetaDataObject.h"
#include "itkMultiThreaderBase.h"
#include "itkProcessObject.h"
#include "itkVector.h"

#include "gdcmDataSetHelper.h"
#include "gdcmImageHelper.h"
#include "gdcmImageReader.h"
#include "gdcmStringFilter.h"
#include "vnl/vnl_cross.h"
#include "vnl/vnl_vector.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <atomic>
#include <limits>
#include <memory>
#include <mutex>
#include <type_traits>

namespace itk
{
namespace
{
[[noreturn]] void
Fail(const std::string & message)
{
  throw ExceptionObject(__FILE__, __LINE__, message, "DicomSeriesPixels");
}

/** What observers of the read see: a ProcessObject whose progress moves per slice. */
class ReadProgress : public ProcessObject
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(ReadProgress);
  using Self = ReadProgress;
  using Superclass = ProcessObject;
  using Pointer = SmartPointer<Self>;
  itkNewMacro(Self);
  itkTypeMacro(ReadProgress, ProcessObject);

protected:
  ReadProgress() = default;
  ~ReadProgress() override = default;
};

/** One file as GDCM decoded it: the stored values, their rescale, the file's own geometry. */
struct DecodedSlice
{
  std::vector<char> raw; // reused from slice to slice
  gdcm::PixelFormat format;
  double            slope = 1, intercept = 0;
  const double *    origin = nullptr, *spacing = nullptr, *cosines = nullptr; // the reader's
  double            frameGeometry[12] = {}; // a frame's origin, spacing, cosines: its header's
};

// A frame of a multi-frame file: its stored values from the file decoded once, its own rescale and plane.
void
DecodeFrame(const DicomSliceHeader & header, DicomMultiFrameDecoder & frames, gdcm::ImageReader & reader,
            DecodedSlice & slice)
{
  frames.CopyFrame(header, reader, slice.raw, slice.format);
  slice.slope = header.rescaleSlope;
  slice.intercept = header.rescaleIntercept;
  double *     g = slice.frameGeometry;
  const double thickness = header.sliceThickness > 0 ? header.sliceThickness : 1.0;
  const double values[12] = { header.position.x(),        header.position.y(),        header.position.z(),
                              header.columnSpacing,       header.rowSpacing,          thickness,
                              header.rowDirection.x(),    header.rowDirection.y(),    header.rowDirection.z(),
                              header.columnDirection.x(), header.columnDirection.y(), header.columnDirection.z() };
  std::copy(values, values + 12, g);
  slice.origin = g;
  slice.spacing = g + 3;
  slice.cosines = g + 6;
}

void
Decode(const DicomSliceHeader & header, std::size_t pixels, gdcm::ImageReader & reader, DecodedSlice & slice,
       DicomMultiFrameDecoder & frames)
{
  if (header.frameNumber > 0)
  {
    return DecodeFrame(header, frames, reader, slice);
  }
  reader.SetFileName(header.file.c_str());
  bool read = false;
  try
  {
    read = reader.Read();
  }
  catch (const std::exception &)
  {
    read = false;
  }
  if (!read)
  {
    Fail(header.file + ": GDCM cannot read its pixel data");
  }
  const gdcm::Image & image = reader.GetImage();
  slice.format = image.GetPixelFormat();
  if (slice.format.GetSamplesPerPixel() != 1 || image.GetBufferLength() != pixels * slice.format.GetPixelSize())
  {
    Fail(header.file + ": its pixel data decode to " + std::to_string(image.GetBufferLength()) + " bytes, not the " +
         std::to_string(pixels) + " pixels of the series' first slice");
  }
  slice.raw.resize(image.GetBufferLength());
  if (!image.GetBuffer(slice.raw.data()))
  {
    Fail(header.file + ": GDCM cannot decode its pixel data");
  }
  slice.slope = image.GetSlope();
  slice.intercept = image.GetIntercept();
  slice.origin = image.GetOrigin();
  slice.spacing = image.GetSpacing();
  slice.cosines = image.GetDirectionCosines();
}

bool
IsInteger(double v)
{
  return v == std::trunc(v);
}

/** The stored values rescaled into `out`; false if a value is not exact in TOut (then `out`
 * holds garbage and the raw values are untouched). */
template <typename TOut, typename TRaw>
bool
Rescale(const TRaw * raw, std::size_t n, double slope, double intercept, TOut * out)
{
  if constexpr (std::is_floating_point<TOut>::value)
  {
    // As GDCMImageIO: the rescale in double, then the cast ImageSeriesReader<float> makes.
    for (std::size_t i = 0; i < n; ++i)
    {
      out[i] = static_cast<TOut>(slope * static_cast<double>(raw[i]) + intercept);
    }
    return true;
  }
  else
  {
    if (!IsInteger(slope) || !IsInteger(intercept))
    {
      return false;
    }
    if (n == 0)
    {
      return true;
    }
    // The rescale is monotone: the stored extremes bound every value. Found in the stored
    // type and checked once, so the loop below is a plain (vectorised) multiply-add.
    TRaw rawLow = raw[0], rawHigh = raw[0];
    for (std::size_t i = 1; i < n; ++i)
    {
      rawLow = raw[i] < rawLow ? raw[i] : rawLow;
      rawHigh = raw[i] > rawHigh ? raw[i] : rawHigh;
    }
    const auto         s = static_cast<std::int64_t>(slope), b = static_cast<std::int64_t>(intercept);
    const std::int64_t a = s * static_cast<std::int64_t>(rawLow) + b, c = s * static_cast<std::int64_t>(rawHigh) + b;
    if (std::min(a, c) < std::numeric_limits<TOut>::min() || std::max(a, c) > std::numeric_limits<TOut>::max())
    {
      return false;
    }
    // Every value fits TOut (16 bits), so slope × stored = value − intercept fits int32 when
    // |intercept| < 2³⁰: then the multiply-add in int32 is exact.
    constexpr std::int64_t bound = std::int64_t(1) << 30;
    if (sizeof(TRaw) <= 2 && b > -bound && b < bound && s > -bound && s < bound)
    {
      const auto s32 = static_cast<std::int32_t>(s), b32 = static_cast<std::int32_t>(b);
      for (std::size_t i = 0; i < n; ++i)
      {
        out[i] = static_cast<TOut>(s32 * static_cast<std::int32_t>(raw[i]) + b32);
      }
      return true;
    }
    for (std::size_t i = 0; i < n; ++i)
    {
      out[i] = static_cast<TOut>(s * static_cast<std::int64_t>(raw[i]) + b);
    }
    return true;
  }
}

template <typename TOut>
bool
RescaleSlice(const DecodedSlice & s, std::size_t n, TOut * out)
{
  const char * raw = s.raw.data();
  switch (s.format.GetScalarType())
  {
    case gdcm::PixelFormat::INT8:
      return Rescale(reinterpret_cast<const std::int8_t *>(raw), n, s.slope, s.intercept, out);
    case gdcm::PixelFormat::UINT8:
      return Rescale(reinterpret_cast<const std::uint8_t *>(raw), n, s.slope, s.intercept, out);
    case gdcm::PixelFormat::INT16:
      return Rescale(reinterpret_cast<const std::int16_t *>(raw), n, s.slope, s.intercept, out);
    case gdcm::PixelFormat::UINT16:
      return Rescale(reinterpret_cast<const std::uint16_t *>(raw), n, s.slope, s.intercept, out);
    case gdcm::PixelFormat::INT32:
      return Rescale(reinterpret_cast<const std::int32_t *>(raw), n, s.slope, s.intercept, out);
    case gdcm::PixelFormat::UINT32:
      return Rescale(reinterpret_cast<const std::uint32_t *>(raw), n, s.slope, s.intercept, out);
    default:
      Fail(std::string("unsupported stored pixel type ") + s.format.GetScalarTypeAsString());
  }
}

enum class Kind
{
  Short,
  UnsignedShort,
  Float
};

/** The volume's type, from the first slice: the 16-bit type that holds the rescaled range of
 * its format (Bits Stored), as GDCM's Rescaler judges it; when neither does (GDCM would take 32
 * bits), the one of the same sign, kept while the values fit. */
Kind
ChooseKind(const DecodedSlice & first)
{
  const gdcm::PixelFormat & f = first.format;
  if (f.GetBitsAllocated() > 16 || !IsInteger(first.slope) || !IsInteger(first.intercept))
  {
    return Kind::Float;
  }
  const double a = first.slope * static_cast<double>(f.GetMin()) + first.intercept;
  const double b = first.slope * static_cast<double>(f.GetMax()) + first.intercept;
  const double lo = std::min(a, b), hi = std::max(a, b);
  if (lo >= std::numeric_limits<short>::min() && hi <= std::numeric_limits<short>::max())
  {
    return Kind::Short;
  }
  return lo < 0 ? Kind::Short : Kind::UnsignedShort;
}

template <typename TPixel>
typename Image<TPixel, 3>::Pointer
Allocate(const ImageRegion<3> & region)
{
  auto image = Image<TPixel, 3>::New();
  image->SetRegions(region);
  AllocateForFirstTouch(image.GetPointer()); // every pixel is written by a slice: no zero fill, 2 MiB pages
  return image;
}

/** The volume being filled, slice by slice, in its type; widened to float when a slice needs it. */
class VolumeFill
{
public:
  VolumeFill(Kind kind, const ImageRegion<3> & region)
    : m_Kind(kind)
    , m_SlicePixels(region.GetSize(0) * region.GetSize(1))
  {
    switch (kind)
    {
      case Kind::Short:
        m_Short = Allocate<short>(region);
        break;
      case Kind::UnsignedShort:
        m_UnsignedShort = Allocate<unsigned short>(region);
        break;
      case Kind::Float:
        m_Float = Allocate<float>(region);
        break;
    }
  }

  void
  Put(std::size_t k, const DecodedSlice & slice)
  {
    const bool exact = m_Kind == Kind::Short
                         ? RescaleSlice(slice, m_SlicePixels, this->SliceOf(m_Short.GetPointer(), k))
                       : m_Kind == Kind::UnsignedShort
                         ? RescaleSlice(slice, m_SlicePixels, this->SliceOf(m_UnsignedShort.GetPointer(), k))
                         : RescaleSlice(slice, m_SlicePixels, this->SliceOf(m_Float.GetPointer(), k));
    if (!exact)
    {
      this->Widen(k);
      RescaleSlice(slice, m_SlicePixels, this->SliceOf(m_Float.GetPointer(), k));
    }
  }

  ImageBase<3>::Pointer
  Result() const
  {
    return m_Float   ? ImageBase<3>::Pointer(m_Float.GetPointer())
           : m_Short ? ImageBase<3>::Pointer(m_Short.GetPointer())
                     : ImageBase<3>::Pointer(m_UnsignedShort.GetPointer());
  }

private:
  template <typename TPixel>
  TPixel *
  SliceOf(Image<TPixel, 3> * image, std::size_t k) const
  {
    return image->GetBufferPointer() + k * m_SlicePixels;
  }

  // The slices before k, exact in float, into a float volume (the integer one is released).
  void
  Widen(std::size_t k)
  {
    const ImageRegion<3> region = this->Result()->GetLargestPossibleRegion();
    m_Float = Allocate<float>(region);
    const std::size_t n = k * m_SlicePixels;
    if (m_Short)
    {
      std::copy(m_Short->GetBufferPointer(), m_Short->GetBufferPointer() + n, m_Float->GetBufferPointer());
    }
    if (m_UnsignedShort)
    {
      std::copy(
        m_UnsignedShort->GetBufferPointer(), m_UnsignedShort->GetBufferPointer() + n, m_Float->GetBufferPointer());
    }
    m_Short = nullptr;
    m_UnsignedShort = nullptr;
    m_Kind = Kind::Float;
  }

  Kind                              m_Kind;
  std::size_t                       m_SlicePixels;
  Image<short, 3>::Pointer          m_Short;
  Image<unsigned short, 3>::Pointer m_UnsignedShort;
  Image<float, 3>::Pointer          m_Float;
};

/** The first file's public text fields, keyed as GDCMImageIO keys them ("0018|0050"). */
void
CopyTextFields(const gdcm::File & file, MetaDataDictionary & dictionary)
{
  const gdcm::DataSet & dataSet = file.GetDataSet();
  gdcm::StringFilter    strings;
  strings.SetFile(file);
  for (auto it = dataSet.Begin(); it != dataSet.End(); ++it)
  {
    const gdcm::DataElement & element = *it;
    const gdcm::Tag &         tag = element.GetTag();
    const gdcm::VR            vr = gdcm::DataSetHelper::ComputeVR(file, dataSet, tag);
    if (tag.IsPublic() && !(vr & (gdcm::VR::OB | gdcm::VR::OF | gdcm::VR::OW | gdcm::VR::SQ | gdcm::VR::UN)))
    {
      EncapsulateMetaData<std::string>(dictionary, tag.PrintAsPipeSeparatedString(), strings.ToString(tag));
    }
  }
}

/** The grid GDCMImageIO gives a file: its direction cosines orthonormalised, slice axis last. */
ImageBase<3>::DirectionType
FileDirection(const double * cosines)
{
  vnl_vector<double> row(cosines, 3), column(cosines + 3, 3);
  vnl_vector<double> normal = vnl_cross_3d(row, column);
  normal.normalize();
  row = vnl_cross_3d(column, normal).normalize();
  column = vnl_cross_3d(normal, row);
  ImageBase<3>::DirectionType direction;
  for (unsigned i = 0; i < 3; ++i)
  {
    direction[i][0] = row[i];
    direction[i][1] = column[i];
    direction[i][2] = normal[i];
  }
  return direction;
}
/** ImageSeriesReader's slice spacing: the first-to-last distance over n − 1. */
double
SeriesSliceSpacing(const ImageBase<3>::PointType & origin, const ImageBase<3>::PointType & lastOrigin, std::size_t n,
                   double single)
{
  if (n < 2)
  {
    return single;
  }
  const Vector<double, 3> span = lastOrigin - origin;
  const double            length = span.GetNorm();
  return Math::AlmostEquals(length, 0.0) ? 1.0 : length / static_cast<double>(n - 1);
}

ImageBase<3>::PointType
OriginOf(const DecodedSlice & slice)
{
  ImageBase<3>::PointType p;
  for (unsigned d = 0; d < 3; ++d)
  {
    p[d] = slice.origin[d];
  }
  return p;
}

/** What one thread of StreamDicomSeriesPixels reuses from slice to slice. */
struct StreamBuffers
{
  DecodedSlice                slice;
  std::vector<short>          shorts;
  std::vector<unsigned short> unsignedShorts;
  std::vector<float>          floats;
};

template <typename TPixel>
bool
ConsumeAs(const DecodedSlice & slice, std::size_t n, std::vector<TPixel> & buffer, IndexValueType k,
          DicomSeriesSliceConsumer & consumer)
{
  buffer.resize(n); // once per thread: later slices reuse it
  if (!RescaleSlice(slice, n, buffer.data()))
  {
    return false;
  }
  consumer.Slice(k, buffer.data());
  return true;
}

template <typename TPixel>
ImageBase<3>::Pointer
MakeGrid(const ImageRegion<3> & region)
{
  auto grid = Image<TPixel, 3>::New();
  grid->SetRegions(region); // no buffer: the pixels go to the consumer slice by slice
  return grid.GetPointer();
}
// What both reads start from: the series' region (one slice per file), a slice's pixel count
// and the progress meter; GDCM told to rescale as GDCMImageIO has it.
struct SeriesRead
{
  ImageRegion<3>        region;
  std::size_t           pixels = 0;
  ReadProgress::Pointer meter;
};

SeriesRead
StartSeriesRead(const DicomSeriesSlices & series, Command * progress)
{
  if (series.slices.empty())
  {
    Fail("the DICOM series " + series.uid + " has no slice to read");
  }
  SeriesRead start;
  start.region.SetSize({ { series.slices.front().columns, series.slices.front().rows, series.slices.size() } });
  start.pixels = start.region.GetSize(0) * start.region.GetSize(1);
  start.meter = ReadProgress::New();
  if (progress)
  {
    start.meter->AddObserver(ProgressEvent(), progress);
  }
  gdcm::ImageHelper::SetForceRescaleInterceptSlope(true); // as GDCMImageIO sets it: MR and PET rescaled too
  return start;
}

/** The grid of a stream, from its first and last files, and their decoded slices. */
struct StreamStart
{
  ImageBase<3>::Pointer          grid;
  Kind                           kind = Kind::Float;
  std::unique_ptr<StreamBuffers> first, last;
};

// The first and last files give the type, the dictionary and the grid, as ReadDicomSeriesPixels.
StreamStart
DecodeSeriesEnds(const DicomSeriesSlices & series, std::size_t pixels, const ImageRegion<3> & region,
                 DicomMultiFrameDecoder & frames)
{
  const std::size_t           n = series.slices.size();
  StreamStart                 start;
  auto &                      first = start.first = std::make_unique<StreamBuffers>();
  auto &                      last = start.last = std::make_unique<StreamBuffers>();
  MetaDataDictionary          dictionary;
  ImageBase<3>::PointType     origin, lastOrigin;
  ImageBase<3>::SpacingType   spacing;
  ImageBase<3>::DirectionType direction;
  {
    gdcm::ImageReader reader;
    Decode(series.slices.front(), pixels, reader, first->slice, frames);
    CopyTextFields(reader.GetFile(), dictionary);
    origin = lastOrigin = OriginOf(first->slice);
    for (unsigned d = 0; d < 3; ++d)
    {
      spacing[d] = first->slice.spacing[d];
    }
    direction = FileDirection(first->slice.cosines);
    first->slice.origin = first->slice.spacing = first->slice.cosines = nullptr; // the reader's
  }
  if (n > 1)
  {
    gdcm::ImageReader reader;
    Decode(series.slices.back(), pixels, reader, last->slice, frames);
    lastOrigin = OriginOf(last->slice);
    last->slice.origin = last->slice.spacing = last->slice.cosines = nullptr;
  }
  spacing[2] = SeriesSliceSpacing(origin, lastOrigin, n, spacing[2]);
  start.kind = ChooseKind(first->slice);
  start.grid = start.kind == Kind::Short           ? MakeGrid<short>(region)
               : start.kind == Kind::UnsignedShort ? MakeGrid<unsigned short>(region)
                                                   : MakeGrid<float>(region);
  start.grid->SetOrigin(origin);
  start.grid->SetSpacing(spacing);
  start.grid->SetDirection(direction);
  start.grid->SetMetaDataDictionary(dictionary);
  return start;
}

// Slice k rescaled into the thread's buffer of the grid's type and consumed; false if it leaves the type.
bool
ConsumeInKind(Kind kind, IndexValueType k, StreamBuffers & b, std::size_t pixels, DicomSeriesSliceConsumer & consumer)
{
  return kind == Kind::Short           ? ConsumeAs(b.slice, pixels, b.shorts, k, consumer)
         : kind == Kind::UnsignedShort ? ConsumeAs(b.slice, pixels, b.unsignedShorts, k, consumer)
                                       : ConsumeAs(b.slice, pixels, b.floats, k, consumer);
}

/** The buffers the threads of a stream share out, and what ends it early. */
class StreamWorkers
{
public:
  StreamWorkers(const DicomSeriesSlices & series, std::size_t pixels, Kind kind, DicomSeriesSliceConsumer & consumer,
                DicomMultiFrameDecoder & frames)
    : m_Series(series)
    , m_Frames(frames)
    , m_Pixels(pixels)
    , m_Kind(kind)
    , m_Consumer(consumer)
  {}

  void
  Give(std::unique_ptr<StreamBuffers> buffers)
  {
    std::lock_guard<std::mutex> lock(m_Mutex);
    m_Free.push_back(std::move(buffers));
  }

  // File k decoded into buffers the thread takes from those free (already touched: fresh pages
  // cost a fault each) and consumed; nothing once the stream has widened or failed.
  void
  Slice(SizeValueType k)
  {
    std::unique_ptr<StreamBuffers> b = this->Take();
    if (!b)
    {
      return;
    }
    try
    {
      gdcm::ImageReader reader; // one parse of the file: header and pixel data
      Decode(m_Series.slices[k], m_Pixels, reader, b->slice, m_Frames);
      b->slice.origin = b->slice.spacing = b->slice.cosines = nullptr; // the reader's
      if (!ConsumeInKind(m_Kind, IndexValueType(k), *b, m_Pixels, m_Consumer))
      {
        m_Widened = true;
      }
    }
    catch (const ExceptionObject & e)
    {
      this->Failed(e.GetDescription());
    }
    catch (const std::exception & e)
    {
      this->Failed(e.what());
    }
    this->Give(std::move(b));
  }

  bool
  Widened() const
  {
    return m_Widened;
  }
  const std::string &
  Failure() const
  {
    return m_Failure;
  }

private:
  // Null once the stream has ended early.
  std::unique_ptr<StreamBuffers>
  Take()
  {
    std::lock_guard<std::mutex> lock(m_Mutex);
    if (m_Widened || !m_Failure.empty())
    {
      return nullptr;
    }
    if (m_Free.empty())
    {
      return std::make_unique<StreamBuffers>();
    }
    std::unique_ptr<StreamBuffers> b = std::move(m_Free.back());
    m_Free.pop_back();
    return b;
  }

  void
  Failed(const std::string & what)
  {
    std::lock_guard<std::mutex> lock(m_Mutex);
    m_Failure = what;
  }

  const DicomSeriesSlices &                   m_Series;
  DicomMultiFrameDecoder &                    m_Frames;
  std::size_t                                 m_Pixels;
  Kind                                        m_Kind;
  DicomSeriesSliceConsumer &                  m_Consumer;
  std::mutex                                  m_Mutex;
  std::vector<std::unique_ptr<StreamBuffers>> m_Free;
  std::atomic<bool>                           m_Widened{ false };
  std::string                                 m_Failure;
};

} // namespace

ImageBase<3>::Pointer
StreamDicomSeriesPixels(const DicomSeriesSlices & series, DicomSeriesSliceConsumer & consumer, Command * progress)
{
  const SeriesRead       read = StartSeriesRead(series, progress);
  const std::size_t      n = series.slices.size(), pixels = read.pixels;
  ReadProgress * const   meter = read.meter.GetPointer();
  DicomMultiFrameDecoder frames(series.slices);
  StreamStart            start = DecodeSeriesEnds(series, pixels, read.region, frames);
  consumer.Begin(start.grid);
  if (!ConsumeInKind(start.kind, 0, *start.first, pixels, consumer) ||
      (n > 1 && !ConsumeInKind(start.kind, IndexValueType(n - 1), *start.last, pixels, consumer)))
  {
    return nullptr;
  }
  // The files between, in parallel; each thread decodes into buffers it keeps, the first ones
  // those of the first and last files.
  StreamWorkers workers(series, pixels, start.kind, consumer, frames);
  workers.Give(std::move(start.first));
  workers.Give(std::move(start.last));
  if (n > 2)
  {
    MultiThreaderBase::New()->ParallelizeArray(
      1, n - 1, [&](SizeValueType k) { workers.Slice(k); }, meter);
  }
  if (!workers.Failure().empty())
  {
    Fail(workers.Failure());
  }
  meter->UpdateProgress(1.0f);
  return workers.Widened() ? nullptr : start.grid;
}

ImageBase<3>::Pointer
ReadDicomSeriesPixels(const DicomSeriesSlices & series, Command * progress)
{
  const SeriesRead            start = StartSeriesRead(series, progress);
  const std::size_t           n = series.slices.size(), pixels = start.pixels;
  const ImageRegion<3> &      region = start.region;
  ReadProgress * const        meter = start.meter.GetPointer();
  DecodedSlice                slice;
  std::unique_ptr<VolumeFill> volume;
  DicomMultiFrameDecoder      frames(series.slices);
  MetaDataDictionary          dictionary;
  ImageBase<3>::PointType     origin, lastOrigin;
  ImageBase<3>::SpacingType   spacing;
  ImageBase<3>::DirectionType direction;
  for (std::size_t k = 0; k < n; ++k)
  {
    gdcm::ImageReader reader; // one parse of the file: header and pixel data
    Decode(series.slices[k], pixels, reader, slice, frames);
    if (k == 0)
    {
      volume = std::make_unique<VolumeFill>(ChooseKind(slice), region);
      CopyTextFields(reader.GetFile(), dictionary);
      for (unsigned d = 0; d < 3; ++d)
      {
        origin[d] = slice.origin[d];
        spacing[d] = slice.spacing[d];
      }
      direction = FileDirection(slice.cosines);
    }
    for (unsigned d = 0; d < 3; ++d)
    {
      lastOrigin[d] = slice.origin[d];
    }
    volume->Put(k, slice);
    meter->UpdateProgress(static_cast<float>(k + 1) / static_cast<float>(n));
  }
  spacing[2] = SeriesSliceSpacing(origin, lastOrigin, n, spacing[2]);
  ImageBase<3>::Pointer image = volume->Result();
  image->SetOrigin(origin);
  image->SetSpacing(spacing);
  image->SetDirection(direction);
  image->SetMetaDataDictionary(dictionary);
  return image;
}

} // namespace itk
