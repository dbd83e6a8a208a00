/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkCurveFiducialTransformFile.h"

#include "cfrFileUtilities.h"

#include "itkCompositeTransform.h"
#include "itkMatrixOffsetTransformBase.h"
#include "itkTransformFileReader.h"
#include "itkTransformFileWriter.h"

#include <filesystem>

namespace fs = std::filesystem;

namespace itk
{
namespace
{
[[noreturn]] void
Fail(const std::string & message)
{
  throw ExceptionObject(__FILE__, __LINE__, message, "CurveFiducialTransformFile");
}

// A composite of exactly one transform is that transform; any other count is refused.
const TransformBaseTemplate<double> *
SingleTransform(const std::string & path, TransformFileReaderTemplate<double> * reader)
{
  auto list = reader->GetTransformList();
  if (list->size() != 1)
  {
    Fail("the transform file \"" + path + "\" holds " + std::to_string(list->size()) +
         " transforms; give a file with one rigid transform");
  }
  const TransformBaseTemplate<double> * base = list->front().GetPointer();
  if (const auto * composite = dynamic_cast<const CompositeTransform<double, 3> *>(base))
  {
    if (composite->GetNumberOfTransforms() != 1)
    {
      Fail("the transform file \"" + path + "\" holds a composite of " +
           std::to_string(composite->GetNumberOfTransforms()) + " transforms; give one rigid transform");
    }
    base = composite->GetNthTransformConstPointer(0);
  }
  return base;
}
} // namespace

void
WriteRigidTransformFile(const cfr::RigidTransform & imageFromRobot, const std::string & path)
{
  auto transform = MakeRigidTransform(imageFromRobot);

  auto writer = TransformFileWriterTemplate<double>::New();
  writer->SetInput(transform);
  try
  {
    cfr::WriteThroughTemporary(path, [&](const std::string & temporary) {
      writer->SetFileName(temporary);
      writer->Update();
    });
  }
  catch (const ExceptionObject & e)
  {
    Fail("cannot write the transform \"" + path + "\" (.tfm, .txt, .h5 or .mat): " + e.GetDescription());
  }
  catch (const std::runtime_error & e)
  {
    Fail(e.what());
  }
}

VersorRigid3DTransform<double>::Pointer
MakeRigidTransform(const cfr::RigidTransform & rigid)
{
  using TransformType = VersorRigid3DTransform<double>;
  auto                            transform = TransformType::New();
  const cfr::Matrix3              R = cfr::NearestRotation(rigid.R); // exactly orthonormal for SetMatrix
  TransformType::MatrixType       m;
  TransformType::OutputVectorType t;
  for (unsigned i = 0; i < 3; ++i)
  {
    for (unsigned j = 0; j < 3; ++j)
    {
      m[i][j] = R(i, j);
    }
    t[i] = rigid.b[i];
  }
  transform->SetMatrix(m, 1e-8);
  transform->SetTranslation(t);
  return transform;
}

cfr::RigidTransform
ToRigidTransform(const Matrix<double, 3, 3> & matrix, const Vector<double, 3> & offset)
{
  cfr::RigidTransform r;
  for (unsigned i = 0; i < 3; ++i)
  {
    for (unsigned j = 0; j < 3; ++j)
    {
      r.R(i, j) = matrix[i][j];
    }
    r.b[i] = offset[i];
  }
  return r;
}

cfr::RigidTransform
ReadRigidTransformFile(const std::string & path)
{
  if (!fs::is_regular_file(path))
  {
    Fail("transform file \"" + path + "\" does not exist");
  }
  auto reader = TransformFileReaderTemplate<double>::New();
  reader->SetFileName(path);
  try
  {
    reader->Update();
  }
  catch (const ExceptionObject & e)
  {
    Fail("cannot read the transform file \"" + path + "\": " + e.GetDescription());
  }
  const TransformBaseTemplate<double> * base = SingleTransform(path, reader);
  const auto *                          linear = dynamic_cast<const MatrixOffsetTransformBase<double, 3, 3> *>(base);
  if (!linear)
  {
    Fail("the transform in \"" + path + "\" is a " + base->GetNameOfClass() +
         "; a rigid (rotation and translation) transform is needed");
  }
  const cfr::RigidTransform r = ToRigidTransform(linear->GetMatrix(), linear->GetOffset());
  if ((r.R.transpose() * r.R - cfr::Matrix3::Identity()).norm() > 1e-4 || r.R.determinant() < 0)
  {
    Fail("the transform in \"" + path +
         "\" is not rigid (its matrix is not a rotation): scaling, shear or "
         "reflection cannot come from a calibration");
  }
  return r;
}

} // namespace itk
