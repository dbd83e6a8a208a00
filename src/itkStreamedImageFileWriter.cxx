/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkStreamedImageFileWriter.h"

#include "cfrFileUtilities.h"
#include "itkMacro.h"

#include "itk_zlib.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <vector>

namespace itk
{
VolumeCompression
VolumeCompressionFromString(const std::string & name)
{
  if (name == "none")
  {
    return VolumeCompression::None;
  }
  if (name == "fast")
  {
    return VolumeCompression::Fast;
  }
  if (name == "small")
  {
    return VolumeCompression::Small;
  }
  itkGenericExceptionMacro("unknown volume compression \"" << name << "\" (none, fast or small)");
}

struct NrrdStreamFile::Impl
{
  std::string        path, temporary;
  std::FILE *        file = nullptr;
  bool               gzip = false, committed = false;
  z_stream           zs{};
  std::vector<Bytef> out = std::vector<Bytef>(std::size_t(1) << 20);

  [[noreturn]] void
  Fail(const std::string & what) const
  {
    itkGenericExceptionMacro("cannot write the image \"" << path << "\": " << what);
  }

  void
  Write(const void * data, std::size_t bytes)
  {
    if (bytes > 0 && std::fwrite(data, 1, bytes, file) != bytes)
    {
      Fail("the disk refused the data (full?)");
    }
  }

  // Deflates `bytes` (flush: Z_NO_FLUSH, or Z_FINISH at the end) and writes what comes out.
  void
  Deflate(const void * data, std::size_t bytes, int flush)
  {
    zs.next_in = static_cast<Bytef *>(const_cast<void *>(data));
    zs.avail_in = static_cast<uInt>(bytes);
    int status = Z_OK;
    do
    {
      zs.next_out = out.data();
      zs.avail_out = static_cast<uInt>(out.size());
      status = deflate(&zs, flush);
      if (status == Z_STREAM_ERROR)
      {
        Fail("gzip failed");
      }
      this->Write(out.data(), out.size() - zs.avail_out);
    } while (zs.avail_out == 0 || (flush == Z_FINISH && status != Z_STREAM_END));
  }
};

NrrdStreamFile::NrrdStreamFile(const std::string & path, const std::string & type, const SizeValueType size[3],
                               const double origin[3], const double spacing[3], const double direction[3][3],
                               VolumeCompression compression)
  : m_Impl(std::make_unique<Impl>())
{
  Impl & f = *m_Impl;
  f.path = path;
  f.temporary = cfr::TemporarySibling(path);
  f.file = std::fopen(f.temporary.c_str(), "wb");
  if (!f.file)
  {
    f.Fail("cannot create it (does the directory exist and may we write there?)");
  }
  f.gzip = compression != VolumeCompression::None;
  if (f.gzip && deflateInit2(&f.zs,
                             compression == VolumeCompression::Fast ? 1 : 6,
                             Z_DEFLATED,
                             15 + 16,
                             8,
                             Z_DEFAULT_STRATEGY) != Z_OK) // 15 + 16: a gzip stream, as NRRD's gzip encoding is
  {
    f.Fail("gzip cannot start");
  }
  // The fields and their order as ITK's NrrdImageIO writes them.
  std::ostringstream h;
  h.precision(17);
  h << "NRRD0004\n# Complete NRRD file format specification at:\n# http://teem.sourceforge.net/nrrd/format.html\n"
    << "type: " << type << "\ndimension: 3\nspace: left-posterior-superior\nsizes: " << size[0] << " " << size[1] << " "
    << size[2] << "\nspace directions:";
  for (int j = 0; j < 3; ++j)
  {
    h << " (" << direction[0][j] * spacing[j] << "," << direction[1][j] * spacing[j] << ","
      << direction[2][j] * spacing[j] << ")";
  }
  h << "\nkinds: domain domain domain\nendian: little\nencoding: " << (f.gzip ? "gzip" : "raw") << "\nspace origin: ("
    << origin[0] << "," << origin[1] << "," << origin[2] << ")\n\n";
  const std::string header = h.str();
  f.Write(header.data(), header.size());
}

NrrdStreamFile::~NrrdStreamFile()
{
  Impl & f = *m_Impl;
  if (f.gzip)
  {
    deflateEnd(&f.zs);
  }
  if (f.file)
  {
    std::fclose(f.file);
  }
  if (!f.committed)
  {
    std::remove(f.temporary.c_str());
  }
}

void
NrrdStreamFile::Append(const void * data, std::size_t bytes)
{
  Impl &            f = *m_Impl;
  const auto *      p = static_cast<const char *>(data);
  const std::size_t chunk = std::size_t(1) << 30; // what zlib's counters hold
  for (std::size_t done = 0; done < bytes; done += chunk)
  {
    const std::size_t n = std::min(chunk, bytes - done);
    f.gzip ? f.Deflate(p + done, n, Z_NO_FLUSH) : f.Write(p + done, n);
  }
}

void
NrrdStreamFile::Commit()
{
  Impl & f = *m_Impl;
  if (f.gzip)
  {
    f.Deflate(nullptr, 0, Z_FINISH);
  }
  const bool closed = std::fclose(f.file) == 0;
  f.file = nullptr;
  if (!closed)
  {
    f.Fail("the disk refused the data (full?)");
  }
  try
  {
    cfr::CommitTemporary(f.temporary, f.path);
  }
  catch (const std::runtime_error & e)
  {
    f.Fail(e.what());
  }
  f.committed = true;
}

} // namespace itk
