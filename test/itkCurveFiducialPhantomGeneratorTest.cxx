/*=========================================================================
 *  CurveFiducialRegistration — tests of the phantom generator's truth files.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "itkCurveFiducialPhantomGenerator.h"
#include "itkCurveFiducialTransformFile.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>

TEST(CurveFiducialPhantomGenerator, WritesItsTruthAsJsonAndAsAnITKTransform)
{
  auto                phantom = itk::CurveFiducialPhantomGenerator::New();
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R = Eigen::AngleAxisd(0.7, cfr::Vector3(1, -1, 2).normalized()).toRotationMatrix();
  imageFromDevice.b = cfr::Vector3(5, 6, -7);
  phantom->SetImageFromDevice(imageFromDevice);
  const std::string json = itk::testing::TempPath("truth.json"), tfm = itk::testing::TempPath("truth.tfm");
  phantom->WriteTruth(json, tfm);
  const cfr::RigidTransform back = itk::ReadRigidTransformFile(tfm);
  EXPECT_LT((back.Matrix() - imageFromDevice.Matrix()).norm(), 1e-9);
  std::ifstream  file(json);
  nlohmann::json j = nlohmann::json::parse(file);
  for (int i = 0; i < 4; ++i)
  {
    for (int k = 0; k < 4; ++k)
    {
      EXPECT_NEAR(j["image_from_device"][i][k].get<double>(), imageFromDevice.Matrix()(i, k), 1e-12);
      EXPECT_NEAR(j["device_from_image"][i][k].get<double>(), imageFromDevice.Inverse().Matrix()(i, k), 1e-12);
    }
  }
  EXPECT_EQ(j["pattern"], "paper");
}
