/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkDicomSeriesPixels_h
#define itkDicomSeriesPixels_h

#include "itkCommand.h"
#include "itkDicomSeriesSliceConsumer.h"
#include "itkDicomSeriesScan.h"
#include "itkImage.h"

namespace itk
{
/** Read the pixels of the slices a series check kept (CheckDicomSeries), each file parsed once
 * by GDCM's image reader, into one volume in the pixel type its values need:
 * - 8- or 16-bit stored values with an integer Rescale Slope and Intercept: `short`, or
 *   `unsigned short` when no rescaled value can be negative, the rescale applied in that type
 *   (exact integers; CT comes out in Hounsfield units);
 * - a non-integer slope or intercept, 32-bit stored values, or a slice whose rescaled values
 *   leave that type: `float`, as GDCMImageIO + ImageSeriesReader<float> gave (the slices read
 *   until then converted once).
 * The returned image is an Image<short, 3>, Image<unsigned short, 3> or Image<float, 3>.
 * Its grid is the one ImageSeriesReader and GDCMImageIO give: the first file's origin, pixel
 * spacing and (orthonormalised) orientation; the slice spacing is the first-to-last distance
 * over n − 1 (one file: the spacing GDCM reports for it). The meta-data dictionary holds the
 * first file's public text fields, keyed "gggg|eeee" as GDCMImageIO keys them.
 * `progress`, if given, receives a ProgressEvent per slice from a ProcessObject.
 * Throws ExceptionObject naming the file if GDCM cannot decode a slice or its size differs.
 * \ingroup CurveFiducialRegistration */
ImageBase<3>::Pointer
ReadDicomSeriesPixels(const DicomSeriesSlices & series, Command * progress = nullptr);

/** ReadDicomSeriesPixels without the volume: each file decoded, in parallel, into buffers each
 * thread reuses from slice to slice (no fresh pages, no zero fill) and handed to `consumer`
 * while it is in cache, the same values ReadDicomSeriesPixels puts in slice k. The first and
 * last files are decoded first (the type, the dictionary, the slice spacing). Returns the
 * grid given to consumer.Begin, or null when a slice's values leave the type the first slice
 * chose (ReadDicomSeriesPixels would then widen the volume to float): the slices consumed so
 * far are then of no use, read the volume instead. Throws as ReadDicomSeriesPixels. The
 * grid has no pixels unless the consumer allocates them: DicomSeriesVolumeKeeper keeps the
 * volume ReadDicomSeriesPixels gives while another consumer takes the slices.
 * \ingroup CurveFiducialRegistration */
ImageBase<3>::Pointer
StreamDicomSeriesPixels(const DicomSeriesSlices & series, DicomSeriesSliceConsumer & consumer,
                        Command * progress = nullptr);

} // namespace itk

#endif
