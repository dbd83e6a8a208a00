/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkCurveFiducialTransformFile_h
#define itkCurveFiducialTransformFile_h

#include "cfrGeometry.h"

#include "itkVersorRigid3DTransform.h"

#include <string>

namespace itk
{
/** Write a rigid transform with ITK's transform IO, as a VersorRigid3DTransform<double>
 * (centre 0). Give it image_from_robot (the resampling direction, which 3D Slicer and
 * ResampleImageFilter expect). The extension chooses the format: .tfm/.txt (text), .h5
 * (HDF5), .mat (Matlab). Atomic (temporary name, then rename). Throws
 * itk::ExceptionObject naming the path on failure.
 * \ingroup CurveFiducialRegistration */
void
WriteRigidTransformFile(const cfr::RigidTransform & imageFromRobot, const std::string & path);

/** Read a rigid transform from any ITK transform file holding one rigid, affine or
 * matrix-offset transform (or a composite of exactly one), e.g. a robot_from_device
 * calibration. The direction is the file's (ITK: the resampling direction). Throws if the
 * matrix is not a rotation within 1e-4.
 * \ingroup CurveFiducialRegistration */
cfr::RigidTransform
ReadRigidTransformFile(const std::string & path);

/** A VersorRigid3DTransform<double> (centre 0) with the same direction as `rigid`. */
VersorRigid3DTransform<double>::Pointer
MakeRigidTransform(const cfr::RigidTransform & rigid);

/** The rigid part of a matrix-offset ITK transform as a cfr::RigidTransform (same direction). */
cfr::RigidTransform
ToRigidTransform(const Matrix<double, 3, 3> & matrix, const Vector<double, 3> & offset);

} // namespace itk

#endif
