/*=========================================================================
 *  CurveFiducialRegistration — tests of rigid transform files: every format round trips,
 *  non-rigid and missing files are refused.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkAffineTransform.h"
#include "itkCurveFiducialTransformFile.h"
#include "itkTransformFileWriter.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace fs = std::filesystem;

TEST(CurveFiducialTransformFile, RigidTransformFilesRoundTripInEveryFormat)
{
  cfr::RigidTransform imageFromRobot;
  imageFromRobot.R =
    cfr::NearestRotation(Eigen::AngleAxisd(1.1, cfr::Vector3(0.3, -0.5, 0.8).normalized()).toRotationMatrix());
  imageFromRobot.b = cfr::Vector3(12.5, -40.25, 101.0);
  for (const std::string ext : { ".tfm", ".txt", ".h5", ".mat" })
  {
    const std::string path = itk::testing::TempPath("transform" + ext);
    itk::WriteRigidTransformFile(imageFromRobot, path);
    const cfr::RigidTransform back = itk::ReadRigidTransformFile(path);
    EXPECT_LT((back.R - imageFromRobot.R).norm(), 1e-9) << ext;
    EXPECT_LT((back.b - imageFromRobot.b).norm(), 1e-9) << ext;
  }
  EXPECT_THROW(itk::WriteRigidTransformFile(imageFromRobot, itk::testing::TempPath("transform.unknown")),
               itk::ExceptionObject);
  EXPECT_FALSE(fs::exists(itk::testing::TempPath("transform.unknown")));
}

TEST(CurveFiducialTransformFile, RefusesANonRigidTransformFile)
{
  auto affine = itk::AffineTransform<double, 3>::New();
  affine->Scale(1.2);
  const std::string path = itk::testing::TempPath("scaled.tfm");
  auto              writer = itk::TransformFileWriterTemplate<double>::New();
  writer->SetInput(affine);
  writer->SetFileName(path);
  writer->Update();
  EXPECT_THROW(itk::ReadRigidTransformFile(path), itk::ExceptionObject);
  EXPECT_THROW(itk::ReadRigidTransformFile(itk::testing::TempPath("none.tfm")), itk::ExceptionObject);
}
