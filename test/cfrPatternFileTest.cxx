/*=========================================================================
 *  Tests of the pattern file: good files, and each kind of bad file.
 *=========================================================================*/
#include "cfrPatternFile.h"

#include <gtest/gtest.h>

#include <fstream>

namespace cfr
{
namespace
{
const std::string Line =
  R"({"name": "l", "type": "line", "point": [25, 0, 0], "direction": [0, 0, 1], "range": [0, 75]})";
const std::string Segment = R"({"name": "seg", "type": "line", "from": [0, 25, 0], "to": [0, 25, 75]})";
const std::string Helix =
  R"({"name": "h", "type": "helix", "center": [0, 0, 0], "axis": [0, 0, 1], "reference": [1, 0, 0],
  "radius": 25, "axial_pitch": 11.9, "angular_rate": 0.16, "phase_deg": 70, "handedness": "left", "range": [0, 6.28]})";

std::string
Pattern(const std::string & fiducials, const std::string & extra = "")
{
  return R"({"format": "curve-fiducial-pattern", "version": 1, "name": "t", "tube_diameter_mm": 3,)" + extra +
         R"( "fiducials": [)" + fiducials + "]}";
}

// The message of the PatternError that parsing `text` throws, or "" if it parses.
std::string
Refusal(const std::string & text)
{
  try
  {
    ParsePattern(text, "test.json");
  }
  catch (const PatternError & e)
  {
    return e.what();
  }
  return "";
}

void
ExpectRefused(const std::string & text, const std::string & field, const std::string & fault)
{
  const std::string m = Refusal(text);
  ASSERT_FALSE(m.empty()) << "accepted: " << text;
  EXPECT_EQ(m.rfind("test.json", 0), 0u) << "names the file: " << m;
  EXPECT_NE(m.find(field), std::string::npos) << "names " << field << ": " << m;
  EXPECT_NE(m.find(fault), std::string::npos) << "says " << fault << ": " << m;
}

void
ExpectSamePattern(const FiducialPattern & a, const FiducialPattern & b)
{
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.GetName(), b.GetName());
  EXPECT_EQ(a.GetTubeDiameter(), b.GetTubeDiameter());
  for (std::size_t i = 0; i < a.size(); ++i)
  {
    EXPECT_EQ(a.GetFiducials()[i].name, b.GetFiducials()[i].name);
    const FiducialCurve &ca = a.Curve(i), &cb = b.Curve(i);
    EXPECT_EQ(ca.GetKind(), cb.GetKind());
    for (double t = 0; t <= 1; t += 0.125)
    {
      const double s = ca.GetS0() + t * (ca.GetS1() - ca.GetS0());
      EXPECT_EQ(ca.Position(s), cb.Position(s)) << "bit-exact round trip, fiducial " << i;
    }
  }
}

TEST(PatternFile, BuiltInsRoundTripExactly)
{
  for (const std::string & name : FiducialPattern::BuiltInNames())
  {
    const FiducialPattern p = FiducialPattern::BuiltIn(name);
    ExpectSamePattern(p, ParsePattern(PatternToJson(p), name));
  }
}

TEST(PatternFile, WriteThenReadAFile)
{
  const std::string path = std::string(CFR_TEST_TEMP) + "/paper-roundtrip.json";
  WritePatternFile(FiducialPattern::Paper(), path);
  ExpectSamePattern(FiducialPattern::Paper(), ReadPatternFile(path));
  ExpectSamePattern(FiducialPattern::Paper(), LoadPattern(path));
}

TEST(PatternFile, ShippedExamplesMatchTheBuiltIns)
{
  // The documented example files are the built-in frames, so the documentation cannot drift.
  for (const std::string & name : FiducialPattern::BuiltInNames())
  {
    ExpectSamePattern(FiducialPattern::BuiltIn(name),
                      ReadPatternFile(std::string(CFR_SOURCE_DIR) + "/Examples/Patterns/" + name + ".json"));
  }
}

TEST(PatternFile, AllCurveFormsParse)
{
  const FiducialPattern p = ParsePattern(Pattern(Line + "," + Segment + "," + Helix), "t.json");
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p.Curve(1).GetS1(), 75.0);
  EXPECT_EQ(p.Curve(2).GetPhase(), 70 * 3.14159265358979323846 / 180);
  EXPECT_EQ(p.Curve(2).GetHandedness(), FiducialCurve::Handedness::Left);
}

TEST(PatternFile, RefusesSyntaxErrors)
{
  ExpectRefused(R"({"format": "curve-fiducial-pattern", )", "", "not valid JSON");
  ExpectRefused("[1, 2]", "", "must be a JSON object");
}

TEST(PatternFile, RefusesUnknownFields)
{
  ExpectRefused(Pattern(Line + "," + Segment + "," + Helix, R"( "colour": "red",)"), "colour", "unknown field");
  const std::string typo =
    R"({"name": "x", "type": "line", "point": [0,0,0], "direction": [0,0,1], "range": [0,1], "radus": 2})";
  ExpectRefused(Pattern(Line + "," + Segment + "," + typo), "fiducials[2].radus", "unknown field");
}

TEST(PatternFile, RefusesMissingFields)
{
  ExpectRefused(R"({"format": "curve-fiducial-pattern", "version": 1, "name": "t", "fiducials": []})",
                "tube_diameter_mm",
                "missing");
  const std::string noRadius =
    R"({"name": "h", "type": "helix", "center": [0,0,0], "axis": [0,0,1], "reference": [1,0,0],
    "axial_pitch": 1, "angular_rate": 0.1, "phase": 0, "handedness": "left", "range": [0, 1]})";
  ExpectRefused(Pattern(Line + "," + Segment + "," + noRadius), "fiducials[2].radius", "missing");
}

