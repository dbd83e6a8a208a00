/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialPixelTypes_h
#define itkCurveFiducialPixelTypes_h

#include "itkImage.h"

namespace itk
{
/** Call `f` with `image` as the type it is: an Image<short, 3>, Image<unsigned short, 3> or
 * Image<float, 3>, the pixel types a volume is read in (ReadCurveFiducialImageInStoredType)
 * and the tools' pipelines are built for. Throws ExceptionObject for any other type.
 * \ingroup CurveFiducialRegistration */
template <typename TFunction>
void
VisitCurveFiducialImage(const ImageBase<3> * image, TFunction && f)
{
  if (const auto * s = dynamic_cast<const Image<short, 3> *>(image))
  {
    f(s);
  }
  else if (const auto * u = dynamic_cast<const Image<unsigned short, 3> *>(image))
  {
    f(u);
  }
  else if (const auto * r = dynamic_cast<const Image<float, 3> *>(image))
  {
    f(r);
  }
  else
  {
    throw ExceptionObject(__FILE__,
                          __LINE__,
                          image ? "the image's pixel type is not short, unsigned short or float" : "no image",
                          "VisitCurveFiducialImage");
  }
}

} // namespace itk

#endif
