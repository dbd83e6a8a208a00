/*=========================================================================
 *  CurveFiducialRegistration — end-to-end tests: phantom → detector → registration filter
 *  (robust solver) → transform, TRE against the truth; resampling into robot coordinates;
 *  the real Z-frame image.
 *=========================================================================*/
#include "itkCurveFiducialTestUtilities.h"

#include "cfrPoseSolver.h"
#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialRegistrationFilter.h"
#include "itkCurveFiducialTransformFile.h"
#include "itkFiducialCandidateDetector.h"
#include "itkResampleIntoRobotFrameImageFilter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

namespace
{
using ImageType = itk::CurveFiducialImageType;
using DetectorType = itk::FiducialCandidateDetector<ImageType>;
using Modality = itk::CurveFiducialPhantomGenerator::Modality;

/** Targets within 60 mm of the paper frame's axis, along its length (device frame). */
std::vector<cfr::Vector3>
Targets()
{
  std::vector<cfr::Vector3> targets;
  for (double z = 0; z <= cfr::FiducialPattern::PaperLength + 1e-9; z += cfr::FiducialPattern::PaperLength / 4)
  {
    targets.emplace_back(0, 0, z);
    for (double rho : { 30.0, 60.0 })
    {
      for (int k = 0; k < 6; ++k)
      {
        targets.emplace_back(rho * std::cos(k * M_PI / 3), rho * std::sin(k * M_PI / 3), z);
      }
    }
  }
  return targets;
}

/** Mean squared TRE over the targets of an estimated image_from_device. */
double
MeanSquaredTRE(const cfr::RigidTransform & truth, const cfr::RigidTransform & estimate,
               const std::vector<cfr::Vector3> & targets)
{
  double sum = 0;
  for (const cfr::Vector3 & x : targets)
  {
    sum += (truth(x) - estimate(x)).squaredNorm();
  }
  return sum / targets.size();
}

struct Outcome
{
  bool                                          ok = false;
  double                                        msTRE = 0; // mean squared
  double                                        msPredicted = 0;
  itk::CurveFiducialRegistrationFilter::Pointer registration;
};

Outcome
Register(const ImageType * image, const cfr::FiducialPattern & pattern, const cfr::RigidTransform & imageFromDevice)
{
  auto detector = DetectorType::New();
  detector->SetInput(image);
  detector->SetPattern(pattern);
  Outcome out;
  out.registration = itk::CurveFiducialRegistrationFilter::New();
  out.registration->SetCandidates(detector->GetOutput());
  out.registration->SetPattern(pattern);
  cfr::SolverOptions options;
  options.targets = Targets();
  out.registration->SetSolverOptions(options);
  try
  {
    out.registration->Update();
  }
  catch (const itk::ExceptionObject & e)
  {
    std::cout << "registration failed: " << e.GetDescription() << "\n";
    return out;
  }
  const cfr::PoseResult & r = out.registration->GetResult();
  // Ambiguous still outputs the best pose; the TRE judges it.
  out.ok = r.Succeeded() || r.status == cfr::PoseStatus::Ambiguous;
  out.msTRE = MeanSquaredTRE(imageFromDevice, out.registration->GetImageFromDevice(), options.targets);
  for (double p : r.predictedTRE)
  {
    out.msPredicted += p * p / r.predictedTRE.size();
  }
  return out;
}

/** Several random poses (tilt up to 20°, any roll) of the paper's frame; the RMS TRE. */
double
EndToEnd(Modality modality, const cfr::Vector3 & spacing, const std::array<unsigned, 3> & size, int poses,
         unsigned seed, double * rmsPredicted = nullptr)
{
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  std::mt19937_64            rng(seed);
  double                     sum = 0, predicted = 0;
  for (int i = 0; i < poses; ++i)
  {
    auto phantom = itk::CurveFiducialPhantomGenerator::New();
    phantom->SetPattern(pattern);
    const cfr::RigidTransform imageFromDevice = itk::testing::RandomPose(rng, 20 * M_PI / 180);
    phantom->SetImageFromDevice(imageFromDevice);
    phantom->SetModality(modality);
    phantom->SetSize(size);
    phantom->SetSpacing(spacing);
    phantom->SetTissue(true);
    phantom->SetSeed(seed + 17 * i);
    // An oblique grid: the scanner's axes are not the patient's.
    phantom->SetDirection(Eigen::AngleAxisd(0.1 * i, cfr::Vector3(1, 1, 0).normalized()).toRotationMatrix());
    ImageType::Pointer image = phantom->Generate();
    const Outcome      o = Register(image, pattern, imageFromDevice);
    EXPECT_TRUE(o.ok) << "pose " << i << ": " << (o.registration ? o.registration->GetResult().message : "");
    std::cout << "  pose " << i << ": TRE " << std::sqrt(o.msTRE) << " mm, predicted " << std::sqrt(o.msPredicted)
              << " mm, RMS residual " << o.registration->GetResult().rmsResidual << " mm ("
              << cfr::ToString(o.registration->GetResult().status) << ")\n";
    sum += o.msTRE;
    predicted += o.msPredicted;
  }
  if (rmsPredicted)
  {
    *rmsPredicted = std::sqrt(predicted / poses);
  }
  return std::sqrt(sum / poses);
}
} // namespace

