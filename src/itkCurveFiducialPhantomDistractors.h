/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialPhantomDistractors_h
#define itkCurveFiducialPhantomDistractors_h

#include "itkCurveFiducialPhantomScene.h"

namespace itk
{
namespace CurveFiducialPhantomDetail
{
/** The patient's elliptic cylinder of soft tissue and, with tissue on, its bones,
 * calcifications and air bubbles (the generator's seed), into the scene's distractors. */
void
PlacePatient(const CurveFiducialPhantomGenerator & g, PhantomScene & s);

/** The metal pieces (into the distractors) and their streaks, from a generator of their own. */
void
PlaceStreaks(const CurveFiducialPhantomGenerator & g, PhantomScene & s);
} // namespace CurveFiducialPhantomDetail
} // namespace itk

#endif
