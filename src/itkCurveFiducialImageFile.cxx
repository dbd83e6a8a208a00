/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialImageFile.h"

#include "cfrFileUtilities.h"

#include "itkCurveFiducialInputKind.h"
#include "itkCurveFiducialPixelTypes.h"
#include "itkDicomSeriesChoiceNeeded.h"
#include "itkDicomSeriesPixels.h"
#include "itkDicomStudyFolder.h"
#include "itkGDCMImageIO.h"
#include "itkImageFileReader.h"
#include "itkImageFileWriter.h"
#include "itkMetaDataObject.h"
#include "itkMetaImageIO.h"
#include "itkNiftiImageIO.h"
#include "itkNrrdImageIO.h"
#include "itkSliceGeometry.h"

#include "gdcmImageHelper.h"
#include "gdcmUIDGenerator.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <functional>
#include <filesystem>
#include <iomanip>
#include <sstream>
#include <unistd.h>

namespace fs = std::filesystem;

namespace itk
{
namespace
{
[[noreturn]] void
Fail(const std::string & message)
{
  throw ExceptionObject(__FILE__, __LINE__, message, "CurveFiducialImageFile");
}

std::string
Trim(std::string s)
{
  const auto notSpace = [](unsigned char c) { return !std::isspace(c) && c != '\0'; };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), notSpace));
  s.erase(std::find_if(s.rbegin(), s.rend(), notSpace).base(), s.end());
  return s;
}

const char * const ReadWarningsKey = "CurveFiducial_ReadWarnings";
const char * const SliceFilesKey = "CurveFiducial_SliceFiles";

template <typename TReader>
void
Observe(TReader * reader, Command * progress)
{
  if (progress)
  {
    reader->AddObserver(ProgressEvent(), progress);
  }
}

bool
EndsWith(const std::string & s, const std::string & tail)
{
  return s.size() >= tail.size() && std::equal(tail.rbegin(), tail.rend(), s.rbegin(), [](char a, char b) {
           return std::tolower(a) == std::tolower(b);
         });
}

// A Series Instance UID given without "#stack" for a file of stacks: its only stack, else the list.
std::string
ChooseStack(const std::vector<DicomSeriesInfo> & series, const std::string & seriesUID, const std::string & path)
{
  std::vector<DicomSeriesInfo> stacks;
  for (const DicomSeriesInfo & s : series)
  {
    if (s.uid.rfind(seriesUID + "#", 0) == 0)
    {
      stacks.push_back(s);
    }
  }
  if (stacks.size() > 1)
  {
    throw DicomSeriesChoiceNeeded(__FILE__,
                                  __LINE__,
                                  "the series " + seriesUID + " in \"" + path + "\" holds " +
                                    std::to_string(stacks.size()) + " stacks, never mixed; choose one as UID#stack:\n" +
                                    DescribeDicomSeries(stacks));
  }
  return stacks.empty() ? std::string() : stacks.front().uid;
}

// The series of a scanned directory to read: the one asked for, or the only one.
std::string
ChooseSeries(const DicomDirectoryScan & scan, const std::string & seriesUID)
{
  const std::vector<DicomSeriesInfo> series = scan.Series();
  const std::string &                path = scan.directory;
  const std::string                  where = fs::is_directory(path) ? "the directory \"" : "the DICOM file \"";
  if (series.empty())
  {
    std::string why;
    for (std::size_t i = 0; i < scan.files.size() && i < 3; ++i)
    {
      why += "\n  " + scan.files[i].FirstFault();
    }
    Fail("the directory \"" + path + "\" holds no DICOM series of images (give a DICOM directory or an image file)" +
         why + (scan.files.size() > 3 ? "\n  ..." : ""));
  }
  if (seriesUID.empty())
  {
    if (series.size() > 1)
    {
      throw DicomSeriesChoiceNeeded(__FILE__,
                                    __LINE__,
                                    where + path + "\" holds " + std::to_string(series.size()) +
                                      " DICOM series; choose one by its Series Instance UID:\n" +
                                      DescribeDicomSeries(series));
    }
    return series.front().uid;
  }
  if (const std::string stack = ChooseStack(series, seriesUID, path); !stack.empty())
  {
    return stack;
  }
  if (std::none_of(series.begin(), series.end(), [&](const DicomSeriesInfo & s) { return s.uid == seriesUID; }))
  {
    Fail(where + path + "\" holds no DICOM series with UID " + seriesUID + "; it holds:\n" +
         DescribeDicomSeries(series));
  }
  return seriesUID;
}