TEST(CurveFiducialRegistration, CTPhantomWithDistractorsRegistersToATenthOfAMillimetre)
{
  double       predicted = 0;
  const double tre = EndToEnd(Modality::CT, cfr::Vector3(0.5, 0.5, 1.0), { 176, 176, 84 }, 3, 101, &predicted);
  std::cout << "CT 0.5 x 0.5 x 1 mm, 20 HU: RMS TRE " << tre << " mm (predicted " << predicted << " mm)\n";
  EXPECT_LE(tre, 0.10);
}

TEST(CurveFiducialRegistration, MRPhantomRegistersToAThirdOfAMillimetre)
{
  double       predicted = 0;
  const double tre = EndToEnd(Modality::MR, cfr::Vector3(0.7, 0.7, 2.4), { 128, 128, 36 }, 3, 202, &predicted);
  std::cout << "MR 0.7 x 0.7 x 2.4 mm, 5% noise: RMS TRE " << tre << " mm (predicted " << predicted << " mm)\n";
  EXPECT_LE(tre, 0.30);
}

TEST(CurveFiducialRegistration, SingleObliqueSliceRegistersAndPredictsItsError)
{
  const cfr::FiducialPattern             pattern = cfr::FiducialPattern::Paper();
  std::mt19937_64                        rng(303);
  std::uniform_real_distribution<double> U(0, 1);
  double                                 sum = 0, predicted = 0;
  int                                    registered = 0, underHalf = 0;
  const int                              poses = 24;
  for (int i = 0; i < poses; ++i)
  {
    auto                phantom = itk::CurveFiducialPhantomGenerator::New();
    cfr::RigidTransform imageFromDevice;
    const double        roll = U(rng), azimuth = U(rng), tilt = U(rng); // gcc's order of the arguments
    imageFromDevice.R = itk::testing::TiltRoll(20 * M_PI / 180 * tilt, 2 * M_PI * azimuth, 2 * M_PI * roll);
    phantom->SetPattern(pattern);
    phantom->SetImageFromDevice(imageFromDevice);
    phantom->SetModality(Modality::MR);
    phantom->SetSize({ 112, 112, 1 });
    phantom->SetSpacing(cfr::Vector3(0.7, 0.7, 3.0));
    phantom->SetDirection(Eigen::AngleAxisd(0.5, cfr::Vector3(0.2, 1, 0).normalized()).toRotationMatrix());
    phantom->SetCenterOnDevice(false);
    // The slice through a random point of the device's length.
    const cfr::Vector3 through = imageFromDevice(cfr::Vector3(0, 0, 20 + 35 * U(rng)));
    const cfr::Matrix3 D = phantom->GetDirection();
    phantom->SetOrigin(through - D * cfr::Vector3(0.7 * 55.5, 0.7 * 55.5, 0));
    phantom->SetSeed(1000 + i);
    ImageType::Pointer image = phantom->Generate();
    const Outcome      o = Register(image, pattern, imageFromDevice);
    if (o.registration->GetResult().status == cfr::PoseStatus::Failed ||
        o.registration->GetResult().status == cfr::PoseStatus::UnderDetermined)
    {
      continue;
    }
    ++registered;
    ASSERT_FALSE(o.registration->GetResult().predictedTRE.empty()) << "a predicted TRE must be reported";
    underHalf += o.msPredicted < 0.25 * o.msTRE;
    std::cout << "  slice " << i << ": TRE " << std::sqrt(o.msTRE) << " mm, predicted " << std::sqrt(o.msPredicted)
              << " mm (" << cfr::ToString(o.registration->GetResult().status) << ")\n";
    sum += o.msTRE;
    predicted += o.msPredicted;
  }
  ASSERT_GE(registered, poses - 1);
  const double observed = std::sqrt(sum / registered), expected = std::sqrt(predicted / registered);
  std::cout << "single oblique MR slice: RMS TRE " << observed << " mm, predicted " << expected << " mm\n";
  // σ is estimated from 4 degrees of freedom: the predicted TRE carries the Student-t predictive
  // factor √2, so that it is rarely far below the error, and exceeds it on average.
  EXPECT_GE(expected / observed, 0.8);
  EXPECT_LE(expected / observed, 2.2);
  EXPECT_LE(underHalf, 2) << "slices whose predicted TRE is below half their error";
}

