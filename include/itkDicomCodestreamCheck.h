/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomCodestreamCheck_h
#define itkDicomCodestreamCheck_h

#include "itkDicomTransferSyntax.h"

#include <cstdint>
#include <string>

namespace itk
{
/** \class DicomFrameShape
 * \brief What the header says one frame is: the sizes a compressed codestream must declare.
 * \ingroup CurveFiducialRegistration
 */
struct DicomFrameShape
{
  unsigned rows = 0, columns = 0, bitsAllocated = 0;
};

/** Why one compressed frame (its fragments joined, a trailing pad byte allowed) is not a whole
 * codestream of one Rows × Columns frame for `codec`, or "" when it is: JPEG and JPEG-LS an SOI,
 * a frame header (SOFn; JPEG-LS SOF55) of those rows and columns, one component and a precision
 * of at most Bits Allocated, marker segments inside the frame, a scan (SOS) and the EOI at the
 * end; JPEG 2000 the SOC, an SIZ of that size, one component and precision, tile-parts whose
 * lengths reach the EOC at the end. It reads markers only (no entropy decoding): what it passes
 * GDCM decodes in the probe's child before this process does (itkDicomGdcmProbe.h). */
std::string
CompressedFrameFault(DicomTransferSyntax::Codec codec, const unsigned char * frame, std::uint64_t length,
                     const DicomFrameShape & shape);

} // namespace itk

#endif
