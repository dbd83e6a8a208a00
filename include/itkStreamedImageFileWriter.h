/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkStreamedImageFileWriter_h
#define itkStreamedImageFileWriter_h

#include "itkImageSource.h"

#include <cstdint>
#include <memory>
#include <string>

namespace itk
{
/** How a written volume is compressed: not at all, gzip level 1 (fast: a fraction of the
 * resampling's time) or gzip level 6 (small: several times the resampling's time on noisy CT,
 * for about 10% less disk on the input's footprint; more on the grid's empty corners).
 * \ingroup CurveFiducialRegistration */
enum class VolumeCompression
{
  None,
  Fast,
  Small
};

/** "none", "fast", "small" (as the tools' options spell them); throws ExceptionObject. */
VolumeCompression
VolumeCompressionFromString(const std::string & name);

/** \class NrrdStreamFile
 * \brief A NRRD file (attached header, raw or gzip data) written front to back, the data in
 * pieces: what WriteImageStreamed uses. Written under a temporary name, renamed by Commit().
 * \ingroup CurveFiducialRegistration
 */
class NrrdStreamFile
{
public:
  /** Opens path's temporary and writes the header. `type` is NRRD's (short, ushort, float,
   * ...); spacing × direction columns give the space directions (LPS, as ITK writes them). */
  NrrdStreamFile(const std::string & path, const std::string & type, const SizeValueType size[3],
                 const double origin[3], const double spacing[3], const double direction[3][3],
                 VolumeCompression compression);
  ~NrrdStreamFile(); ///< removes the temporary unless committed
  NrrdStreamFile(const NrrdStreamFile &) = delete;
  NrrdStreamFile &
  operator=(const NrrdStreamFile &) = delete;

  /** The next `bytes` of data (the pixels in file order, little-endian). */
  void
  Append(const void * data, std::size_t bytes);
  /** Ends the data and renames the file into place. */
  void
  Commit();

private:
  struct Impl;
  std::unique_ptr<Impl> m_Impl;
};

/** Writes the image `source` outputs (its largest possible region) to `path`, computed and
 * written slab by slab along index axis 2, each slab about `slabBytes`: memory holds one slab
 * of the output, not all of it (for a ResampleImageFilter: the input and one slab). NRRD
 * (.nrrd) is written so whatever the compression; other formats through ImageFileWriter,
 * which streams where the format can (MetaImage without compression) and otherwise holds
 * the whole image. Atomic: a temporary name, then a rename. Throws ExceptionObject naming
 * the path.
 * \ingroup CurveFiducialRegistration */
template <typename TImage>
void
WriteImageStreamed(ImageSource<TImage> * source, const std::string & path, VolumeCompression compression,
                   std::size_t slabBytes = std::size_t(32) << 20);

} // namespace itk

#ifndef ITK_MANUAL_INSTANTIATION
#  include "itkStreamedImageFileWriter.hxx"
#endif

#endif