TEST(CurveFiducialRegistration, ResamplingIntoRobotCoordinatesPutsTheFiducialsOnThePattern)
{
  // The registration filter's transform, given to ResampleImageFilter as it is, must bring
  // every fiducial onto its pattern position in robot coordinates: this pins the direction.
  const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  auto                       phantom = itk::CurveFiducialPhantomGenerator::New();
  cfr::RigidTransform        imageFromDevice;
  imageFromDevice.R = itk::testing::TiltRoll(0.3, 2.5, 0.7);
  imageFromDevice.b = cfr::Vector3(-20, 35, 110);
  phantom->SetPattern(pattern);
  phantom->SetImageFromDevice(imageFromDevice);
  phantom->SetSize({ 150, 150, 70 });
  phantom->SetSpacing(cfr::Vector3(0.6, 0.6, 1.2));
  phantom->SetNoiseSigma(5);
  phantom->SetDirection(Eigen::AngleAxisd(0.3, cfr::Vector3(0, 1, 1).normalized()).toRotationMatrix());
  ImageType::Pointer image = phantom->Generate();

  // A calibration: the robot frame is the device frame moved and turned.
  cfr::RigidTransform robotFromDevice;
  robotFromDevice.R = Eigen::AngleAxisd(0.8, cfr::Vector3(1, 0, 1).normalized()).toRotationMatrix();
  robotFromDevice.b = cfr::Vector3(100, -50, 20);

  cfr::RigidTransform imageFromRobot = imageFromDevice * robotFromDevice.Inverse();
  {
    auto detector = DetectorType::New();
    detector->SetInput(image);
    detector->SetPattern(pattern);
    auto registration = itk::CurveFiducialRegistrationFilter::New();
    registration->SetCandidates(detector->GetOutput());
    registration->SetPattern(pattern);
    registration->SetRobotFromDevice(robotFromDevice);
    registration->Update();
    ASSERT_TRUE(registration->GetResult().Succeeded()) << registration->GetResult().message;
    imageFromRobot = registration->GetImageFromRobot();
    // The decorated output is that transform, and its inverse is robot_from_image.
    const auto *          t = registration->GetTransform();
    itk::Point<double, 3> x;
    x[0] = 1;
    x[1] = 2;
    x[2] = 3;
    const auto         y = t->TransformPoint(x);
    const cfr::Vector3 expected = imageFromRobot(cfr::Vector3(1, 2, 3));
    for (unsigned i = 0; i < 3; ++i)
    {
      EXPECT_NEAR(y[i], expected[i], 1e-9);
    }
    const auto back = registration->GetInverseTransform()->TransformPoint(y);
    for (unsigned i = 0; i < 3; ++i)
    {
      EXPECT_NEAR(back[i], x[i], 1e-9);
    }
  }
  ImageType::Pointer robot =
    itk::ResampleIntoRobotFrame<ImageType>(image,
                                           itk::MakeRigidTransform(imageFromRobot),
                                           0.5,
                                           -1000,
                                           itk::ResampleIntoRobotFrameImageFilterEnums::GridAxes::Robot);
  // The output grid covers the input: its eight corners map inside the robot-frame grid.
  EXPECT_TRUE(itk::testing::CornersOutside<ImageType>(image, robot, imageFromRobot.Inverse()).empty());
  // Each fiducial, at points along its length inside the input, is centred on its pattern
  // position: the intensity-weighted centroid of the bright voxels around it, in the plane
  // ⟂ to the curve, is within one voxel of it.
  int checked = 0;
  for (std::size_t f = 0; f < pattern.size(); ++f)
  {
    const cfr::FiducialCurve & c = pattern.Curve(f);
    for (int k = 1; k < 6; ++k)
    {
      const double         s = c.GetS0() + (c.GetS1() - c.GetS0()) * k / 6.0;
      const cfr::Vector3   xDevice = c.Position(s);
      const cfr::Vector3   xRobot = robotFromDevice(xDevice);
      const cfr::Vector3   xImage = imageFromDevice(xDevice);
      ImageType::PointType pi;
      for (unsigned d = 0; d < 3; ++d)
      {
        pi[d] = xImage[d];
      }
      itk::ContinuousIndex<double, 3> ii;
      image->TransformPhysicalPointToContinuousIndex(pi, ii);
      const auto size = image->GetLargestPossibleRegion().GetSize();
      bool       inside = true;
      for (unsigned d = 0; d < 3; ++d)
      {
        inside = inside && ii[d] > 4 && ii[d] < size[d] - 5;
      }
      if (!inside)
      {
        continue;
      }
      const cfr::Vector3 t = (robotFromDevice.R * c.Tangent(s)).normalized();
      const cfr::Vector3 a = t.unitOrthogonal(), b = t.cross(a);
      cfr::Vector3       sum = cfr::Vector3::Zero();
      double             weight = 0;
      for (double i = -4; i <= 4; i += 0.25)
      {
        for (double j = -4; j <= 4; j += 0.25)
        {
          const cfr::Vector3   q = xRobot + i * a + j * b;
          ImageType::PointType p;
          for (unsigned d = 0; d < 3; ++d)
          {
            p[d] = q[d];
          }
          itk::ContinuousIndex<double, 3> ri;
          if (!robot->TransformPhysicalPointToContinuousIndex(p, ri))
          {
            continue;
          }
          ImageType::IndexType index;
          index.CopyWithRound(ri);
          const double w = std::max(0.0, double(robot->GetPixel(index)) - 500.0); // marker 1000, plastic 120
          sum += w * q;
          weight += w;
        }
      }
      ASSERT_GT(weight, 0) << "fiducial " << f << " at s = " << s << ": nothing bright where the pattern puts it";
      EXPECT_LT((sum / weight - xRobot).norm(), 0.5) << "fiducial " << f << " at s = " << s;
      ++checked;
    }
  }
  EXPECT_GE(checked, 10);
}

