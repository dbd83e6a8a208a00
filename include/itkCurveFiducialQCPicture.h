/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialQCPicture_h
#define itkCurveFiducialQCPicture_h

#include "cfrPoseSolver.h"

#include "itkImage.h"
#include "itkRGBPixel.h"

#include <string>

namespace itk
{
/** The pictures' pixel and image types. */
using CurveFiducialQCPixelType = RGBPixel<unsigned char>;
using CurveFiducialQCImageType = Image<CurveFiducialQCPixelType, 2>;

/** \class CurveFiducialQCOptions
 * \brief How the quality-control montage is laid out.
 * \ingroup CurveFiducialRegistration
 */
struct CurveFiducialQCOptions
{
  unsigned int             tileSize = 320;     ///< pixels per tile side
  unsigned int             columns = 0;        ///< tiles per row; 0: about square
  unsigned int             maximumSlices = 16; ///< more used slices are subsampled evenly
  double                   fieldOfView = 0.0;  ///< mm per tile side; 0: fits every point and crossing
  std::vector<std::string> sliceNames;         ///< per observation, for the tile titles (default: its index)
  std::string              title;              ///< the legend's status line (default: the result's status)
};

/** A montage of the slices the registration used, for a clinician to check before trusting
 * the transform. Each tile is the image resampled on the slice's plane (u to the right, v
 * down, as a radiological axial view; black without an image) with: green + the detected
 * centroids used, labelled with their fiducial; red x the rejected ones; cyan circles (tube
 * diameter) the crossings predicted by the registered pattern; the title gives the slice,
 * its points used/found and RMS residual. A legend runs along the bottom. `image` (short,
 * unsigned short or float voxels) may be null (points input). Without a pose (failure) only the detections are drawn.
 */
CurveFiducialQCImageType::Pointer
RenderCurveFiducialQCPicture(const ImageBase<3> * image, const cfr::FiducialPattern & pattern,
                             const std::vector<cfr::SliceObservation> & slices, const cfr::PoseResult & result,
                             const CurveFiducialQCOptions & options = {});

/** Write a picture as PNG (temporary name, then rename); throws ExceptionObject naming the path. */
void
WriteCurveFiducialQCPicture(const CurveFiducialQCImageType * picture, const std::string & path);

/** The small rasteriser behind the pictures (pixels outside the picture are clipped). */
void
DrawQCLine(CurveFiducialQCImageType * picture, double x0, double y0, double x1, double y1,
           const CurveFiducialQCPixelType & colour);
void
DrawQCCircle(CurveFiducialQCImageType * picture, double cx, double cy, double radius,
             const CurveFiducialQCPixelType & colour);
/** Text in the built-in 5×7 bitmap font (upper-case letters, digits, punctuation; lower case
 * drawn as upper case), `scale` pixels per font pixel, top-left at (x, y). Returns the width. */
int
DrawQCText(CurveFiducialQCImageType * picture, int x, int y, const std::string & text,
           const CurveFiducialQCPixelType & colour, int scale = 1);

} // namespace itk

#endif