// What the read learned that the image grid cannot say: each slice's plane and file, the warnings.
void
AttachReadNotes(ImageBase<3> * image, const DicomSeriesSlices & series)
{
  std::vector<std::string> warnings, files = series.FileNames();
  for (const DicomFault & w : series.warnings)
  {
    warnings.push_back(w.Message());
  }
  // The grid spaces the slices evenly; only a resampled volume still sees that grid.
  const std::size_t n = series.positions.size();
  if (n >= 2)
  {
    const double step = (series.positions.back() - series.positions.front()) / static_cast<double>(n - 1);
    double       worst = 0;
    for (std::size_t k = 0; k < n; ++k)
    {
      const cfr::Vector3 onGrid = series.slices.front().position + static_cast<double>(k) * step * series.normal;
      worst = std::max(worst, (series.slices[k].position - onGrid).norm());
    }
    if (worst > 0.01)
    {
      std::ostringstream what;
      what << std::fixed << std::setprecision(2) << "the volume's grid spaces the slices evenly (" << step
           << " mm), up to " << worst
           << " mm from their own positions: the registration uses each slice's own plane, a resampled volume does not";
      warnings.push_back(what.str());
    }
  }
  AttachSlicePlanes(image, series.Planes());
  EncapsulateMetaData<std::vector<std::string>>(image->GetMetaDataDictionary(), ReadWarningsKey, warnings);
  EncapsulateMetaData<std::vector<std::string>>(image->GetMetaDataDictionary(), SliceFilesKey, files);
}

// The kept slices, each file parsed once, in the type their values need (itkDicomSeriesPixels.h).
ImageBase<3>::Pointer
ReadDicomSlices(const DicomSeriesSlices & series, const std::string & what, Command * progress)
{
  ImageBase<3>::Pointer image;
  try
  {
    image = ReadDicomSeriesPixels(series, progress);
  }
  catch (const ExceptionObject & e)
  {
    Fail("cannot read " + what + ": " + e.GetDescription());
  }
  AttachReadNotes(image, series);
  return image;
}

// The kept slices handed to `consumer` as they are decoded; null if the series needs float later.
ImageBase<3>::Pointer
StreamDicomSlices(const DicomSeriesSlices & series, const std::string & what, DicomSeriesSliceConsumer & consumer,
                  Command * progress)
{
  ImageBase<3>::Pointer grid;
  try
  {
    grid = StreamDicomSeriesPixels(series, consumer, progress);
  }
  catch (const ExceptionObject & e)
  {
    Fail("cannot read " + what + ": " + e.GetDescription());
  }
  if (grid)
  {
    AttachReadNotes(grid, series);
  }
  return grid;
}

// A DICOM file's header checked: a series of one (its plane from Image Position/Orientation
// Patient, its third spacing GDCM's).
DicomSeriesSlices
CheckDicomFile(const std::string & path, const std::string & seriesUID)
{
  const std::vector<DicomSliceHeader> headers = ReadDicomSliceHeaders({ path });
  const DicomSliceHeader &            header = headers.front();
  if (header.frameNumber > 0)
  {
    const DicomDirectoryScan scan{ path, headers }; // a multi-frame file: its frames, its stacks chosen as series
    return SelectDicomSeries(scan, ChooseSeries(scan, seriesUID));
  }
  if (!header.Usable())
  {
    throw DicomInputRefused(header.FirstFault());
  }
  return CheckDicomSeries({ header }, header.seriesInstanceUID);
}