// The real Z-frame MR image (shared/data/zframe), its candidates and a registration filter on them.
class RealZFrame : public ::testing::Test
{
protected:
  void
  SetUp() override
  {
    const std::string path = std::string(CFR_SHARED_DIR) + "/data/zframe/CoverTemplateMasked.nrrd";
    if (!std::filesystem::exists(path))
    {
      GTEST_SKIP() << "no " << path;
    }
    detector->SetInput(itk::ReadCurveFiducialImage(path));
    detector->SetPattern(pattern);
    registration->SetCandidates(detector->GetOutput());
    registration->SetPattern(pattern);
  }

  const cfr::FiducialPattern                    pattern = cfr::FiducialPattern::ZFrame();
  DetectorType::Pointer                         detector = DetectorType::New();
  itk::CurveFiducialRegistrationFilter::Pointer registration = itk::CurveFiducialRegistrationFilter::New();
};

TEST_F(RealZFrame, GivesSmallPerSliceResiduals)
{
  registration->Update();
  const cfr::PoseResult & r = registration->GetResult();
  std::cout << "z001: " << cfr::ToString(r.status) << " (" << r.message << "), RMS residual " << r.rmsResidual
            << " mm, noise " << r.noiseSigma << " mm\n";
  // z001 maps onto itself under a 180° turn about its y axis: an image cannot tell the two
  // poses apart, so without a hint about which way the frame faces the answer is Ambiguous.
  EXPECT_TRUE(r.status == cfr::PoseStatus::Converged || r.status == cfr::PoseStatus::Ambiguous) << r.message;
  int used = 0;
  for (const cfr::SliceResult & s : r.slices)
  {
    if (!s.used)
    {
      continue;
    }
    ++used;
    std::cout << "  slice " << s.index << ": " << s.pointsUsed << " rods, RMS residual " << s.rmsResidual << " mm:";
    for (std::size_t i = 0; i < s.residuals.size(); ++i)
    {
      const auto & c = detector->GetOutput()->GetSlices()[s.index].candidates[i];
      std::cout << " rod" << s.labels[i] + 1 << " " << s.residuals[i] << " (area " << c.area << ", round "
                << c.roundness << ")";
    }
    std::cout << "\n";
    EXPECT_EQ(s.pointsUsed, 7) << "slice " << s.index;
    // Slice 5, the first with data, shows the rods smaller and less round than the others
    // (about 60% of their area): they are cut there, and it fits less well.
    EXPECT_LT(s.rmsResidual, s.index == 5 ? 1.0 : 0.5) << "slice " << s.index;
  }
  EXPECT_EQ(used, 7);
  EXPECT_LT(r.rmsResidual, 0.6);
  std::cout << "  image_from_device:\n" << registration->GetImageFromDevice().Matrix() << "\n";
}

