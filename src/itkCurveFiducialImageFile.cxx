/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialImageFile.h"

#include "cfrFileUtilities.h"

#include "itkGDCMImageIO.h"
#include "itkGDCMSeriesFileNames.h"
#include "itkImageFileReader.h"
#include "itkImageFileWriter.h"
#include "itkImageSeriesReader.h"
#include "itkMetaDataObject.h"

#include "gdcmUIDGenerator.h"

#include <algorithm>
#include <cmath>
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

bool
IsDicomFile(const std::string & path)
{
  auto io = GDCMImageIO::New();
  return io->CanReadFile(path.c_str());
}

template <typename TReader>
void
Observe(TReader * reader, Command * progress)
{
  if (progress)
  {
    reader->AddObserver(ProgressEvent(), progress);
  }
}

// The series of a directory to read: the one asked for, or the only one.
std::string
ChooseSeries(const std::string & path, const std::string & seriesUID)
{
  const std::vector<DicomSeriesInfo> series = ListDicomSeries(path);
  if (series.empty())
  {
    Fail("the directory \"" + path + "\" holds no DICOM series (give a DICOM directory or an image file)");
  }
  if (seriesUID.empty())
  {
    if (series.size() > 1)
    {
      Fail("the directory \"" + path + "\" holds " + std::to_string(series.size()) +
           " DICOM series; choose one by its Series Instance UID:\n" + DescribeDicomSeries(series));
    }
    return series.front().uid;
  }
  if (std::none_of(series.begin(), series.end(), [&](const DicomSeriesInfo & s) { return s.uid == seriesUID; }))
  {
    Fail("the directory \"" + path + "\" holds no DICOM series with UID " + seriesUID + "; it holds:\n" +
         DescribeDicomSeries(series));
  }
  return seriesUID;
}

CurveFiducialImageType::Pointer
ReadDicomSeries(const std::string & path, const std::string & uid, Command * progress)
{
  auto names = GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(false);
  names->SetDirectory(path);
  const std::vector<std::string> files = names->GetFileNames(uid); // sorted along the normal

  using ReaderType = ImageSeriesReader<CurveFiducialImageType>;
  auto reader = ReaderType::New();
  auto io = GDCMImageIO::New();
  reader->SetImageIO(io);
  reader->SetFileNames(files);
  Observe(reader.GetPointer(), progress);
  try
  {
    reader->Update();
  }
  catch (const ExceptionObject & e)
  {
    Fail("cannot read the DICOM series " + uid + " in \"" + path + "\": " + e.GetDescription());
  }
  CurveFiducialImageType::Pointer image = reader->GetOutput();
  image->SetMetaDataDictionary(io->GetMetaDataDictionary());
  image->DisconnectPipeline();
  return image;
}

CurveFiducialImageType::Pointer
ReadImageFile(const std::string & path, Command * progress)
{
  using ReaderType = ImageFileReader<CurveFiducialImageType>;
  auto reader = ReaderType::New();
  reader->SetFileName(path);
  if (IsDicomFile(path))
  {
    reader->SetImageIO(GDCMImageIO::New()); // one slice: its plane from IPP/IOP
  }
  Observe(reader.GetPointer(), progress);
  try
  {
    reader->Update();
  }
  catch (const ExceptionObject & e)
  {
    Fail("cannot read the image \"" + path + "\" (DICOM, NRRD, NIfTI or MetaImage expected): " + e.GetDescription());
  }
  CurveFiducialImageType::Pointer image = reader->GetOutput();
  image->DisconnectPipeline();
  return image;
}
} // namespace

std::vector<DicomSeriesInfo>
ListDicomSeries(const std::string & directory)
{
  if (!fs::is_directory(directory))
  {
    Fail("\"" + directory + "\" is not a directory");
  }
  auto names = GDCMSeriesFileNames::New();
  names->SetUseSeriesDetails(false); // plain Series Instance UIDs, as users know them
  names->SetDirectory(directory);
  std::vector<DicomSeriesInfo> list;
  for (const std::string & uid : names->GetSeriesUIDs())
  {
    DicomSeriesInfo info;
    info.uid = uid;
    const auto & files = names->GetFileNames(uid);
    info.numberOfFiles = files.size();
    if (!files.empty())
    {
      auto io = GDCMImageIO::New();
      io->SetFileName(files.front());
      try
      {
        io->ReadImageInformation();
        std::string value;
        if (io->GetValueFromTag("0008|103e", value))
        {
          info.description = Trim(value);
        }
        if (io->GetValueFromTag("0008|0060", value))
        {
          info.modality = Trim(value);
        }
      }
      catch (const ExceptionObject &)
      {
        // Listed without description: the read itself will report what is wrong.
      }
    }
    list.push_back(info);
  }
  return list;
}

std::string
DescribeDicomSeries(const std::vector<DicomSeriesInfo> & series)
{
  std::ostringstream os;
  for (const DicomSeriesInfo & s : series)
  {
    os << "  " << s.uid << "  (" << (s.modality.empty() ? "?" : s.modality) << ", " << s.numberOfFiles << " files"
       << (s.description.empty() ? "" : ", \"" + s.description + "\"") << ")\n";
  }
  return os.str();
}