/** A DICOM input's slices, checked, and how messages name it. */
struct CheckedDicomInput
{
  DicomSeriesSlices series;
  std::string       what;
};

// The one way to a DICOM input's header check: a directory scanned once and its series chosen,
// or a file checked as a series of one.
CheckedDicomInput
CheckDicomInput(const std::string & path, CurveFiducialInputKindEnum kind, const std::string & seriesUID)
{
  if (kind == CurveFiducialInputKindEnum::DicomFile)
  {
    return { CheckDicomFile(path, seriesUID), "the DICOM file \"" + path + "\"" };
  }
  const DicomDirectoryScan scan = ScanDicomDirectory(path); // the one pass over the directory
  const std::string        uid = ChooseSeries(scan, seriesUID);
  return { SelectDicomSeries(scan, uid), "the DICOM series " + uid + " in \"" + path + "\"" };
}

// The path's kind; a missing path refused.
CurveFiducialInputKindEnum
ExistingInputKind(const std::string & path)
{
  const CurveFiducialInputKindEnum kind = CurveFiducialInputKindOf(path);
  if (kind == CurveFiducialInputKindEnum::Missing)
  {
    Fail("image \"" + path + "\" does not exist");
  }
  return kind;
}

// One file through the image IO chosen for it (no other reader is offered the file).
template <typename TPixel>
ImageBase<3>::Pointer
ReadWithImageIO(const std::string & path, ImageIOBase * io, const char * what, Command * progress)
{
  auto reader = ImageFileReader<Image<TPixel, 3>>::New();
  reader->SetFileName(path);
  reader->SetImageIO(io);
  Observe(reader.GetPointer(), progress);
  try
  {
    reader->Update();
  }
  catch (const ExceptionObject & e)
  {
    Fail(std::string("cannot read ") + what + " \"" + path + "\": " + e.GetDescription());
  }
  typename Image<TPixel, 3>::Pointer image = reader->GetOutput();
  image->DisconnectPipeline();
  return image.GetPointer();
}

// The image IO a volume file's extension names; no other reader sees the file.
ImageIOBase::Pointer
VolumeImageIO(const std::string & path)
{
  if (EndsWith(path, ".nrrd") || EndsWith(path, ".nhdr"))
  {
    return NrrdImageIO::New().GetPointer();
  }
  if (EndsWith(path, ".nii") || EndsWith(path, ".nii.gz"))
  {
    return NiftiImageIO::New().GetPointer();
  }
  if (EndsWith(path, ".mha") || EndsWith(path, ".mhd"))
  {
    return MetaImageIO::New().GetPointer();
  }
  Fail("\"" + path + "\" is neither a DICOM file nor a volume file named .nrrd, .nhdr, .nii, .nii.gz, .mha or .mhd");
}

ImageBase<3>::Pointer
ReadVolumeFile(const std::string & path, Command * progress)
{
  ImageIOBase::Pointer io = VolumeImageIO(path);
  try
  {
    io->SetFileName(path);
    io->ReadImageInformation();
  }
  catch (const ExceptionObject & e)
  {
    Fail("cannot read the image \"" + path + "\": " + e.GetDescription());
  }
  // The declared size, before anything is allocated (in double: a header may declare 2^64 voxels).
  double             bytes = sizeof(float);
  std::ostringstream size;
  for (unsigned d = 0; d < io->GetNumberOfDimensions(); ++d)
  {
    bytes *= static_cast<double>(io->GetDimensions(d));
    size << (d ? " × " : "") << io->GetDimensions(d);
  }
  const std::string shortfall = MemoryShortfall(bytes < 9e18 ? static_cast<std::uint64_t>(bytes) : std::uint64_t(9e18));
  if (!shortfall.empty())
  {
    throw DicomInputRefused(path + ": " + size.str() + " voxels as float " + shortfall);
  }
  // In the file's own pixel type when the pipeline is built for it, else as float.
  switch (io->GetComponentType())
  {
    case IOComponentEnum::SHORT:
      return ReadWithImageIO<short>(path, io, "the image", progress);
    case IOComponentEnum::USHORT:
      return ReadWithImageIO<unsigned short>(path, io, "the image", progress);
    default:
      return ReadWithImageIO<float>(path, io, "the image", progress);
  }
}

