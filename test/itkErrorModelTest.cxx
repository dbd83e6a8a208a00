/*=========================================================================
 *  CurveFiducialRegistration — the noise, model error, split test and scale of images: CT and MR
 *  phantoms (exact geometry, and with the pixel spacing or slice positions written wrong) and
 *  the shared real Z-frame MR.
 *=========================================================================*/
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialImageRegistrationFilter.h"
#include "itkCurveFiducialPhantomGenerator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

namespace
{
using Filter = itk::CurveFiducialImageRegistrationFilter<itk::CurveFiducialImageType>;
using Modality = itk::CurveFiducialPhantomGenerator::Modality;

cfr::RigidTransform
TiltedPose(double z)
{
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R =
    (Eigen::AngleAxisd(0.6, cfr::Vector3::UnitZ()) * Eigen::AngleAxisd(0.2, cfr::Vector3::UnitX())).toRotationMatrix();
  imageFromDevice.b = cfr::Vector3(12.0, -8.0, z);
  return imageFromDevice;
}

itk::CurveFiducialImageType::Pointer
Render(const cfr::FiducialPattern & pattern, Modality modality, const cfr::RigidTransform & imageFromDevice,
       const std::array<unsigned int, 3> & size, const cfr::Vector3 & spacing)
{
  auto generator = itk::CurveFiducialPhantomGenerator::New();
  generator->SetPattern(pattern);
  generator->SetImageFromDevice(imageFromDevice);
  generator->SetModality(modality);
  generator->SetSize(size);
  generator->SetSpacing(spacing);
  generator->SetSeed(2027);
  return generator->Generate();
}

cfr::PoseResult
Register(const itk::CurveFiducialImageType * image, const cfr::FiducialPattern & pattern)
{
  auto filter = Filter::New();
  filter->SetInput(image);
  filter->SetPattern(pattern);
  filter->Update();
  return filter->GetResult();
}

// The image as a scanner whose pixel spacing (in-plane) or slice spacing (through-plane) is
// written `inPlane` or `through` times the truth would give it.
itk::CurveFiducialImageType::Pointer
Mislabelled(const itk::CurveFiducialImageType * image, double inPlane, double through)
{
  itk::CurveFiducialImageType::Pointer copy = itk::CurveFiducialImageType::New();
  copy->Graft(image);
  auto spacing = image->GetSpacing();
  spacing[0] *= inPlane;
  spacing[1] *= inPlane;
  spacing[2] *= through;
  copy->SetSpacing(spacing);
  return copy;
}

void
Print(const std::string & what, const cfr::PoseResult & r)
{
  std::cout << what << ": " << cfr::ToString(r.status) << ", noise " << r.errorModel.noiseSigma << " mm ("
            << r.errorModel.noiseSource << "), residual rms " << r.errorModel.residualRms << ", systematic "
            << r.errorModel.systematicRms << ", " << r.split.message << " (white noise: " << r.split.maxWhiteRatio
            << "), " << r.scale.message << "\n";
}

class PhantomErrorModel : public ::testing::TestWithParam<Modality>
{};

TEST_P(PhantomErrorModel, ExactGeometrySplitsWithinItsPredictionAndReadsScaleNearOne)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  const auto image = Render(pattern, GetParam(), TiltedPose(40.0), { { 112, 112, 48 } }, cfr::Vector3(0.7, 0.7, 1.5));
  const cfr::PoseResult r = Register(image, pattern);
  Print(GetParam() == Modality::CT ? "CT phantom" : "MR phantom", r);
  ASSERT_EQ(r.status, cfr::PoseStatus::Converged) << r.message;
  ASSERT_TRUE(r.errorModel.estimated);
  EXPECT_EQ(r.errorModel.noiseSource, "tracks");
  ASSERT_TRUE(r.split.computed) << r.split.message;
  EXPECT_LE(r.split.maxRatio, cfr::SplitTest::Limit) << r.split.message;
  EXPECT_TRUE(r.verdict.splitConsistent);
  // The detected centroids of these phantoms carry a bias of their own (0.2% in-plane on CT,
  // 0.2–0.3% through-plane): the scale reads 1 within 0.4%, not yet within 0.1%.
  ASSERT_TRUE(r.scale.separate) << r.scale.message;
  EXPECT_NEAR(r.scale.inPlane, 1.0, 4e-3) << r.scale.message;
  EXPECT_NEAR(r.scale.throughPlane, 1.0, 4e-3) << r.scale.message;
  EXPECT_LT(r.scale.inMillimetres ? std::max(r.scale.inPlaneEffect, r.scale.throughPlaneEffect) : 1.0, 0.2)
    << r.scale.message;
}

INSTANTIATE_TEST_SUITE_P(CTAndMR, PhantomErrorModel, ::testing::Values(Modality::CT, Modality::MR));

TEST(PhantomScale, OneAndTwoPercentSpacingErrorsAreFlaggedInMillimetres)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  const auto image = Render(pattern, Modality::CT, TiltedPose(40.0), { { 112, 112, 48 } }, cfr::Vector3(0.7, 0.7, 1.5));
  for (const auto & [inPlane, through] : { std::pair(1.01, 1.0), std::pair(1.0, 1.01), std::pair(1.02, 1.0) })
  {
    const cfr::PoseResult r = Register(Mislabelled(image, inPlane, through), pattern);
    Print("spacing x" + std::to_string(inPlane) + ", slices x" + std::to_string(through), r);
    ASSERT_TRUE(r.scale.estimated) << r.message;
    EXPECT_TRUE(r.scale.warning) << r.scale.message;
    EXPECT_NE(r.scale.message.find(inPlane > 1 ? "in-plane" : "through-plane"), std::string::npos) << r.scale.message;
    EXPECT_NE(r.scale.message.find("check the scanner's calibration / the slice positions"), std::string::npos);
    EXPECT_GT(inPlane > 1 ? r.scale.inPlaneEffect : r.scale.throughPlaneEffect, r.scale.referenceTRE);
    const bool named = r.status == cfr::PoseStatus::Converged ||
                       r.message.find("the image's scale does not match the frame") != std::string::npos;
    EXPECT_TRUE(named) << cfr::ToString(r.status) << ": " << r.message;
  }
}

TEST(RealZFrameErrorModel, ThePredictedErrorsHoldOnTheRealMR)
{
  const std::string path = std::string(CFR_SHARED_DIR) + "/data/zframe/CoverTemplateMasked.nrrd";
  ASSERT_TRUE(std::filesystem::exists(path)) << "the shared real MR is missing: " << path;
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::ZFrame();
  const cfr::PoseResult      r = Register(itk::ReadCurveFiducialImage(path), pattern);
  Print("z001 MR", r);
  ASSERT_TRUE(r.status == cfr::PoseStatus::Converged || r.status == cfr::PoseStatus::Ambiguous) << r.message;
  ASSERT_TRUE(r.errorModel.estimated);
  EXPECT_EQ(r.errorModel.noiseSource, "tracks");
  EXPECT_GT(r.errorModel.tracks.differences, 10);
  ASSERT_TRUE(r.split.computed) << r.split.message;
  for (const cfr::SplitHalves & s : r.split.splits)
  {
    EXPECT_TRUE(s.computed) << s.name;
    EXPECT_LE(s.ratio, cfr::SplitTest::Limit) << s.name << ": " << r.split.message;
  }
}

} // namespace
