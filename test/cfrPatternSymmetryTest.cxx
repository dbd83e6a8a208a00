/*=========================================================================
 *  Tests of the patterns' symmetry groups and of the per-fiducial tube diameter.
 *=========================================================================*/
#include "cfrFiducialPattern.h"
#include "cfrPatternFile.h"
#include "cfrPatternSymmetry.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace cfr
{
namespace
{
// The rotation axis of a motion that is not the identity (unit, sign as Eigen gives it).
Vector3
AxisOf(const RigidTransform & m)
{
  return Eigen::AngleAxisd(m.R).axis();
}

// Every element maps the pattern onto itself: each fiducial's samples onto its image's.
void
ExpectMapsOntoItself(const FiducialPattern & p, const PatternSymmetry & g)
{
  ASSERT_EQ(g.permutation.size(), p.size());
  std::vector<int> sorted = g.permutation;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < p.size(); ++i)
  {
    EXPECT_EQ(sorted[i], static_cast<int>(i)) << "a permutation of the fiducials";
    const FiducialCurve & from = p.Curve(i);
    const FiducialCurve & to = p.Curve(g.permutation[i]);
    for (double t = 0; t <= 1; t += 0.1)
    {
      const double  u = g.reversed[i] ? 1 - t : t;
      const Vector3 x = g.motion(from.Position(from.GetS0() + t * (from.GetS1() - from.GetS0())));
      EXPECT_LT((x - to.Position(to.GetS0() + u * (to.GetS1() - to.GetS0()))).norm(), 0.25 * p.TubeDiameter(i));
    }
  }
}

TEST(PatternSymmetry, EachBuiltInsGroup)
{
  const std::map<std::string, std::size_t> expected{ { "paper", 1 },         { "zframe-z001", 2 }, { "zframe-z003", 2 },
                                                     { "nlocalizer-3n", 1 }, { "leksell-g", 1 },   { "brw", 6 } };
  ASSERT_EQ(expected.size(), FiducialPattern::BuiltInNames().size());
  for (const std::string & name : FiducialPattern::BuiltInNames())
  {
    const FiducialPattern                p = FiducialPattern::BuiltIn(name);
    const std::vector<PatternSymmetry> & group = p.Symmetries();
    ASSERT_EQ(group.size(), expected.at(name)) << name;
    EXPECT_LT(RotationAngleDegrees(group.front().motion), 1e-6) << name << ": the identity first";
    for (const PatternSymmetry & g : group)
    {
      ExpectMapsOntoItself(p, g);
    }
  }
}

TEST(PatternSymmetry, ZFramesTurnHalfAboutY)
{
  for (const char * name : { "zframe-z001", "zframe-z003" })
  {
    const PatternSymmetry g = FiducialPattern::BuiltIn(name).Symmetries()[1];
    EXPECT_NEAR(RotationAngleDegrees(g.motion), 180, 1e-6) << name;
    EXPECT_NEAR(std::abs(AxisOf(g.motion).y()), 1, 1e-6) << name;
    EXPECT_LT(g.motion.b.norm(), 1e-6) << name << ": about the configuration's origin";
    EXPECT_LT(g.deviation, 1e-6) << name;
  }
  // z001's rods 1..7 run round the cube: the half turn maps rod i onto rod 8 - i.
  const PatternSymmetry z = FiducialPattern::ZFrame().Symmetries()[1];
  for (int i = 0; i < 7; ++i)
  {
    EXPECT_EQ(z.permutation[i], 6 - i);
  }
}

TEST(PatternSymmetry, BRWHasThreeTurnsAndThreeFlips)
{
  const FiducialPattern                p = FiducialPattern::BRW();
  const std::vector<PatternSymmetry> & group = p.Symmetries();
  ASSERT_EQ(group.size(), 6u);
  int turns = 0, flips = 0;
  for (std::size_t k = 1; k < group.size(); ++k)
  {
    const RigidTransform & m = group[k].motion;
    const double           angle = RotationAngleDegrees(m);
    const Vector3          axis = AxisOf(m);
    // The reference's corners (±70, ±121.25) sit 0.0064 mm off a regular hexagon's (70√3 = 121.2436):
    // the motions map the rods within a few hundredths of a millimetre, far inside half a millimetre.
    EXPECT_LT(group[k].deviation, 0.05);
    if (std::abs(angle - 120) < 0.01)
    {
      ++turns;
      EXPECT_NEAR(std::abs(axis.z()), 1, 1e-4) << "turns about the frame's z axis";
      EXPECT_LT(std::hypot(m.b.x(), m.b.y()), 0.02) << "about the axis through the hexagon's centre";
      EXPECT_NEAR(m.b.z(), 0, 0.02);
    }
    else if (std::abs(angle - 180) < 0.01)
    {
      ++flips;
      EXPECT_NEAR(axis.z(), 0, 1e-4) << "half turns about horizontal axes";
      EXPECT_NEAR((m.R * Vector3(0, 0, 8.5) + m.b).z(), 8.5, 0.02) << "through the plates' mid-height";
    }
  }
  EXPECT_EQ(turns, 2);
  EXPECT_EQ(flips, 3);
  // A turn carries localizer 3's plate onto another: the image cannot tell them apart.
  const int diagonal3 = p.IndexOf("localizer3-diagonal");
  for (std::size_t k = 1; k < group.size(); ++k)
  {
    if (std::abs(RotationAngleDegrees(group[k].motion) - 120) < 0.01)
    {
      const std::string & image = p.GetFiducials()[group[k].permutation[diagonal3]].name;
      EXPECT_TRUE(image == "localizer1-diagonal" || image == "localizer2-diagonal") << image;
    }
  }
}

// z001 with one rod thicker: no motion keeps the tubes, so the half turn is not a symmetry.
TEST(PatternSymmetry, AThickerRodBreaksZ001sHalfTurn)
{
  std::string       text = PatternToJson(FiducialPattern::ZFrame());
  const std::string rod = "\"name\":\"rod1\",";
  ASSERT_NE(text.find(rod), std::string::npos);
  text.insert(text.find(rod) + rod.size(), "\"tube_diameter_mm\":9,");
  const FiducialPattern thick = ParsePattern(text, "thick-rod1");
  EXPECT_EQ(thick.TubeDiameter(0), 9);
  EXPECT_EQ(thick.TubeDiameter(1), 6);
  EXPECT_EQ(thick.GetFiducials()[0].tubeDiameter, 9);
  ASSERT_EQ(thick.Symmetries().size(), 1u);
  EXPECT_EQ(FiducialPattern::ZFrame().Symmetries().size(), 2u);
  // Both rods at the half turn's ends thicker: the symmetry holds again.
  const std::string rod7 = "\"name\":\"rod7\",";
  text.insert(text.find(rod7) + rod7.size(), "\"tube_diameter_mm\":9,");
  EXPECT_EQ(ParsePattern(text, "thick-rods-1-and-7").Symmetries().size(), 2u);
  // The diameter round-trips; one left out is the pattern's.
  const FiducialPattern again = ParsePattern(PatternToJson(thick), "again");
  EXPECT_EQ(again.TubeDiameter(0), 9);
  EXPECT_EQ(again.GetFiducials()[1].tubeDiameter, 0);
}

TEST(PatternSymmetry, PerFiducialDiameterIsChecked)
{
  std::string       text = PatternToJson(FiducialPattern::ZFrame());
  const std::string rod = "\"name\":\"rod2\",";
  text.insert(text.find(rod) + rod.size(), "\"tube_diameter_mm\":0,");
  try
  {
    ParsePattern(text, "zero.json");
    FAIL() << "a zero tube diameter was accepted";
  }
  catch (const PatternError & e)
  {
    EXPECT_NE(std::string(e.what()).find("zero.json: fiducials[1].tube_diameter_mm: must be positive"),
              std::string::npos)
      << e.what();
  }
}

TEST(PatternSymmetry, CopiesShareTheGroupAndANearSymmetryIsNone)
{
  const FiducialPattern p = FiducialPattern::Paper();
  const FiducialPattern copy = p;
  EXPECT_EQ(&p.Symmetries(), &copy.Symmetries());
  // The paper frame's half turn carries helix 2 near 4 and 3 near 5, 3 mm apart at the ends: not a symmetry.
  EXPECT_EQ(copy.Symmetries().size(), 1u);
}

} // namespace
} // namespace cfr