std::vector<std::string>
Notes(const ImageBase<3> * image, const char * key)
{
  std::vector<std::string> notes;
  ExposeMetaData<std::vector<std::string>>(image->GetMetaDataDictionary(), key, notes);
  return notes;
}
} // namespace

std::vector<DicomSeriesInfo>
ListDicomSeries(const std::string & directory)
{
  return ScanDicomDirectory(directory).Series();
}

std::string
DescribeDicomSeries(const std::vector<DicomSeriesInfo> & series)
{
  std::ostringstream os;
  for (const DicomSeriesInfo & s : series)
  {
    const std::string frames = s.numberOfFrames > 0 ? ", " + std::to_string(s.numberOfFrames) + " frames" : "";
    os << "  " << s.uid << "  (" << (s.modality.empty() ? "?" : s.modality) << ", " << s.numberOfFiles
       << (s.numberOfFiles == 1 ? " file" : " files") << frames
       << (s.description.empty() ? "" : ", \"" + s.description + "\"") << ")\n";
  }
  return os.str();
}

ImageBase<3>::Pointer
ReadCurveFiducialImageInStoredType(const std::string & path, const std::string & seriesUID, Command * progress)
{
  const CurveFiducialInputKindEnum kind = ExistingInputKind(path);
  if (!IsDicomInput(kind))
  {
    return ReadVolumeFile(path, progress);
  }
  const CheckedDicomInput input = CheckDicomInput(path, kind, seriesUID);
  return ReadDicomSlices(input.series, input.what, progress);
}

ImageBase<3>::Pointer
StreamCurveFiducialImageSlices(const std::string & path, const std::string & seriesUID,
                               DicomSeriesSliceConsumer & consumer, Command * progress)
{
  const CurveFiducialInputKindEnum kind = ExistingInputKind(path);
  if (!IsDicomInput(kind))
  {
    return nullptr;
  }
  const CheckedDicomInput input = CheckDicomInput(path, kind, seriesUID);
  return StreamDicomSlices(input.series, input.what, consumer, progress);
}

CurveFiducialImageType::Pointer
ReadCurveFiducialImage(const std::string & path, const std::string & seriesUID, Command * progress)
{
  ImageBase<3>::Pointer stored = ReadCurveFiducialImageInStoredType(path, seriesUID, progress);
  if (auto * image = dynamic_cast<CurveFiducialImageType *>(stored.GetPointer()))
  {
    return image;
  }
  auto image = CurveFiducialImageType::New();
  image->CopyInformation(stored);
  image->SetRegions(stored->GetLargestPossibleRegion());
  image->Allocate();
  image->SetMetaDataDictionary(stored->GetMetaDataDictionary());
  VisitCurveFiducialImage(stored, [&](const auto * typed) {
    std::copy(typed->GetBufferPointer(),
              typed->GetBufferPointer() + typed->GetPixelContainer()->Size(),
              image->GetBufferPointer());
  });
  return image;
}

std::vector<std::string>
ReadWarnings(const ImageBase<3> * image)
{
  return Notes(image, ReadWarningsKey);
}

std::vector<std::string>
SliceFiles(const ImageBase<3> * image)
{
  return Notes(image, SliceFilesKey);
}

void
WriteCurveFiducialImage(const CurveFiducialImageType * image, const std::string & path, bool compress)
{
  auto writer = ImageFileWriter<CurveFiducialImageType>::New();
  writer->SetInput(image);
  writer->SetUseCompression(compress);
  try
  {
    cfr::WriteThroughTemporary(path, [&](const std::string & temporary) {
      writer->SetFileName(temporary);
      writer->Update();
    });
  }
  catch (const ExceptionObject & e)
  {
    Fail("cannot write the image \"" + path + "\": " + e.GetDescription());
  }
  catch (const std::runtime_error & e)
  {
    Fail(e.what());
  }
}

