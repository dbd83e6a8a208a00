/*=========================================================================
 *  CurveFiducialRegistration — tests.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrEnumNames.h"
#include "cfrPoseSolver.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace
{
enum class Colour
{
  Red,
  Green,
  Blue,
  Infrared
};
constexpr cfr::EnumNames<Colour, 4> ColourNames{
  { { Colour::Red, "red" }, { Colour::Green, "green" }, { Colour::Blue, "blue" }, { Colour::Red, "rouge" } }
};
} // namespace

TEST(EnumNames, EachValueHasItsFirstNameAndEveryNameItsValue)
{
  EXPECT_STREQ(cfr::NameOf(ColourNames, Colour::Red), "red");
  EXPECT_STREQ(cfr::NameOf(ColourNames, Colour::Blue), "blue");
  EXPECT_STREQ(cfr::NameOf(ColourNames, Colour::Infrared, "none"), "none");
  EXPECT_EQ(cfr::ValueOf(ColourNames, "rouge"), Colour::Red);
  EXPECT_EQ(cfr::ValueOf(ColourNames, "green"), Colour::Green);
  EXPECT_FALSE(cfr::ValueOf(ColourNames, "Green").has_value()); // names are exact
  EXPECT_FALSE(cfr::ValueOf(ColourNames, "").has_value());
  EXPECT_EQ(cfr::NamesOf(ColourNames), "red, green or blue"); // the alias is not listed
  EXPECT_EQ(cfr::NamesOf(ColourNames, " and "), "red, green and blue");
}

TEST(EnumNames, TheSolverEnumerationsReadBackTheirNames)
{
  for (const cfr::Algorithm a : { cfr::Algorithm::Robust, cfr::Algorithm::PaperDistance, cfr::Algorithm::PaperJoint })
  {
    EXPECT_EQ(cfr::AlgorithmFromString(cfr::ToString(a)), a);
  }
  EXPECT_EQ(cfr::AlgorithmFromString("joint"), cfr::Algorithm::PaperJoint);
  EXPECT_STREQ(cfr::ToString(cfr::PoseStatus::PatternMismatch), "does-not-fit");
  EXPECT_STREQ(cfr::ToString(cfr::PoseStatus::BudgetSpent), "budget-spent");
  try
  {
    cfr::AlgorithmFromString("ransac");
    FAIL() << "an unknown algorithm was accepted";
  }
  catch (const std::invalid_argument & e)
  {
    EXPECT_NE(std::string(e.what()).find("choose robust, paper1 or paper2"), std::string::npos) << e.what();
  }
}
