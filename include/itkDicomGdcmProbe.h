/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomGdcmProbe_h
#define itkDicomGdcmProbe_h

#include <string>

namespace itk
{
/** Lets GDCM's image reader interpret one slice's header in a child process and says whether it
 * survived. Debian's GDCM is built with assertions on: on some malformed headers (an unknown
 * overlay element, a Recognition Code that names no ACR-NEMA version, ...) it aborts the whole
 * process, and no exception reaches us. So before a slice is read, GDCM reads its header (the
 * file's bytes up to its pixel data, \p header, with an empty Pixel Data element in place of the
 * pixels) in a child process: an abort, a crash or a hang there (\p seconds) costs the slice, not
 * the process. The child serves one header after the other; it is forked on the first call and
 * again after each header it died on, and it ends with this process. Calls are serialised.
 *
 * \p header ends with the Pixel Data element's tag, VR and length when the file has pixel data;
 * \p explicitVR and \p encapsulated say how that element is written (the transfer syntax).
 * Returns an empty string when GDCM read the header (whether or not it liked it), else what
 * ended the child (e.g. "Assertion `0' failed" and the signal). Where fork() is not available
 * the header is not probed.
 * \ingroup CurveFiducialRegistration
 */
std::string
ProbeHeaderWithGdcm(const std::string & header, bool explicitVR, bool encapsulated, double seconds = 20);

} // namespace itk

#endif