// ---- DICOM series writing, in its steps --------------------------------------------------

namespace
{
using DicomSliceType = Image<short, 3>;

std::string
GenerateUID()
{
  gdcm::UIDGenerator generator;
  return generator.Generate();
}

/** The series-wide identity every slice's file carries. */
struct DicomSeriesIdentity
{
  std::string study, series, frame, date, time;
  double      thickness = 0; // mm
};

// The local date or time of writing, in DICOM's DA or TM form.
std::string
LocalNow(const char * format)
{
  const std::time_t now = std::time(nullptr);
  std::tm           local{};
  localtime_r(&now, &local);
  char text[32];
  std::strftime(text, sizeof text, format, &local);
  return text;
}

DicomSeriesIdentity
SeriesIdentity(const CurveFiducialImageType * image, const DicomWriteOptions & options)
{
  DicomSeriesIdentity id;
  id.thickness = options.sliceThickness > 0 ? options.sliceThickness : image->GetSpacing()[2];
  id.study = options.studyInstanceUID.empty() ? GenerateUID() : options.studyInstanceUID;
  id.series = options.seriesInstanceUID.empty() ? GenerateUID() : options.seriesInstanceUID;
  id.frame = options.frameOfReferenceUID.empty() ? GenerateUID() : options.frameOfReferenceUID;
  // One date and time for the whole series: GDCM would stamp each slice with its own.
  id.date = options.studyDate.empty() ? LocalNow("%Y%m%d") : options.studyDate;
  id.time = options.studyTime.empty() ? LocalNow("%H%M%S") : options.studyTime;
  return id;
}

/** A sibling directory where the files are written before they move into place; removed with
 * its files if the process is interrupted (cfr::TemporaryDirectorySibling). */
fs::path
MakeStagingDirectory(const fs::path & target)
{
  try
  {
    return cfr::TemporaryDirectorySibling(target.string());
  }
  catch (const std::runtime_error & e)
  {
    Fail(std::string("WriteDicomSeries: ") + e.what());
  }
  return {};
}

/** Slice k of the image as int16 at its own origin: CT pixels are HU, stored as HU + 1024. */
DicomSliceType::Pointer
MakeDicomSlice(const CurveFiducialImageType * image, std::size_t k, bool ct)
{
  const auto                 region = image->GetLargestPossibleRegion();
  const std::size_t          nx = region.GetSize()[0], ny = region.GetSize()[1];
  auto                       slice = DicomSliceType::New();
  DicomSliceType::RegionType r;
  DicomSliceType::SizeType   size = { { nx, ny, 1 } };
  r.SetSize(size);
  slice->SetRegions(r);
  slice->SetSpacing(image->GetSpacing());
  slice->SetDirection(image->GetDirection());
  CurveFiducialImageType::IndexType index = region.GetIndex();
  index[2] += IndexValueType(k);
  CurveFiducialImageType::PointType origin;
  image->TransformIndexToPhysicalPoint(index, origin);
  slice->SetOrigin(origin);
  slice->Allocate();
  const float * in = image->GetBufferPointer() + image->ComputeOffset(index);
  short *       out = slice->GetBufferPointer();
  for (std::size_t i = 0; i < nx * ny; ++i)
  {
    // GDCMImageIO takes the pixels as real-world values and stores (value − intercept) / slope.
    const double lowest = ct ? -1024.0 : 0.0;
    out[i] = static_cast<short>(std::lround(std::min(32767.0 + lowest, std::max(lowest, double(in[i])))));
  }
  return slice;
}

std::string
Join(const DicomSliceType::PointType & p)
{
  std::ostringstream os;
  os << std::setprecision(10) << p[0] << "\\" << p[1] << "\\" << p[2];
  return os.str();
}

std::string
Decimal(double value)
{
  std::ostringstream os;
  os << std::setprecision(10) << value;
  return os.str();
}

/** The study, series and equipment tags every slice shares: the Patient, General Study, General
 * Series, Frame of Reference and General Equipment modules with their type 1 and 2 attributes. */
void
PutSeriesTags(const std::function<void(const std::string &, const std::string &)> & put,
              const DicomWriteOptions & options, const DicomSeriesIdentity & id)
{
  put("0008|0060", options.modality);
  put("0008|103e", options.seriesDescription);
  put("0010|0010", options.patientName);
  put("0010|0020", options.patientID);
  put("0010|0030", "");
  put("0010|0040", "");
  put("0020|000d", id.study);
  put("0008|0020", id.date);
  put("0008|0030", id.time);
  put("0008|0021", id.date);
  put("0008|0031", id.time);
  put("0008|0050", "");
  put("0008|0090", "");
  put("0020|0010", "1");
  put("0020|000e", id.series);
  put("0020|0011", std::to_string(options.seriesNumber));
  put("0018|0015", options.bodyPartExamined); // an unpaired part: Laterality is then absent
  put("0018|5100", "HFS"); // the phantom's axes are the patient's as a head-first supine scan has them
  put("0020|0052", id.frame);
  put("0020|1040", "");
  put("0008|0070", "CurveFiducialRegistration");
}

/** The CT or MR Image module's type 1 and 2 acquisition attributes: none of them measured, the
 * image is computed (empty where the standard allows, its "research mode" and "none" otherwise). */
void
PutAcquisitionTags(const std::function<void(const std::string &, const std::string &)> & put, bool ct)
{
  put("0020|0012", "1");
  if (ct)
  {
    put("0008|0008", "ORIGINAL\\PRIMARY\\AXIAL");
    put("0018|0060", "");
    return;
  }
  put("0008|0008", "ORIGINAL\\PRIMARY\\OTHER");
  put("0018|0020", "RM");
  put("0018|0021", "NONE");
  put("0018|0022", "");
  put("0018|0023", "3D");
  put("0018|0080", "");
  put("0018|0081", "");
  put("0018|0091", "");
}

/** The tags of slice k (docs/conventions.md). */
MetaDataDictionary
DicomSliceTags(const DicomSliceType * slice, std::size_t k, const DicomWriteOptions & options,
               const DicomSeriesIdentity & id)
{
  const bool                                                          ct = options.modality == "CT";
  const auto &                                                        direction = slice->GetDirection();
  MetaDataDictionary                                                  dict;
  const std::function<void(const std::string &, const std::string &)> put =
    [&](const std::string & tag, const std::string & value) { EncapsulateMetaData<std::string>(dict, tag, value); };
  put("0008|0016", ct ? "1.2.840.10008.5.1.4.1.1.2" : "1.2.840.10008.5.1.4.1.1.4");
  put("0008|0018", GenerateUID());
  PutSeriesTags(put, options, id);
  PutAcquisitionTags(put, ct);
  put("0008|0023", id.date);
  put("0008|0033", id.time);
  put("0020|0013", std::to_string(k + 1));
  put("0020|0032", Join(slice->GetOrigin()));
  std::ostringstream orientation;
  orientation << std::setprecision(10) << direction[0][0] << "\\" << direction[1][0] << "\\" << direction[2][0] << "\\"
              << direction[0][1] << "\\" << direction[1][1] << "\\" << direction[2][1];
  put("0020|0037", orientation.str());
  put("0018|0050", Decimal(id.thickness));
  put("0018|0088", Decimal(slice->GetSpacing()[2]));
  put("0028|0004", "MONOCHROME2");
  if (ct)
  {
    put("0028|1052", "-1024");
    put("0028|1053", "1");
    put("0028|1054", "HU");
  }
  return dict;
}

std::string
DicomFileName(const DicomWriteOptions & options, std::size_t number)
{
  std::ostringstream name;
  name << options.fileNamePrefix << "_" << options.seriesNumber << "_" << std::setw(4) << std::setfill('0') << number
       << ".dcm";
  return name.str();
}

void
WriteDicomSlice(DicomSliceType * slice, const MetaDataDictionary & tags, const fs::path & path)
{
  slice->SetMetaDataDictionary(tags);
  auto io = GDCMImageIO::New();
  io->KeepOriginalUIDOn();
  io->SetMetaDataDictionary(tags);
  auto writer = ImageFileWriter<DicomSliceType>::New();
  writer->SetImageIO(io);
  writer->SetInput(slice);
  writer->SetFileName(path.string());
  // GDCMImageIO's read turns GDCM's global "force rescale" on, and with it GDCM writes Rescale
  // Intercept/Slope into an MR image, whose IOD has none: off for the write, as it was after.
  const bool forceRescale = gdcm::ImageHelper::GetForceRescaleInterceptSlope();
  gdcm::ImageHelper::SetForceRescaleInterceptSlope(false);
  try
  {
    writer->Update();
  }
  catch (...)
  {
    gdcm::ImageHelper::SetForceRescaleInterceptSlope(forceRescale);
    throw;
  }
  gdcm::ImageHelper::SetForceRescaleInterceptSlope(forceRescale);
}

/** The staged files into `target`: the directory renamed when the target is new or empty,
 * else the files moved in one by one (none if any name is taken). */
void
MoveSeriesIntoPlace(const fs::path & staging, const fs::path & target, const std::vector<std::string> & names)
{
  std::error_code ec;
  const bool      exists = fs::exists(target);
  if (!exists || fs::is_empty(target))
  {
    if (exists)
    {
      fs::remove(target, ec);
    }
    fs::rename(staging, target, ec);
    cfr::ForgetTemporaryDirectory(staging.string());
    if (ec)
    {
      Fail("WriteDicomSeries: cannot move the series into place at \"" + target.string() + "\"");
    }
    return;
  }
  for (const std::string & name : names)
  {
    if (fs::exists(target / name))
    {
      cfr::ForgetTemporaryDirectory(staging.string());
      Fail("WriteDicomSeries: \"" + (target / name).string() +
           "\" exists; choose another fileNamePrefix or seriesNumber, or an empty directory");
    }
  }
  for (const std::string & name : names)
  {
    fs::rename(staging / name, target / name, ec);
  }
  cfr::ForgetTemporaryDirectory(staging.string());
}
} // namespace