TEST(PatternFile, RefusesNonFiniteNumbers)
{
  const std::string huge =
    R"({"name": "x", "type": "line", "point": [1e999, 0, 0], "direction": [0, 0, 1], "range": [0, 1]})";
  ExpectRefused(
    Pattern(Line + "," + Segment + "," + huge), "fiducials[2].point", "out of range: it overflows a double");
  ExpectRefused(Pattern(Line + "," + Segment + "," + Helix).replace(Pattern("").find("3,"), 1, "1e400"),
                "tube_diameter_mm",
                "out of range");
}

TEST(PatternFile, RefusesNumbersNoFrameHas)
{
  // 1e308 is a finite double, but sums and products of it overflow: named as out of range.
  const std::string far =
    R"({"name": "x", "type": "line", "point": [1e308, 0, 0], "direction": [0, 0, 1], "range": [0, 1]})";
  ExpectRefused(Pattern(Line + "," + Segment + "," + far), "fiducials[2].point", "is out of range (1e+308)");
  // The three-fiducial pattern with one piece of the helix replaced.
  const auto withHelix = [](const std::string & from, const std::string & to) {
    std::string h = Helix;
    return Pattern(Line + "," + Segment + "," + h.replace(h.find(from), from.size(), to));
  };
  ExpectRefused(withHelix("\"radius\": 25", "\"radius\": 2e6"), "fiducials[2].radius", "out of range");
  ExpectRefused(withHelix("[0, 6.28]", "[0, -1e300]"), "fiducials[2].range", "out of range");
}

TEST(PatternFile, TinyDirectionsAreDirections)
{
  // Components far below 1e-154 underflow a plain norm; the direction is still exact.
  const std::string tiny =
    R"({"name": "x", "type": "line", "point": [0, 0, 0], "direction": [3e-300, 0, 4e-300], "range": [0, 1]})";
  const FiducialPattern p = ParsePattern(Pattern(Line + "," + Segment + "," + tiny), "test.json");
  EXPECT_NEAR(p.Curve(2).GetDirection().x(), 0.6, 1e-15);
  EXPECT_NEAR(p.Curve(2).GetDirection().z(), 0.8, 1e-15);
  std::string h = Helix;
  h.replace(h.find("[1, 0, 0]"), 9, "[1e-310, 0, 0]");
  EXPECT_NEAR(
    ParsePattern(Pattern(Line + "," + Segment + "," + h), "test.json").Curve(2).GetReference().x(), 1.0, 1e-15);
}

TEST(PatternFile, TextEncodings)
{
  const std::string good = Pattern(Line + "," + Segment + "," + Helix);
  // A UTF-8 byte-order mark, as editors on Windows write: accepted.
  EXPECT_EQ(ParsePattern("\xEF\xBB\xBF" + good, "test.json").size(), 3u);
  ExpectRefused("\xFF\xFE" + good, "", "UTF-16");
  std::string nul = good;
  nul.insert(nul.find("75]"), 1, '\0');
  ExpectRefused(nul, "", "NUL byte on line 1");
}

TEST(PatternFile, RefusesZeroLengthDirections)
{
  const std::string zero =
    R"({"name": "x", "type": "line", "point": [0, 0, 0], "direction": [0, 0, 0], "range": [0, 1]})";
  ExpectRefused(Pattern(Line + "," + Segment + "," + zero), "fiducials[2].direction", "zero-length");
  const std::string same = R"({"name": "x", "type": "line", "from": [1, 2, 3], "to": [1, 2, 3]})";
  ExpectRefused(Pattern(Line + "," + Segment + "," + same), "fiducials[2].to", "zero-length");
}

TEST(PatternFile, RefusesNonPositiveRadiusAndOtherBadValues)
{
  std::string h = Helix;
  ExpectRefused(Pattern(Line + "," + Segment + "," + h.replace(h.find("\"radius\": 25"), 12, "\"radius\": 0")),
                "fiducials[2].radius",
                "positive");
  h = Helix;
  ExpectRefused(Pattern(Line + "," + Segment + "," + h.replace(h.find("\"left\""), 6, "\"up\"")),
                "fiducials[2].handedness",
                "\"left\" or \"right\"");
  h = Helix;
  ExpectRefused(Pattern(Line + "," + Segment + "," + h.replace(h.find("[0, 6.28]"), 9, "[6.28, 0]")),
                "fiducials[2].range",
                "greater");
  ExpectRefused(Pattern(Line + "," + Segment), "", "at least 3 fiducials");
  ExpectRefused(Pattern(Line + "," + Segment + "," + Helix).replace(Pattern("").find("3,"), 1, "-1"),
                "tube_diameter_mm",
                "positive");
}

TEST(PatternFile, RefusesDuplicateNames)
{
  ExpectRefused(Pattern(Line + "," + Segment + "," + Line), "fiducials[2].name", "duplicate name \"l\"");
}

TEST(PatternFile, UnreadableFileAndUnknownNameAreNamed)
{
  const std::string path = std::string(CFR_TEST_TEMP) + "/does-not-exist.json";
  try
  {
    LoadPattern(path);
    FAIL();
  }
  catch (const PatternError & e)
  {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("paper"), std::string::npos) << "lists the built-ins";
  }
  EXPECT_THROW(ReadPatternFile(path), PatternError);
}

} // namespace
} // namespace cfr
