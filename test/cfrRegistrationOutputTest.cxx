/*=========================================================================
 *  Tests of the registration tool's outputs as one list: an output registered in it, and
 *  nowhere else, gets its parameters, is checked before the work, written with the others
 *  (committed with them, or none) and reported.
 *=========================================================================*/
#include "cfrFileOutputs.h"
#include "cfrToolTestUtilities.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace cfr
{
namespace cli
{
namespace
{
using tooltest::ReadText;

std::string
Work(const std::string & name)
{
  return tooltest::FreshWorkFolder("RegistrationOutput", name);
}

/** A trivial output: the RMS residual as a line of text (--summaryText); with --summaryRefuse it
 * fails after its file is begun, as a full disk would. */
class SummaryTextOutput : public RegistrationOutput
{
public:
  SummaryTextOutput()
  {
    m_Role.group = "Summary";
    m_Role.groupDescription = "A line of text.";
    m_Role.noun = "the summary";
  }
  void
  AddParameters(ParameterTable & table) const override
  {
    Parameter p = { "summaryText", "summaryText", 0, ParameterType::File, "output", "Summary", "The RMS as text." };
    p.fileExtensions = ".txt";
    table.Add(p);
    table.Add({ "summaryRefuse", "summaryRefuse", 0, ParameterType::Boolean, "", "Refuse", "Fail to write it." });
  }
  void
  Read(const Arguments & args, const RunInputs &) override
  {
    m_Path = args.GetString("summaryText");
    m_Refuse = args.GetBool("summaryRefuse");
  }
  bool
  IsRequested() const override
  {
    return !m_Path.empty();
  }
  std::vector<File>
  Files() const override
  {
    return IsRequested() ? std::vector<File>{ { "--summaryText", m_Path, { ".txt" } } } : std::vector<File>{};
  }
  void
  Write(Outcome & outcome, OutputFiles & files) const override
  {
    std::ofstream(files.Temporary(m_Path)) << "rms " << outcome.result.rmsResidual << " mm\n";
    if (m_Refuse)
    {
      throw std::runtime_error("the summary is refused");
    }
    outcome.context.outputs.emplace_back("summary_text", m_Path);
  }

private:
  std::string m_Path;
  bool        m_Refuse = false;
};

RegistrationOutputs
WithSummary(RegistrationOutputs outputs)
{
  outputs.Add(std::make_unique<SummaryTextOutput>());
  return outputs;
}

// A tool's exit code for `tokens`: the registration tool with the summary output added to its list.
int
RunTokens(const std::string & tool, std::vector<std::string> tokens)
{
  return tooltest::RunTool(tool, std::move(tokens), WithSummary(StandardRegistrationOutputs()));
}

int
Register(const std::vector<std::string> & tokens)
{
  return RunTokens("CurveFiducialRegistration", tokens);
}

// The phantom's exact crossings with 0.1 mm noise, as tools/points.sh makes them.
std::string
PhantomPoints(const std::string & dir)
{
  const std::string points = dir + "/points.csv";
  EXPECT_EQ(RunTokens("CurveFiducialPhantom",
                      { "--output",
                        dir + "/ct.nrrd",
                        "--size",
                        "40,40,40",
                        "--spacing",
                        "2,2,2",
                        "--rotation",
                        "12,-4,200",
                        "--translation",
                        "2,-3,5",
                        "--truthPoints",
                        points,
                        "--pointsNoise",
                        "0.1",
                        "--progress",
                        "none" }),
            ExitSuccess);
  return points;
}

TEST(RegistrationOutput, AddsItsParametersInItsGroupAndItsFailuresToTheStatusList)
{
  const ParameterTable table = RegistrationParameters(WithSummary(StandardRegistrationOutputs()));
  const Parameter *    row = table.Find("summaryText");
  ASSERT_NE(row, nullptr);
  EXPECT_EQ(row->group, "Summary");
  EXPECT_NE(table.Usage().find("--summaryText"), std::string::npos);
  EXPECT_NE(table.Xml().find("<name>summaryText</name>"), std::string::npos);

  // The status's values end with the listed outputs' failures, each once.
  RegistrationOutputs files;
  files.Add(MakeTransformFileOutput());
  files.Add(MakeReportOutput());
  const std::string few = RegistrationParameters(WithSummary(std::move(files))).Find("status")->description;
  EXPECT_NE(few.find("bad-arguments, output-failed."), std::string::npos) << few;
  EXPECT_EQ(few.find("robot-unreachable"), std::string::npos) << few;
  const std::string all = RegistrationParameters().Find("status")->description;
  EXPECT_NE(all.find("bad-arguments, output-failed, robot-unreachable, robot-send-failed."), std::string::npos) << all;
}

TEST(RegistrationOutput, IsCheckedBeforeTheWork)
{
  const std::string dir = Work("checked");
  // The points file does not exist: an output's refusal comes first (2, not 3 for the input).
  const std::string missing = dir + "/missing.csv";
  EXPECT_EQ(Register({ "--points", missing, "--summaryText", dir + "/s.doc" }), ExitBadArguments);
  EXPECT_EQ(Register({ "--points", missing, "--summaryText", dir + "/no/such/s.txt" }), ExitOutputFailed);
  std::ofstream(dir + "/input.txt") << "slice,x,y,z\n";
  EXPECT_EQ(Register({ "--points", dir + "/input.txt", "--summaryText", dir + "/input.txt" }), ExitBadArguments);
  EXPECT_EQ(ReadText(dir + "/input.txt"), "slice,x,y,z\n"); // the input is left as it was
  EXPECT_EQ(Register({ "--points", missing, "--summaryText", dir + "/s.txt" }), ExitUnreadableInput);
}

TEST(RegistrationOutput, IsWrittenWithTheOthersAndReported)
{
  const std::string dir = Work("written");
  const std::string points = PhantomPoints(dir);
  ASSERT_EQ(Register({ "--points",
                       points,
                       "--progress",
                       "none",
                       "--outputTransform",
                       dir + "/t.tfm",
                       "--report",
                       dir + "/r.json",
                       "--summaryText",
                       dir + "/s.txt",
                       "--returnparameterfile",
                       dir + "/returns.txt" }),
            ExitSuccess);
  EXPECT_TRUE(std::filesystem::exists(dir + "/t.tfm"));
  EXPECT_EQ(ReadText(dir + "/s.txt").rfind("rms ", 0), 0u);
  // The report lists it among the outputs: it is written after the files it records.
  EXPECT_NE(ReadText(dir + "/r.json").find("\"summary_text\": \"" + dir + "/s.txt\""), std::string::npos);
  EXPECT_NE(ReadText(dir + "/returns.txt").find("status = converged"), std::string::npos);
}

TEST(RegistrationOutput, ThatFailsLeavesNoOutputAndItsExitCode)
{
  const std::string dir = Work("failed");
  const std::string points = PhantomPoints(dir);
  std::filesystem::create_directories(dir + "/out");
  EXPECT_EQ(Register({ "--points",
                       points,
                       "--progress",
                       "none",
                       "--outputTransform",
                       dir + "/out/t.tfm",
                       "--report",
                       dir + "/out/r.json",
                       "--summaryText",
                       dir + "/out/s.txt",
                       "--summaryRefuse",
                       "--returnparameterfile",
                       dir + "/returns.txt" }),
            ExitOutputFailed);
  EXPECT_TRUE(std::filesystem::is_empty(dir + "/out")); // none committed, no temporary left
  const std::string returns = ReadText(dir + "/returns.txt");
  EXPECT_NE(returns.find("status = output-failed"), std::string::npos) << returns;
  EXPECT_NE(returns.find("message = cannot write the outputs: the summary is refused"), std::string::npos) << returns;
}

} // namespace
} // namespace cli
} // namespace cfr
