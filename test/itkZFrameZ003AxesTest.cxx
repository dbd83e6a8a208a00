/*=========================================================================
 *  CurveFiducialRegistration — the built-in BRP Z-frame (zframe-z003) in its configuration's
 *  axes: a phantom rendered from the configuration's own table of rods registers with the
 *  built-in to the pose it was rendered at, not to a turn of it.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "cfrOrientationChoice.h"
#include "cfrPoseSolver.h"
#include "itkCurveFiducialRegistrationFilter.h"
#include "itkFiducialCandidateDetector.h"

#include <gtest/gtest.h>

#include <iostream>

namespace
{
using ImageType = itk::CurveFiducialImageType;

/** The z003 rods, from → to (mm), as the frame's configuration gives them
 * (shared/data/frames/README.md); typed here so that the test does not read the built-in. */
const double ConfigurationRods[9][2][3] = {
  { { 61, 35, 35 }, { 61, 35, -35 } },      { { 61, 35, -35 }, { 61, -35, 35 } },
  { { 61, -35, 35 }, { 61, -35, -35 } },    { { 35, -115, 35 }, { 35, -115, -35 } },
  { { 35, -115, -35 }, { -35, -115, 35 } }, { { -35, -115, 35 }, { -35, -115, -35 } },
  { { -61, -35, 35 }, { -61, -35, -35 } },  { { -61, -35, -35 }, { -61, 35, 35 } },
  { { -61, 35, 35 }, { -61, 35, -35 } }
};

cfr::Vector3
End(int rod, int end)
{
  const double * p = ConfigurationRods[rod][end];
  return cfr::Vector3(p[0], p[1], p[2]);
}

/** The frame as its configuration describes it, built from the table above. */
cfr::FiducialPattern
ConfigurationPattern()
{
  std::vector<cfr::Fiducial> f;
  for (int i = 0; i < 9; ++i)
  {
    f.push_back({ "rod" + std::to_string(i + 1), cfr::FiducialCurve::Segment(End(i, 0), End(i, 1)) });
  }
  return cfr::FiducialPattern("z003-configuration", 6.0, std::move(f));
}
} // namespace

TEST(ZFrameZ003Axes, TheBuiltInRodsAreTheConfigurationsEndPointsInOrder)
{
  const cfr::FiducialPattern builtIn = cfr::FiducialPattern::BuiltIn("zframe-z003");
  ASSERT_EQ(builtIn.size(), 9u);
  for (int i = 0; i < 9; ++i)
  {
    const cfr::FiducialCurve & c = builtIn.Curve(i);
    EXPECT_EQ(builtIn.GetFiducials()[i].name, "rod" + std::to_string(i + 1));
    EXPECT_LT((c.Position(c.GetS0()) - End(i, 0)).norm(), 1e-9) << "rod" << i + 1 << " from";
    EXPECT_LT((c.Position(c.GetS1()) - End(i, 1)).norm(), 1e-9) << "rod" << i + 1 << " to";
  }
}

// The rod set maps onto itself under a half turn about y, so the user says which way the
// frame's +z faces (--frameAxis superior); a built-in in other axes (x and y negated, a half
// turn about z) would register this image a half turn off.
TEST(ZFrameZ003Axes, APhantomOfTheConfigurationRegistersAtItsPoseWithTheBuiltIn)
{
  cfr::RigidTransform imageFromDevice;
  imageFromDevice.R = Eigen::AngleAxisd(0.3, cfr::Vector3::UnitZ()).toRotationMatrix() *
                      Eigen::AngleAxisd(0.08, cfr::Vector3::UnitX()).toRotationMatrix() *
                      Eigen::AngleAxisd(-0.06, cfr::Vector3::UnitY()).toRotationMatrix();
  imageFromDevice.b = cfr::Vector3(12, -25, 40);

  auto phantom = itk::CurveFiducialPhantomGenerator::New();
  phantom->SetPattern(ConfigurationPattern());
  phantom->SetImageFromDevice(imageFromDevice);
  phantom->SetModality(itk::CurveFiducialPhantomGenerator::Modality::MR);
  phantom->SetSize({ 200, 200, 20 });
  phantom->SetSpacing(cfr::Vector3(1.0, 1.0, 3.0));
  phantom->SetTissue(true);
  phantom->SetSeed(303);
  ImageType::Pointer image = phantom->Generate();

  const cfr::FiducialPattern pattern = cfr::FiducialPattern::BuiltIn("zframe-z003");
  auto                       detector = itk::FiducialCandidateDetector<ImageType>::New();
  detector->SetInput(image);
  detector->SetPattern(pattern);
  auto registration = itk::CurveFiducialRegistrationFilter::New();
  registration->SetCandidates(detector->GetOutput());
  registration->SetPattern(pattern);
  registration->SetOrientationHint(cfr::Vector3::UnitZ(), cfr::AnatomicalDirection("superior"));
  registration->Update();
  const cfr::PoseResult & r = registration->GetResult();
  ASSERT_EQ(r.status, cfr::PoseStatus::Converged) << r.message;

  const cfr::RigidTransform estimate = registration->GetImageFromDevice();
  double                    worst = 0;
  for (int i = 0; i < 9; ++i)
  {
    for (int end = 0; end < 2; ++end)
    {
      worst = std::max(worst, (estimate(End(i, end)) - imageFromDevice(End(i, end))).norm());
    }
  }
  std::cout << "z003 phantom: RMS residual " << r.rmsResidual << " mm, worst rod end " << worst << " mm\n";
  EXPECT_LT(worst, 0.5) << "the rod ends at the recovered pose, against the truth (mm)";
  // Each device axis where the truth puts it: neither the half turn about z nor about y.
  for (int axis = 0; axis < 3; ++axis)
  {
    EXPECT_GT((estimate.R * cfr::Vector3::Unit(axis)).dot(imageFromDevice.R * cfr::Vector3::Unit(axis)), 0.999)
      << "device axis " << axis;
  }
}