CurveFiducialImageType::Pointer
ReadCurveFiducialImage(const std::string & path, const std::string & seriesUID, Command * progress)
{
  if (!fs::exists(path))
  {
    Fail("image \"" + path + "\" does not exist");
  }
  if (fs::is_directory(path))
  {
    return ReadDicomSeries(path, ChooseSeries(path, seriesUID), progress);
  }
  return ReadImageFile(path, progress);
}

void
WriteCurveFiducialImage(const CurveFiducialImageType * image, const std::string & path, bool compress)
{
  const std::string temporary = cfr::TemporarySibling(path);
  auto              writer = ImageFileWriter<CurveFiducialImageType>::New();
  writer->SetInput(image);
  writer->SetFileName(temporary);
  writer->SetUseCompression(compress);
  try
  {
    writer->Update();
  }
  catch (const ExceptionObject & e)
  {
    std::error_code ec;
    fs::remove(temporary, ec);
    Fail("cannot write the image \"" + path + "\": " + e.GetDescription());
  }
  try
  {
    cfr::CommitTemporary(temporary, path);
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
  std::string study, series, frame;
  double      thickness = 0; // mm
};

DicomSeriesIdentity
SeriesIdentity(const CurveFiducialImageType * image, const DicomWriteOptions & options)
{
  DicomSeriesIdentity id;
  id.thickness = options.sliceThickness > 0 ? options.sliceThickness : image->GetSpacing()[2];
  id.study = options.studyInstanceUID.empty() ? GenerateUID() : options.studyInstanceUID;
  id.series = options.seriesInstanceUID.empty() ? GenerateUID() : options.seriesInstanceUID;
  id.frame = options.frameOfReferenceUID.empty() ? GenerateUID() : options.frameOfReferenceUID;
  return id;
}

/** A sibling directory, emptied, where the files are written before they move into place. */
fs::path
MakeStagingDirectory(const fs::path & target)
{
  const fs::path staging = target.parent_path() / (".tmp-" + std::to_string(::getpid()) + "-" + target.filename().string());
  std::error_code ec;
  fs::remove_all(staging, ec);
  fs::create_directories(staging, ec);
  if (ec)
  {
    Fail("WriteDicomSeries: cannot create \"" + staging.string() + "\": " + ec.message());
  }
  return staging;
}

/** Slice k of the image as int16 at its own origin: CT pixels are HU, stored as HU + 1024. */
DicomSliceType::Pointer
MakeDicomSlice(const CurveFiducialImageType * image, std::size_t k, bool ct)
{
  const auto        region = image->GetLargestPossibleRegion();
  const std::size_t nx = region.GetSize()[0], ny = region.GetSize()[1];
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

/** The tags of slice k (docs/conventions.md). */
MetaDataDictionary
DicomSliceTags(const DicomSliceType * slice, std::size_t k, const DicomWriteOptions & options, const DicomSeriesIdentity & id)
{
  const bool         ct = options.modality == "CT";
  const auto &       direction = slice->GetDirection();
  MetaDataDictionary dict;
  const auto         put = [&](const std::string & tag, const std::string & value) {
    EncapsulateMetaData<std::string>(dict, tag, value);
  };
  put("0008|0016", ct ? "1.2.840.10008.5.1.4.1.1.2" : "1.2.840.10008.5.1.4.1.1.4");
  put("0008|0018", GenerateUID());
  put("0008|0060", options.modality);
  put("0008|0008", "ORIGINAL\\PRIMARY\\AXIAL");
  put("0008|103e", options.seriesDescription);
  put("0010|0010", options.patientName);
  put("0010|0020", options.patientID);
  put("0020|000d", id.study);
  put("0020|000e", id.series);
  put("0020|0052", id.frame);
  put("0020|0011", std::to_string(options.seriesNumber));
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
  writer->Update();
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
    if (ec)
    {
      fs::remove_all(staging, ec);
      Fail("WriteDicomSeries: cannot move the series into place at \"" + target.string() + "\"");
    }
    return;
  }
  for (const std::string & name : names)
  {
    if (fs::exists(target / name))
    {
      fs::remove_all(staging, ec);
      Fail("WriteDicomSeries: \"" + (target / name).string() +
           "\" exists; choose another fileNamePrefix or seriesNumber, or an empty directory");
    }
  }
  for (const std::string & name : names)
  {
    fs::rename(staging / name, target / name, ec);
  }
  fs::remove_all(staging, ec);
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
  const fs::path            target(directory);
  if (fs::exists(target) && !fs::is_directory(target))
  {
    Fail("WriteDicomSeries: \"" + directory + "\" exists and is not a directory");
  }
  const fs::path            staging = MakeStagingDirectory(target);
  const std::size_t         nz = image->GetLargestPossibleRegion().GetSize()[2];
  std::vector<std::string>  names;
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
    std::error_code ec;
    fs::remove_all(staging, ec);
    Fail("WriteDicomSeries: cannot write the series into \"" + directory + "\": " + e.GetDescription());
  }
  MoveSeriesIntoPlace(staging, target, names);
}

} // namespace itk
