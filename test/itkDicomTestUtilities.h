/*=========================================================================
 *  CurveFiducialRegistration — helpers of the tests that damage DICOM files: a small phantom
 *  series, copied, with tags changed or removed through GDCM.
 *=========================================================================*/
#ifndef itkDicomTestUtilities_h
#define itkDicomTestUtilities_h

#include "itkCurveFiducialPhantomGenerator.h"
#include "itkCurveFiducialTestUtilities.h"

#include "gdcmDataSet.h"
#include "gdcmFileExplicitFilter.h"
#include "gdcmReader.h"
#include "gdcmWriter.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace itk
{
namespace testing
{
/** The orientation of PhantomSeries (columns: row, column and slice directions). */
inline cfr::Matrix3
PhantomDirection()
{
  return Eigen::AngleAxisd(0.3, cfr::Vector3(1, 2, 0.5).normalized()).toRotationMatrix();
}

/** A small CT phantom series of the paper's frame, written once per test process (ctest runs
 * tests in parallel processes) and removed at exit: 40 × 36 pixels of 0.9 × 0.8 mm, 8 slices 2.5 mm
 * apart, an oblique orientation. Returns its directory. */
inline std::string
PhantomSeries()
{
  static const std::string dir = [] {
    const std::string d = TempPath("dicom-phantom-" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    auto phantom = CurveFiducialPhantomGenerator::New();
    phantom->SetSize({ 40, 36, 8 });
    phantom->SetSpacing(cfr::Vector3(0.9, 0.8, 2.5));
    phantom->SetDirection(PhantomDirection());
    phantom->SetSupersampling(1);
    WriteDicomSeries(phantom->Generate(), d, {});
    std::atexit([] { std::filesystem::remove_all(TempPath("dicom-phantom-" + std::to_string(::getpid()))); });
    return d;
  }();
  return dir;
}

/** The files of a directory, sorted by name. */
inline std::vector<std::string>
FilesIn(const std::string & dir)
{
  std::vector<std::string> files;
  for (const auto & entry : std::filesystem::directory_iterator(dir))
  {
    files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

/** A fresh copy of a directory (named per test: each test runs in a process of its own). */
inline std::string
CopyOf(const std::string & from, const std::string & name)
{
  const std::string to = TempPath(name);
  std::filesystem::remove_all(to);
  std::filesystem::copy(from, to);
  return to;
}

/** Edit a file's data set with GDCM and write it back. */
inline void
EditDicom(const std::string & path, const std::function<void(gdcm::DataSet &)> & edit)
{
  gdcm::Reader reader;
  reader.SetFileName(path.c_str());
  ASSERT_TRUE(reader.Read()) << path;
  edit(reader.GetFile().GetDataSet());
  gdcm::Writer writer;
  writer.SetFile(reader.GetFile());
  writer.SetFileName(path.c_str());
  ASSERT_TRUE(writer.Write()) << path;
}

/** Rewrite a file in explicit VR little endian (the phantom writes implicit VR). */
inline void
MakeExplicit(const std::string & path)
{
  gdcm::Reader reader;
  reader.SetFileName(path.c_str());
  ASSERT_TRUE(reader.Read()) << path;
  gdcm::FileExplicitFilter filter;
  filter.SetFile(reader.GetFile());
  ASSERT_TRUE(filter.Change()) << path;
  reader.GetFile().GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
  gdcm::Writer writer;
  writer.SetFile(reader.GetFile());
  writer.SetFileName(path.c_str());
  ASSERT_TRUE(writer.Write()) << path;
}

/** A text value (padded to an even length with a space, as DICOM wants). */
inline void
SetText(gdcm::DataSet & ds, std::uint16_t group, std::uint16_t element, std::string value, gdcm::VR vr = gdcm::VR::DS)
{
  if (value.size() % 2)
  {
    value += vr == gdcm::VR::UI ? '\0' : ' ';
  }
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(vr);
  de.SetByteValue(value.data(), static_cast<std::uint32_t>(value.size()));
  ds.Replace(de);
}

/** An unsigned short value. */
inline void
SetUS(gdcm::DataSet & ds, std::uint16_t group, std::uint16_t element, std::uint16_t value)
{
  const char        bytes[2] = { static_cast<char>(value & 0xFF), static_cast<char>(value >> 8) };
  gdcm::DataElement de(gdcm::Tag(group, element));
  de.SetVR(gdcm::VR::US);
  de.SetByteValue(bytes, 2);
  ds.Replace(de);
}

inline void
Remove(gdcm::DataSet & ds, std::uint16_t group, std::uint16_t element)
{
  ds.Remove(gdcm::Tag(group, element));
}

/** The raw bytes of a value ("" when absent). */
inline std::string
ValueOf(const gdcm::DataSet & ds, std::uint16_t group, std::uint16_t element)
{
  const gdcm::Tag tag(group, element);
  if (!ds.FindDataElement(tag) || !ds.GetDataElement(tag).GetByteValue())
  {
    return {};
  }
  const gdcm::ByteValue * bv = ds.GetDataElement(tag).GetByteValue();
  return std::string(bv->GetPointer(), bv->GetLength());
}

/** Replace the pixel data by `bytes`. */
inline void
SetPixelData(gdcm::DataSet & ds, const std::string & bytes)
{
  gdcm::DataElement de(gdcm::Tag(0x7FE0, 0x0010));
  de.SetVR(gdcm::VR::OW);
  de.SetByteValue(bytes.data(), static_cast<std::uint32_t>(bytes.size()));
  ds.Replace(de);
}

inline std::string
ReadBytes(const std::string & path)
{
  std::ifstream      in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void
WriteBytes(const std::string & path, const std::string & bytes)
{
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

} // namespace testing
} // namespace itk

#endif
