/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomGdcmProbe_h
#define itkDicomGdcmProbe_h

#include <cstdint>
#include <string>
#include <vector>

namespace itk
{
/** One slice as GDCM's probe reads it. Either its header: the file's bytes up to its pixel
 * data, ending with the Pixel Data element's tag, VR and length when the file has pixel data
 * (\p explicitVR, \p bigEndian and \p encapsulated say how that element is written); or, with
 * \p decode, the whole file, whose pixel data GDCM then decodes as the pixel read will, and must
 * decode to \p pixelBytes bytes (compressed or deflated files: a codec that dies on a damaged
 * frame dies in the child). */
struct GdcmProbeHeader
{
  std::string   header;
  bool          explicitVR = true;
  bool          bigEndian = false;
  bool          encapsulated = false;
  bool          decode = false;
  std::uint64_t pixelBytes = 0;
};

/** Lets GDCM's image reader interpret slices' headers in a child process and says which it
 * survived. Debian's GDCM is built with assertions on: on some malformed headers (an unknown
 * overlay element, a Recognition Code that names no ACR-NEMA version, ...) it aborts the whole
 * process, and no exception reaches us. So before a slice is read, GDCM reads its header (with
 * an empty Pixel Data element in place of the pixels) in a child process: an abort, a crash or a
 * hang there (no answer for \p seconds) costs the slice, not the process. The child serves one
 * header after the other; it is forked on the first call and again after each header it died on,
 * and it ends with this process. The headers of one call go out back to back and the answers
 * come back as the child gets through them, so a series costs one exchange, not one per slice.
 * Calls are serialised.
 *
 * Returns, for each header, an empty string when GDCM read it (whether or not it liked it; with
 * `decode`, when it decoded the pixels to their size), else what ended the child (e.g.
 * "Assertion `0' failed" and the signal) or why the pixels did not decode. Where fork() is not
 * available, or no child can be started, the headers are not probed.
 * \ingroup CurveFiducialRegistration
 */
std::vector<std::string>
ProbeHeadersWithGdcm(const std::vector<GdcmProbeHeader> & headers, double seconds = 20);

} // namespace itk

#endif
