/*=========================================================================
 *  CurveFiducialRegistration — tests of the registration report.
 *=========================================================================*/
#include "cfrRegistrationReport.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <random>

using namespace cfr;

namespace
{
struct Solved
{
  FiducialPattern               pattern = FiducialPattern::Paper();
  RigidTransform                deviceFromImage;
  std::vector<SliceObservation> slices;
  PoseResult                    result;
};

Solved
Solve()
{
  Solved s;
  s.deviceFromImage.R = RotationFromVector({ 0.2, 0.1, -1.0 });
  s.deviceFromImage.b = { 1, 2, 35 };
  for (double z : { -20.0, -5.0, 10.0 })
  {
    s.slices.push_back(
      cfr::testing::SimulateSlice(s.pattern, s.deviceFromImage, ImagePlane::FromNormal({ 0, 0, z }, { 0, 0.1, 1 })));
  }
  SolverOptions options;
  options.algorithm = Algorithm::PaperJoint;
  options.start = StartingPoint::MidLengthHorn;
  s.result = SolvePose(s.pattern, s.slices, options);
  return s;
}
} // namespace

TEST(RegistrationReport, MatricesAreTheSolvedPoseInBothDirections)
{
  Solved s = Solve();
  ASSERT_TRUE(s.result.Succeeded()) << s.result.message;
  RegistrationContext context;
  context.input = "points.csv";
  context.inputKind = "points";
  context.hasRobotFromDevice = true;
  context.robotFromDevice.R = RotationFromVector({ 0, 0, 0.5 });
  context.robotFromDevice.b = { 100, 0, 0 };
  context.targets = { { 0, 0, 0 }, { 5, 5, 5 } };
  context.outputs = { { "transform", "out.tfm" } };
  const nlohmann::json j = nlohmann::json::parse(RegistrationReportToJson(s.pattern, s.slices, s.result, context));
  EXPECT_EQ(j["schema"], RegistrationReportSchema);
  EXPECT_EQ(j["status"], "converged");
  EXPECT_EQ(j["pattern"]["name"], "paper");
  EXPECT_EQ(j["algorithm"]["name"], "paper2");
  EXPECT_EQ(j["algorithm"]["iterations"], s.result.iterations);
  const auto matrix = [&](const char * key) {
    Matrix4 m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        m(r, c) = j[key][r][c].get<double>();
    return m;
  };
  EXPECT_LT((matrix("device_from_image") - s.deviceFromImage.Matrix()).norm(), 1e-6);
  EXPECT_LT((matrix("image_from_device") * matrix("device_from_image") - Matrix4::Identity()).norm(), 1e-9);
  EXPECT_LT((matrix("robot_from_device") - context.robotFromDevice.Matrix()).norm(), 1e-12);
  // image_from_robot = image_from_device ∘ device_from_robot: a robot point lands where its device point is imaged.
  const Vector3         robotPoint(3, 4, 5);
  const Eigen::Vector4d image = matrix("image_from_robot") * robotPoint.homogeneous();
  EXPECT_LT((s.deviceFromImage.Inverse()(context.robotFromDevice.Inverse()(robotPoint)) - image.head<3>()).norm(),
            1e-6);
  ASSERT_EQ(j["slices"].size(), 3u);
  EXPECT_EQ(j["slices"][0]["points_found"], 5);
  EXPECT_EQ(j["slices"][0]["points_used"], 5);
  EXPECT_EQ(j["slices"][0]["labels"][1], "helix2");
  EXPECT_EQ(j["points_used"], 15);
  // The paper's algorithms give no covariance: the TRE is null, not a made-up number.
  ASSERT_EQ(j["predicted_tre_mm"].size(), 2u);
  EXPECT_TRUE(j["predicted_tre_mm"][0].is_null());
  EXPECT_EQ(j["outputs"]["transform"], "out.tfm");
  const std::string summary = RegistrationSummary(s.pattern, s.slices, s.result, context);
  EXPECT_NE(summary.find("converged (paper2"), std::string::npos);
  EXPECT_NE(summary.find("3 of 3 used, 15 of 15 points"), std::string::npos);
}

TEST(RegistrationReport, PredictedTargetErrorFollowsTheCovariance)
{
  PoseResult r;
  EXPECT_TRUE(std::isnan(PredictTargetError(r, { 1, 2, 3 })));
  r.hasCovariance = true;
  r.covariance.setZero();
  r.covariance.bottomRightCorner<3, 3>() = 0.04 * Matrix3::Identity(); // 0.2 mm per axis of translation
  EXPECT_NEAR(PredictTargetError(r, { 50, 0, 0 }), std::sqrt(3 * 0.04), 1e-12);
  r.covariance(2, 2) = 1e-6; // 1 mrad about z moves a point 100 mm off the axis by 0.1 mm
  EXPECT_NEAR(PredictTargetError(r, { 100, 0, 0 }), std::sqrt(3 * 0.04 + 0.01), 1e-12);
  EXPECT_NEAR(PredictTargetError(r, { 0, 0, 100 }), std::sqrt(3 * 0.04), 1e-12);
  // Against a Monte Carlo of the perturbation itself.
  std::mt19937_64                  rng(7);
  std::normal_distribution<double> g;
  r.covariance = Matrix6::Identity() * 1e-4;
  const Vector3 x(30, -20, 60);
  double        sum = 0;
  const int     n = 20000;
  for (int i = 0; i < n; ++i)
  {
    const std::array<double, 3> a = cfr::testing::Draws<3>(g, rng), c = cfr::testing::Draws<3>(g, rng);
    const Vector3               theta = 0.01 * Vector3(a[0], a[1], a[2]), t = 0.01 * Vector3(c[0], c[1], c[2]);
    sum += (RotationFromVector(theta) * x + t - x).squaredNorm();
  }
  EXPECT_NEAR(PredictTargetError(r, x), std::sqrt(sum / n), 0.02 * std::sqrt(sum / n));
}

TEST(RegistrationReport, FailureHasNoMatrices)
{
  PoseResult r;
  r.status = PoseStatus::Failed;
  r.message = "no pose";
  const nlohmann::json j = nlohmann::json::parse(RegistrationReportToJson(FiducialPattern::Paper(), {}, r, {}));
  EXPECT_EQ(j["status"], "failed");
  EXPECT_FALSE(j["success"].get<bool>());
  EXPECT_TRUE(j["device_from_image"].is_null());
  EXPECT_TRUE(j["rms_residual_mm"].is_null());
}