TEST_F(RealZFrame, AnOrientationHintResolvesTheSymmetry)
{
  for (const double sense : { 1.0, -1.0 })
  {
    // The frame's +z toward superior (+z in LPS), then toward inferior.
    registration->SetOrientationHint(cfr::Vector3::UnitZ(), sense * cfr::Vector3::UnitZ());
    registration->Update();
    const cfr::PoseResult & r = registration->GetResult();
    EXPECT_EQ(r.status, cfr::PoseStatus::Converged) << r.message;
    const cfr::Vector3 axis = registration->GetImageFromDevice().R * cfr::Vector3::UnitZ();
    EXPECT_GT(sense * axis.z(), 0.9) << "device +z in the image: " << axis.transpose();
    EXPECT_LT(r.rmsResidual, 0.6) << r.message;
    int used = 0;
    for (const cfr::SliceResult & s : r.slices)
    {
      used += s.used ? s.pointsUsed : 0;
    }
    EXPECT_EQ(used, 49);
  }
}

// The ZFrame module's own result on this image, as its Slicer test publishes it
// (SlicerZFrameRegistration, ZFrameRegistrationWithROITest.groundTruthMatrix): the output
// transform node's TransformFromParent, that is frame_from_RAS, the frame's axes as they are.
TEST_F(RealZFrame, AgreesWithTheZFrameModulesPublishedResult)
{
  cfr::Matrix4 moduleFrameFromRas;
  moduleFrameFromRas << 0.9999315859310454, 0.009689047677719153, -0.006549676681617225, 5.971096704891779,
    -0.009774406649458021, 0.9998660159742193, -0.013128544923338871, -18.918600331582244, 0.006421595844729844,
    0.013191666276940213, 0.999892377445857, 102.1792443094631, 0, 0, 0, 1;
  const cfr::RigidTransform moduleRasFromFrame = cfr::RigidTransform::FromMatrix(moduleFrameFromRas).Inverse();

  // The ZFrame module's convention: the frame's +z toward the patient's head.
  registration->SetOrientationHint(cfr::Vector3::UnitZ(), cfr::Vector3::UnitZ());
  registration->Update();
  ASSERT_EQ(registration->GetResult().status, cfr::PoseStatus::Converged) << registration->GetResult().message;
  cfr::RigidTransform rasFromLps;
  rasFromLps.R = cfr::Vector3(-1, -1, 1).asDiagonal();
  const cfr::RigidTransform rasFromFrame = rasFromLps * registration->GetImageFromDevice();

  const cfr::Matrix3 dR = moduleRasFromFrame.R.transpose() * rasFromFrame.R;
  const double       degrees = std::acos(std::clamp((dR.trace() - 1) / 2, -1.0, 1.0)) * 180 / M_PI;
  double             worstCorner = 0;
  for (int k = 0; k < 8; ++k)
  {
    const cfr::Vector3 corner(k & 1 ? 30 : -30, k & 2 ? 30 : -30, k & 4 ? 30 : -30);
    worstCorner = std::max(worstCorner, (rasFromFrame(corner) - moduleRasFromFrame(corner)).norm());
  }
  const double atCentre = (rasFromFrame.b - moduleRasFromFrame.b).norm();
  std::cout << "z001 against the ZFrame module: " << degrees << " deg, " << atCentre << " mm at the centre, "
            << worstCorner << " mm at the worst corner of the frame's cube\n";
  // Two detectors and two fits on the same seven slices differ by 0.81 deg and 0.64 mm at
  // the frame's centre (1.03 mm at its worst corner); a half turn would be 180 deg and 60 mm off.
  EXPECT_LT(degrees, 1.0);
  EXPECT_LT(atCentre, 1.0);
  EXPECT_LT(worstCorner, 1.5);
}
