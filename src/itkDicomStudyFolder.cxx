/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomStudyFolder.h"

#include "itkDicomFileStructure.h"
#include "itkDicomSeriesScan.h"

#include "gdcmReader.h"
#include "gdcmSequenceOfItems.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace itk
{
namespace
{
namespace fs = std::filesystem;

constexpr std::uint64_t LargestDicomDir = 64 * 1024 * 1024;
const char * const      MediaStorageDirectory = "1.2.840.10008.1.3.10";

[[noreturn]] void
Refuse(const std::string & message)
{
  throw DicomInputRefused(message);
}

std::string
Trim(std::string s)
{
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0'))
  {
    s.pop_back();
  }
  return s.substr(std::min(s.find_first_not_of(' '), s.size()));
}

std::uint16_t
Little16(const unsigned char * p)
{
  return static_cast<std::uint16_t>(p[0] | p[1] << 8);
}

// Every file of `dir` and its subfolders, each folder once (by its canonical path).
void
Walk(const fs::path & dir, unsigned depth, std::set<std::string> & visited, std::vector<std::string> & files)
{
  std::error_code ec;
  const fs::path  real = fs::canonical(dir, ec);
  if (ec || !visited.insert(real.string()).second)
  {
    return; // a folder reached again through a link: searched once
  }
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
  {
    std::error_code e;
    if (it->is_directory(e))
    {
      if (depth < DicomStudyFolderDepth)
      {
        Walk(it->path(), depth + 1, visited, files);
      }
    }
    else if (it->is_regular_file(e) || it->is_symlink(e)) // a dangling link is kept (reported unreadable)
    {
      files.push_back(it->path().string());
    }
  }
  if (ec && depth == 0)
  {
    Refuse("cannot list the directory \"" + dir.string() + "\": " + ec.message());
  }
}

// Each file once, however many links lead to it (the first by path kept).
std::vector<std::string>
Distinct(std::vector<std::string> files)
{
  std::sort(files.begin(), files.end());
  std::set<std::string>    seen;
  std::vector<std::string> kept;
  for (const std::string & f : files)
  {
    std::error_code ec;
    const fs::path  real = fs::canonical(f, ec);
    if (ec || seen.insert(real.string()).second)
    {
      kept.push_back(f);
    }
  }
  return kept;
}

// A DICOMDIR's bytes, walked before GDCM sees them.
std::string
ReadWalkedDicomDir(const std::string & dicomdir)
{
  std::error_code     ec;
  const std::uint64_t size = fs::file_size(dicomdir, ec);
  if (ec || size == 0 || size > LargestDicomDir)
  {
    Refuse(dicomdir + ": " +
           (ec ? "cannot be read: " + ec.message() : "a DICOMDIR of " + std::to_string(size) + " bytes") +
           "; give the folder of the series as --input instead");
  }
  std::string   bytes(size, '\0');
  std::ifstream in(dicomdir, std::ios::binary);
  if (!in.read(&bytes[0], static_cast<std::streamsize>(size)))
  {
    Refuse(dicomdir + ": cannot be read to its end; give the folder of the series as --input instead");
  }
  const DicomFileStructure structure = WalkDicomFile(reinterpret_cast<const unsigned char *>(bytes.data()), size, size);
  if (!structure.WellFormed() || structure.needMore)
  {
    Refuse(dicomdir + ": not a well-formed DICOMDIR: " + structure.fault +
           "; give the folder of the series as --input instead");
  }
  return bytes;
}

// A Referenced File ID's components as a path under `folder`; empty when it would leave it.
fs::path
ReferencedFile(const fs::path & folder, const std::string & id)
{
  fs::path           path = folder;
  std::istringstream parts(id);
  bool               any = false;
  for (std::string part; std::getline(parts, part, '\\');)
  {
    part = Trim(part);
    if (part.empty() || part == "." || part == ".." || part.find('/') != std::string::npos)
    {
      return {};
    }
    path /= part;
    any = true;
  }
  return any ? path : fs::path();
}
} // namespace

bool
IsDicomDirFile(const std::string & path)
{
  std::ifstream in(path, std::ios::binary);
  unsigned char head[4096] = {};
  in.read(reinterpret_cast<char *>(head), sizeof head);
  const std::size_t n = static_cast<std::size_t>(in.gcount());
  if (n < 132 || std::string(reinterpret_cast<char *>(head) + 128, 4) != "DICM")
  {
    return false;
  }
  // The file meta group, explicit VR little endian: its (0002,0002) only.
  for (std::size_t at = 132; at + 8 <= n && Little16(head + at) == 0x0002;)
  {
    const std::uint16_t element = Little16(head + at + 2);
    const std::string   vr(reinterpret_cast<char *>(head) + at + 4, 2);
    const bool          longForm = vr == "OB" || vr == "OW" || vr == "UN" || vr == "SQ" || vr == "UT";
    const std::size_t   header = longForm ? 12 : 8;
    if (at + header > n)
    {
      return false;
    }
    const std::uint64_t length =
      longForm ? std::uint64_t(Little16(head + at + 8)) | std::uint64_t(Little16(head + at + 10)) << 16
               : Little16(head + at + 6);
    if (at + header + length > n)
    {
      return false;
    }
    if (element == 0x0002)
    {
      return Trim(std::string(reinterpret_cast<char *>(head) + at + header, length)) == MediaStorageDirectory;
    }
    at += header + length;
  }
  return false;
}

std::vector<std::string>
ReadDicomDirFiles(const std::string & dicomdir)
{
  const std::string  bytes = ReadWalkedDicomDir(dicomdir);
  std::istringstream stream(bytes);
  gdcm::Reader       reader;
  reader.SetStream(stream);
  bool read = false;
  try
  {
    read = reader.Read();
  }
  catch (const std::exception &)
  {
    read = false;
  }
  const gdcm::DataSet & ds = reader.GetFile().GetDataSet();
  const gdcm::Tag       records(0x0004, 0x1220);
  if (!read || !ds.FindDataElement(records))
  {
    Refuse(dicomdir + ": GDCM cannot read its Directory Record Sequence (0004,1220); give the folder of the series "
                      "as --input instead");
  }
  const auto               items = ds.GetDataElement(records).GetValueAsSQ();
  const fs::path           folder = fs::path(dicomdir).parent_path();
  std::vector<std::string> files;
  for (std::size_t i = 1; items && i <= items->GetNumberOfItems(); ++i)
  {
    const gdcm::DataSet &   record = items->GetItem(i).GetNestedDataSet();
    const gdcm::Tag         fileID(0x0004, 0x1500);
    const gdcm::ByteValue * bv =
      record.FindDataElement(fileID) ? record.GetDataElement(fileID).GetByteValue() : nullptr;
    const fs::path file =
      bv && bv->GetPointer() ? ReferencedFile(folder, std::string(bv->GetPointer(), bv->GetLength())) : fs::path();
    if (!file.empty() && std::find(files.begin(), files.end(), file.string()) == files.end())
    {
      files.push_back(file.string());
    }
  }
  if (files.empty())
  {
    Refuse(dicomdir + ": its directory records reference no file; give the folder of the series as --input instead");
  }
  return files;
}

std::vector<std::string>
ListDicomInputFiles(const std::string & path)
{
  std::error_code ec;
  if (!fs::is_directory(path, ec))
  {
    if (!fs::is_regular_file(path, ec))
    {
      Refuse("\"" + path + "\" is not a directory");
    }
    return IsDicomDirFile(path) ? Distinct(ReadDicomDirFiles(path)) : std::vector<std::string>{ path };
  }
  const fs::path dicomdir = fs::path(path) / "DICOMDIR";
  if (fs::is_regular_file(dicomdir, ec) && IsDicomDirFile(dicomdir.string()))
  {
    try
    {
      return Distinct(ReadDicomDirFiles(dicomdir.string()));
    }
    catch (const DicomInputRefused &)
    {
      // A DICOMDIR that cannot be used: the folder's files themselves (the DICOMDIR among them, left out).
    }
  }
  std::set<std::string>    visited;
  std::vector<std::string> files;
  Walk(path, 0, visited, files);
  return Distinct(std::move(files));
}

} // namespace itk
