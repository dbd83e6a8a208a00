/*=========================================================================
 *  Tests of the tools' parameter table: the parser, the SlicerExecutionModel XML and the
 *  return parameters, as 3D Slicer reads and writes them.
 *=========================================================================*/
#include "cfrCommandLine.h"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>
#include <sys/stat.h>

namespace cfr
{
namespace cli
{
namespace
{
ParameterTable
SampleTable()
{
  ParameterTable t;
  t.executable = "Sample";
  t.title = "Sample";
  t.category = "Testing";
  t.description = "A table with one row of each kind.";
  t.AddGroup("Input", "Inputs.");
  Parameter p = { "count", "count", 'n', ParameterType::Integer, "", "Count", "An integer with a lower bound only." };
  p.defaultValue = "3";
  p.hasMinimum = true;
  p.minimum = 0;
  t.Add(p);
  p = { "scale", "scale", 0, ParameterType::Float, "", "Scale", "A float with both bounds." };
  p.defaultValue = "0.5";
  p.hasMinimum = p.hasMaximum = true;
  p.minimum = 0;
  p.maximum = 10;
  p.step = 0.05;
  t.Add(p);
  t.Add({ "box", "roi", 0, ParameterType::Region, "", "Box", "A region." });
  t.Add({ "quiet", "quiet", 0, ParameterType::Boolean, "", "Quiet", "A switch." });
  t.AddGroup("Results", "What the run found.");
  t.Add({ "status", "", 0, ParameterType::String, "output", "Status", "The outcome." });
  t.Add({ "pointsUsed", "", 0, ParameterType::Integer, "output", "Points used", "How many." });
  t.Add({ "rms", "", 0, ParameterType::Float, "output", "RMS", "The residual." });
  t.Add({ "tre", "", 0, ParameterType::FloatVector, "output", "TRE", "Per target." });
  t.Add({ "ok", "", 0, ParameterType::Boolean, "output", "OK", "Whether it worked." });
  return t;
}

Arguments
Parse(const ParameterTable & t, std::vector<std::string> tokens)
{
  std::vector<const char *> argv = { "Sample" };
  for (const std::string & s : tokens)
  {
    argv.push_back(s.c_str());
  }
  return t.Parse(int(argv.size()), argv.data());
}

int
RunSample(const ParameterTable & t, std::vector<std::string> tokens,
          const std::function<int(const Arguments &, ReturnValues &)> & body)
{
  std::vector<const char *> argv = { "Sample" };
  for (const std::string & s : tokens)
  {
    argv.push_back(s.c_str());
  }
  return RunTool(t, int(argv.size()), argv.data(), body);
}

std::string
Slurp(const std::string & path)
{
  std::ifstream      in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Reads a return parameter file as SlicerExecutionModel's ModuleDescription::ReadParameterFile
// does: key before the first '=', value after it, both trimmed.
std::map<std::string, std::string>
ReadLikeSlicer(const std::string & path)
{
  std::map<std::string, std::string> values;
  std::ifstream                      in(path);
  std::string                        line;
  const auto                         trim = [](std::string s) {
    const auto a = s.find_first_not_of(" \t\r\n");
    const auto b = s.find_last_not_of(" \t\r\n");
    return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
  };
  while (std::getline(in, line))
  {
    const auto eq = line.find('=');
    if (eq != std::string::npos)
    {
      values[trim(line.substr(0, eq))] = trim(line.substr(eq + 1));
    }
  }
  return values;
}

std::string
Temp(const std::string & name)
{
  return std::string(CFR_TEST_TEMP) + "/" + name;
}

TEST(CommandLine, EveryIntegerTheXmlWritesReadsAsAnInteger)
{
  const std::string xml = SampleTable().Xml();
  // Slicer reads an <integer>'s default and constraints with QString::toInt: digits only.
  const std::regex integerBlock("<integer>([\\s\\S]*?)</integer>");
  const std::regex number("<(default|minimum|maximum|step)>([^<]*)<");
  int              checked = 0;
  for (auto b = std::sregex_iterator(xml.begin(), xml.end(), integerBlock); b != std::sregex_iterator(); ++b)
  {
    const std::string body = (*b)[1];
    for (auto n = std::sregex_iterator(body.begin(), body.end(), number); n != std::sregex_iterator(); ++n)
    {
      EXPECT_TRUE(std::regex_match((*n)[2].str(), std::regex("-?[0-9]+"))) << (*n)[0];
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4); // count's default, minimum, maximum, step
  EXPECT_NE(xml.find("<maximum>21474836</maximum>"), std::string::npos) << "an open integer end is Slicer's own range";
  // Floats without exponents, with the digits the table gave.
  EXPECT_NE(xml.find("<step>0.05</step>"), std::string::npos);
  EXPECT_EQ(xml.find("e+"), std::string::npos);
  EXPECT_EQ(xml.find("e-"), std::string::npos);
}

TEST(CommandLine, TheParserKeepsTheBoundsTheXmlStates)
{
  const ParameterTable t = SampleTable();
  EXPECT_NO_THROW(Parse(t, { "--count", "21474836" }));
  EXPECT_THROW(Parse(t, { "--count", "21474837" }), ToolError);
  EXPECT_THROW(Parse(t, { "--count", "-1" }), ToolError);
  EXPECT_THROW(Parse(t, { "--count", "99999999999999999999" }), ToolError);
  EXPECT_THROW(Parse(t, { "--count", "3.5" }), ToolError);
  EXPECT_THROW(Parse(t, { "--scale", "10.01" }), ToolError);
  EXPECT_EQ(Parse(t, { "--count", "7" }).GetInt("count"), 7);
}

TEST(CommandLine, RowsSlicerWouldMisreadAreRefusedWhenTheTableIsBuilt)
{
  ParameterTable t;
  t.AddGroup("G", "g");
  Parameter p = { "seed", "seed", 0, ParameterType::Integer, "", "Seed", "d" };
  p.defaultValue = "1e6";
  EXPECT_THROW(t.Add(p), std::logic_error);
  p.defaultValue = "1";
  p.hasMaximum = true;
  p.maximum = 2.5;
  EXPECT_THROW(t.Add(p), std::logic_error);
  p.maximum = 1e12;
  EXPECT_THROW(t.Add(p), std::logic_error);
  p.maximum = 0;
  EXPECT_THROW(t.Add(p), std::logic_error) << "the default is above the maximum";
  Parameter f = { "f", "f", 0, ParameterType::Float, "", "F", "d" };
  f.defaultValue = "fast";
  EXPECT_THROW(t.Add(f), std::logic_error);
  EXPECT_THROW(t.Add({ "noflag", "", 0, ParameterType::String, "", "No flag", "an input without a flag" }),
               std::logic_error);
  EXPECT_THROW(t.Add({ "image", "", 0, ParameterType::Image, "output", "Image", "a bulk output needs a flag" }),
               std::logic_error);
  EXPECT_NO_THROW(t.Add({ "r1", "", 0, ParameterType::String, "output", "R1", "a return parameter" }));
  EXPECT_NO_THROW(
    t.Add({ "r2", "", 0, ParameterType::String, "output", "R2", "another one: empty flags are not duplicates" }));
}

TEST(CommandLine, AReturnParameterIsInTheXmlWithoutFlagsAndNotOnTheCommandLine)
{
  const ParameterTable t = SampleTable();
  const std::string    xml = t.Xml();
  const std::regex     statusBlock("<string>\\s*<name>status</name>([\\s\\S]*?)</string>");
  std::smatch          m;
  ASSERT_TRUE(std::regex_search(xml, m, statusBlock));
  EXPECT_EQ(m[1].str().find("flag>"), std::string::npos);
  EXPECT_NE(m[1].str().find("<channel>output</channel>"), std::string::npos);
  // A boolean return parameter has no made-up default.
  ASSERT_TRUE(std::regex_search(xml, m, std::regex("<boolean>\\s*<name>ok</name>([\\s\\S]*?)</boolean>")));
  EXPECT_EQ(m[1].str().find("<default>"), std::string::npos);
  EXPECT_THROW(Parse(t, { "--status", "x" }), ToolError);
  const std::string usage = t.Usage();
  EXPECT_NE(usage.find("Return parameters"), std::string::npos);
  EXPECT_NE(usage.find("  pointsUsed "), std::string::npos);
  EXPECT_EQ(usage.find("--status"), std::string::npos);
}

TEST(CommandLine, RegionsAreSixNumbersOrARotatedSlicerBox)
{
  const ParameterTable t = SampleTable();
  const OrientedBox    plain = Parse(t, { "--roi", "1,2,3,4,5,6" }).GetRegion("box");
  EXPECT_TRUE(plain.IsAxisAligned());
  EXPECT_EQ(plain.radius, Vector3(4, 5, 6));
  // A quarter turn about z, as Slicer writes it: rows of the axes matrix.
  const OrientedBox rotated = Parse(t, { "--roi=1,2,3,4,5,6,0,-1,0,1,0,0,0,0,1" }).GetRegion("box");
  EXPECT_LT((rotated.axes.col(0) - Vector3(0, 1, 0)).norm(), 1e-15);
  EXPECT_LT((rotated.axes.col(1) - Vector3(-1, 0, 0)).norm(), 1e-15);
  // Half-widths 4 along y and 5 along x now: the other way round from the unrotated box.
  EXPECT_TRUE(rotated.Contains(Vector3(1, 2 + 3.9, 3)));
  EXPECT_FALSE(rotated.Contains(Vector3(1, 2 + 4.5, 3)));
  EXPECT_TRUE(rotated.Contains(Vector3(1 + 4.5, 2, 3)));
  EXPECT_FALSE(plain.Contains(Vector3(1 + 4.5, 2, 3)));
  for (const std::string bad : { "1,2,3,4,5",
                                 "1,2,3,4,5,6,7",
                                 "1,2,3,4,0,6",
                                 "1,2,3,4,5,6,1,0,0,0,1,0,0,0,3",
                                 "1,2,3,4,5,6,1,0,0,1,0,0,0,0,1",
                                 "1,2,3,4,5,6,0,0,0,0,0,0,0,0,0,0" })
  {
    try
    {
      Parse(t, { "--roi", bad });
      ADD_FAILURE() << "accepted --roi " << bad;
    }
    catch (const ToolError & e)
    {
      EXPECT_EQ(e.GetCode(), ExitBadArguments);
      EXPECT_NE(std::string(e.what()).find("--roi"), std::string::npos) << e.what();
    }
  }
}

TEST(CommandLine, SlicersOwnFlagsAreTakenAndCountedApart)
{
  const ParameterTable t = SampleTable();
  const Arguments      a = Parse(t, { "--returnparameterfile", "/tmp/x.params", "--processinformationaddress", "0x1" });
  EXPECT_EQ(a.returnParameterFile, "/tmp/x.params");
  EXPECT_EQ(a.count, 0);
  EXPECT_EQ(a.tokens, 4);
  EXPECT_EQ(Parse(t, { "--returnparameterfile=/tmp/y.params" }).returnParameterFile, "/tmp/y.params");
  EXPECT_EQ(Parse(t, {}).tokens, 0);
  EXPECT_THROW(Parse(t, { "--returnparameterfile" }), ToolError);
  EXPECT_THROW(Parse(t, { "--returnparameterfile=" }), ToolError);
  EXPECT_THROW(Parse(t, { "--" }), ToolError);
}

TEST(CommandLine, ReturnValuesAreTypedAndOneLineEach)
{
  const ParameterTable t = SampleTable();
  ReturnValues         v(t);
  v.SetString("status", "Converged\nwell");
  v.SetInteger("pointsUsed", 42);
  v.SetFloat("rms", 0.1);
  v.SetFloats("tre", { 0.25, std::nan("") });
  EXPECT_THROW(v.SetFloat("pointsUsed", 1.0), std::logic_error);
  EXPECT_THROW(v.SetString("count", "3"), std::logic_error) << "an input is not a return parameter";
  EXPECT_THROW(v.SetString("nothing", "3"), std::logic_error);
  EXPECT_EQ(v.Text(), "status = Converged well\npointsUsed = 42\nrms = 0.1\ntre = 0.25,nan\nok = \n");
}

TEST(CommandLine, RunToolWritesTheReturnParameterFileAsSlicerReadsIt)
{
  const ParameterTable t = SampleTable();
  const std::string    file = Temp("sample.params");
  std::remove(file.c_str());
  const int code =
    RunSample(t, { "--count", "5", "--returnparameterfile", file }, [](const Arguments & a, ReturnValues & v) {
      v.SetString("status", "converged");
      v.SetInteger("pointsUsed", a.GetInt("count"));
      v.SetFloat("rms", 0.123456789);
      v.SetBoolean("ok", true);
      return 0;
    });
  EXPECT_EQ(code, 0);
  const auto values = ReadLikeSlicer(file);
  EXPECT_EQ(values.at("status"), "converged");
  EXPECT_EQ(values.at("pointsUsed"), "5");
  EXPECT_EQ(std::stod(values.at("rms")), 0.123456789);
  EXPECT_EQ(values.at("ok"), "true");
  EXPECT_EQ(values.at("tre"), "") << "not set: written empty so an earlier run's value is cleared";
}

TEST(CommandLine, AFailedRunStillReturnsWhatItKnew)
{
  const ParameterTable t = SampleTable();
  const std::string    file = Temp("failed.params");
  std::remove(file.c_str());
  const int code = RunSample(t, { "--returnparameterfile", file }, [](const Arguments &, ReturnValues & v) -> int {
    v.SetString("status", "ambiguous");
    throw ToolError(ExitRegistrationAmbiguous, "two poses");
  });
  EXPECT_EQ(code, ExitRegistrationAmbiguous);
  EXPECT_EQ(ReadLikeSlicer(file).at("status"), "ambiguous");
}

TEST(CommandLine, AReturnParameterFileThatCannotBeWrittenIsAnOutputError)
{
  const ParameterTable t = SampleTable();
  const auto           body = [](const Arguments &, ReturnValues & v) {
    v.SetString("status", "converged");
    return 0;
  };
  EXPECT_EQ(RunSample(t, { "--returnparameterfile", Temp("no/such/dir/x.params") }, body), ExitOutputFailed);
  // A failure already reported keeps its own code.
  EXPECT_EQ(RunSample(t,
                      { "--returnparameterfile", Temp("no/such/dir/x.params") },
                      [](const Arguments &, ReturnValues &) -> int { throw ToolError(ExitNoFiducials, "none"); }),
            ExitNoFiducials);
  // Without the flag nothing is written, and a bad argument writes nothing either.
  EXPECT_EQ(RunSample(t, {}, body), 0);
  const std::string file = Temp("bad-argument.params");
  std::remove(file.c_str());
  EXPECT_EQ(RunSample(t, { "--count", "x", "--returnparameterfile", file }, body), ExitBadArguments);
  struct stat st;
  EXPECT_NE(stat(file.c_str(), &st), 0);
}

} // namespace
} // namespace cli
} // namespace cfr
