/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialPhantomSliceRenderer_h
#define itkCurveFiducialPhantomSliceRenderer_h

#include "itkCurveFiducialPhantomScene.h"

namespace itk
{
namespace CurveFiducialPhantomDetail
{
/** Renders slice k of the scene into `out` (nx × ny floats, x fastest): the fiducial tubes,
 * the solids, partial volume where a boundary passes through a voxel, the streaks and the
 * noise (its generator seeded from the scene's seed and k, so slices render in any order). */
void
RenderSlice(const PhantomScene & s, SizeValueType k, float * out);
} // namespace CurveFiducialPhantomDetail
} // namespace itk

#endif