void
WriteDicomSeries(const CurveFiducialImageType * image, const std::string & directory, const DicomWriteOptions & options)
{
  if (!image)
  {
    Fail("WriteDicomSeries: no image");
  }
  const bool ct = options.modality == "CT";
  if (!ct && options.modality != "MR")
  {
    Fail("WriteDicomSeries: modality must be \"CT\" or \"MR\", not \"" + options.modality + "\"");
  }
  const DicomSeriesIdentity id = SeriesIdentity(image, options);
  fs::path                  target = fs::path(directory).lexically_normal();
  if (target.filename().empty())
  {
    target = target.parent_path(); // "out/" is "out"
  }
  if (fs::exists(target) && !fs::is_directory(target))
  {
    Fail("WriteDicomSeries: \"" + directory + "\" exists and is not a directory");
  }
  const fs::path           staging = MakeStagingDirectory(target);
  const std::size_t        nz = image->GetLargestPossibleRegion().GetSize()[2];
  std::vector<std::string> names;
  try
  {
    for (std::size_t k = 0; k < nz; ++k)
    {
      DicomSliceType::Pointer slice = MakeDicomSlice(image, k, ct);
      names.push_back(DicomFileName(options, options.reverseFileOrder ? nz - 1 - k : k));
      WriteDicomSlice(slice, DicomSliceTags(slice, k, options, id), staging / names.back());
    }
  }
  catch (const ExceptionObject & e)
  {
    cfr::ForgetTemporaryDirectory(staging.string());
    Fail("WriteDicomSeries: cannot write the series into \"" + directory + "\": " + e.GetDescription());
  }
  MoveSeriesIntoPlace(staging, target, names);
}

} // namespace itk
