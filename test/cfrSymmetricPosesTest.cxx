/*=========================================================================
 *  Every pose a pattern's symmetry turns is reported, and hints choose among them.
 *=========================================================================*/
#include "cfrOrientationChoice.h"
#include "cfrPoseSolver.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace cfr
{
namespace
{
using namespace cfr::testing;

constexpr double Pi = 3.14159265358979323846;

// Whether two poses place every fiducial's midpoint within `mm` of each other.
bool
Alike(const FiducialPattern & p, const RigidTransform & a, const RigidTransform & b, double mm)
{
  for (std::size_t i = 0; i < p.size(); ++i)
  {
    const Vector3 x = p.Curve(i).Position(p.Curve(i).MidParameter());
    if ((a.Inverse()(x) - b.Inverse()(x)).norm() > mm)
    {
      return false;
    }
  }
  return true;
}

// A stack of 10 slices 3 mm apart cutting every fiducial, tilt up to 20°, 0.1 mm noise.
std::vector<SliceObservation>
Stack(const FiducialPattern & p, std::mt19937_64 & rng, double z0, double z1, RigidTransform & truth)
{
  const SlicePose pose = RandomFullCut(p, rng, 20 * Pi / 180, z0, z1);
  truth = pose.deviceFromImage;
  return Observe(p, truth, SliceStack(pose.plane, 10, 3.0), 0.1, rng);
}

// The hint that the truth meets: `deviceAxis` faces where the truth turns it.
OrientationHint
TrueHint(const RigidTransform & truth, const Vector3 & deviceAxis)
{
  return { deviceAxis, truth.R.transpose() * deviceAxis };
}

// Each of the group's turns of the truth is one of the reported poses, and each reported pose one of them.
void
ExpectEveryTurn(const FiducialPattern & p, const RigidTransform & truth, const PoseResult & r)
{
  std::vector<RigidTransform> poses{ r.deviceFromImage };
  poses.insert(poses.end(), r.alternatives.begin(), r.alternatives.end());
  ASSERT_EQ(poses.size(), p.Symmetries().size()) << r.message;
  for (const PatternSymmetry & g : p.Symmetries())
  {
    const RigidTransform turned = g.motion * truth;
    EXPECT_EQ(
      std::count_if(poses.begin(), poses.end(), [&](const RigidTransform & x) { return Alike(p, x, turned, 1.0); }), 1);
  }
}

TEST(SymmetricPoses, BRWReportsAllSixAndNeedsTwoHints)
{
  const FiducialPattern p = FiducialPattern::BRW();
  std::mt19937_64       rng(11);
  for (int trial = 0; trial < 8; ++trial)
  {
    RigidTransform                      truth;
    const std::vector<SliceObservation> slices = Stack(p, rng, -60, 80, truth);
    const PoseResult                    r = SolvePose(p, slices);
    ASSERT_EQ(r.status, PoseStatus::Ambiguous) << trial << ": " << r.message;
    ExpectEveryTurn(p, truth, r);
    for (const AlternativePose & a : r.alternativeFits)
    {
      EXPECT_EQ(a.pointsUsed, 90);
      EXPECT_LT(a.rmsResidual, 0.3);
    }
    // The axis alone leaves the three turns about it.
    const PoseResult axisOnly = ChooseOrientation(p, slices, r, { TrueHint(truth, Vector3::UnitZ()) });
    EXPECT_EQ(axisOnly.status, PoseStatus::Ambiguous);
    EXPECT_NE(axisOnly.message.find("3 of the 6 poses face the given direction"), std::string::npos)
      << axisOnly.message;
    // A plate's facing alone leaves that plate and its flip.
    const OrientationHint plate = TrueHint(truth, Vector3(0, -1, 0)); // localizer 3's side
    EXPECT_EQ(ChooseOrientation(p, slices, r, { plate }).status, PoseStatus::Ambiguous);
    // Both: the truth, refined.
    const PoseResult chosen = ChooseOrientation(p, slices, r, { TrueHint(truth, Vector3::UnitZ()), plate });
    ASSERT_EQ(chosen.status, PoseStatus::Converged) << chosen.message;
    EXPECT_TRUE(Alike(p, chosen.deviceFromImage, truth, 0.3)) << trial;
    EXPECT_TRUE(chosen.alternatives.empty());
  }
}

TEST(SymmetricPoses, ZFrameReportsItsHalfTurnAndOneHintDecides)
{
  const FiducialPattern p = FiducialPattern::ZFrame();
  std::mt19937_64       rng(12);
  for (int trial = 0; trial < 6; ++trial)
  {
    RigidTransform                      truth;
    const std::vector<SliceObservation> slices = Stack(p, rng, -12, 12, truth);
    const PoseResult                    r = SolvePose(p, slices);
    ASSERT_EQ(r.status, PoseStatus::Ambiguous) << trial << ": " << r.message;
    ExpectEveryTurn(p, truth, r);
    const PoseResult chosen = ChooseOrientation(p, slices, r, { TrueHint(truth, Vector3::UnitZ()) });
    ASSERT_EQ(chosen.status, PoseStatus::Converged) << chosen.message;
    EXPECT_TRUE(Alike(p, chosen.deviceFromImage, truth, 0.3));
  }
}

TEST(SymmetricPoses, AHintNoPoseMeetsSaysSo)
{
  const FiducialPattern p = FiducialPattern::BRW();
  std::mt19937_64       rng(13);
  RigidTransform        truth;
  const auto            slices = Stack(p, rng, -60, 80, truth);
  const PoseResult      r = SolvePose(p, slices);
  ASSERT_EQ(r.status, PoseStatus::Ambiguous);
  // +z and -z facing the same way: no pose meets both.
  const OrientationHint up = TrueHint(truth, Vector3::UnitZ());
  const PoseResult none = ChooseOrientation(p, slices, r, { up, OrientationHint{ -up.deviceAxis, up.imageDirection } });
  EXPECT_EQ(none.status, PoseStatus::Ambiguous);
  EXPECT_NE(none.message.find("0 of the 6 poses"), std::string::npos) << none.message;
  EXPECT_NE(none.message.find("is the direction given right?"), std::string::npos) << none.message;
}

TEST(SymmetricPoses, FacingHintsByFiducialOrAxis)
{
  const FiducialPattern p = FiducialPattern::BRW();
  const OrientationHint h = FacingHint(p, "localizer3-diagonal=anterior");
  EXPECT_LT((h.deviceAxis.normalized() - Vector3(0, -1, 0)).norm(), 1e-12);
  EXPECT_EQ(h.imageDirection, -Vector3::UnitY()); // anterior is -y in LPS
  const OrientationHint left = FacingHint(p, "localizer1-diagonal=posterior");
  EXPECT_NEAR(left.deviceAxis.normalized().dot(Vector3(-std::sqrt(3.0) / 2, 0.5, 0)), 1, 1e-3);
  EXPECT_EQ(FacingHint(p, "-y=posterior").deviceAxis, -Vector3::UnitY());
  EXPECT_EQ(FacingHint(p, "x=right").imageDirection, -Vector3::UnitX());
  const auto refused = [&](const std::string & text, const std::string & what) {
    try
    {
      FacingHint(p, text);
      ADD_FAILURE() << text << " was accepted";
    }
    catch (const std::invalid_argument & e)
    {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  refused("localizer3-diagonal", "is not <fiducial>=<direction>");
  refused("rod1=anterior", "\"rod1\" is no fiducial of pattern \"brw\"");
  refused("rod1=anterior", "localizer1-a, localizer1-diagonal, localizer1-c, localizer2-a");
  refused("localizer1-a=up", "unknown direction \"up\"");
}

} // namespace
} // namespace cfr
