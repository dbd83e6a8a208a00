/*=========================================================================
 *  Tests of the registration tool's refusals, run in-process as a user would run it: each of
 *  exits 4, 5, 6 and 8 writes the report and the QC picture (never the transform), gives the
 *  status --help names, names the pattern file given and prints the summary; frameless images
 *  end "no frame found"; a pattern too large to search is refused before any work.
 *=========================================================================*/
#include "cfrToolTestUtilities.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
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
  return tooltest::FreshWorkFolder("RegistrationRefusal", name);
}

using Json = nlohmann::json;

const std::string ZFrameImage = std::string(CFR_SHARED_DIR) + "/data/zframe/CoverTemplateMasked.nrrd";

int
RunTokens(const std::string & tool, std::vector<std::string> tokens)
{
  return tooltest::RunTool(tool, std::move(tokens));
}

/** One run of the registration tool with every output asked for in `dir`: its exit code, what it
 * printed on standard output, and its return parameters. */
struct ToolRun
{
  int         code = -1;
  std::string printed, returns;
  Json        report;
};

ToolRun
Register(const std::string & dir, std::vector<std::string> tokens)
{
  const std::vector<std::string> outputs = {
    "--outputTransform", dir + "/t.tfm",          "--report",           dir + "/r.json", "--qcPicture",
    dir + "/qc.png",     "--returnparameterfile", dir + "/returns.txt", "--progress",    "none"
  };
  tokens.insert(tokens.end(), outputs.begin(), outputs.end());
  ToolRun run;
  testing::internal::CaptureStdout();
  run.code = RunTokens("CurveFiducialRegistration", tokens);
  run.printed = testing::internal::GetCapturedStdout();
  run.returns = ReadText(dir + "/returns.txt");
  if (std::filesystem::exists(dir + "/r.json"))
  {
    run.report = Json::parse(ReadText(dir + "/r.json"));
  }
  return run;
}

// What every refusal leaves: the report and the QC picture, no transform, the status --help names
// in the return parameters, the report and the summary; nothing left under a temporary name.
void
ExpectRefusal(const std::string & dir, const ToolRun & run, int code, const std::string & status)
{
  EXPECT_EQ(run.code, code) << run.returns;
  EXPECT_FALSE(std::filesystem::exists(dir + "/t.tfm")) << "a refusal wrote the transform";
  EXPECT_GT(std::filesystem::file_size(dir + "/qc.png"), 0u);
  ASSERT_TRUE(run.report.is_object()) << "no report";
  EXPECT_TRUE(run.report["image_from_robot"].is_null());
  EXPECT_FALSE(run.report["outputs"].contains("transform"));
  const Json & refusal = run.report["refusal"];
  ASSERT_TRUE(refusal.is_object());
  EXPECT_EQ(refusal["exit_code"], code);
  EXPECT_EQ(refusal["status"], status);
  EXPECT_FALSE(refusal["reason"].get<std::string>().empty());
  EXPECT_NE(run.returns.find("status = " + status + "\n"), std::string::npos) << run.returns;
  // The same summary lines as a success, with the refusal's status.
  EXPECT_NE(run.printed.find("CurveFiducialRegistration: "), std::string::npos) << run.printed;
  EXPECT_NE(run.printed.find("\n  slices    "), std::string::npos) << run.printed;
  EXPECT_NE(run.printed.find("refused   " + status + " (exit " + std::to_string(code) + ")"), std::string::npos)
    << run.printed;
  EXPECT_NE(run.printed.find("report            " + dir + "/r.json"), std::string::npos) << run.printed;
  for (const auto & entry : std::filesystem::directory_iterator(dir))
  {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
  const std::string help = RegistrationParameters().Find("status")->description;
  EXPECT_NE(help.find(status), std::string::npos) << "--help does not name " << status << ": " << help;
}

// The best pose of a refusal, with its residuals per fiducial and per slice.
void
ExpectBestPose(const ToolRun & run)
{
  const Json & best = run.report["refusal"]["best_pose"];
  ASSERT_TRUE(best.is_object()) << run.report["refusal"].dump();
  EXPECT_GT(best["points_used"].get<int>(), 0);
  EXPECT_EQ(best["device_from_image"].size(), 4u);
  int perFiducial = 0;
  for (const Json & f : best.at("fiducials"))
  {
    perFiducial += f["points_used"].get<int>();
  }
  EXPECT_EQ(perFiducial, best["points_used"].get<int>());
  int withResidual = 0;
  for (const Json & s : run.report["slices"])
  {
    withResidual += s["used"].get<bool>() && s["rms_residual_mm"].is_number();
  }
  EXPECT_GT(withResidual, 0);
}

TEST(RegistrationRefusal, DoesNotFitWritesTheReportAndTheQCPictureAndNamesThePatternFile)
{
  ASSERT_TRUE(std::filesystem::exists(ZFrameImage)) << ZFrameImage << ": the shared data must be beside the clone";
  const std::string dir = Work("does-not-fit");
  const std::string pattern = dir + "/our-frame.json";
  std::filesystem::copy_file(std::string(CFR_SOURCE_DIR) + "/Examples/Patterns/paper.json", pattern);
  const ToolRun run = Register(dir, { "--input", ZFrameImage, "--pattern", pattern });
  ExpectRefusal(dir, run, ExitRegistrationFailed, "does-not-fit");
  ExpectBestPose(run);
  const std::string message = run.returns.substr(run.returns.find("message = "));
  EXPECT_NE(message.find("--pattern " + pattern + " (pattern \"paper\")"), std::string::npos) << message;
  EXPECT_EQ(run.report["pattern"]["source"], pattern);
}

// Two points of a points file cannot fix a pose: exit 5 as under-determined (a points file is what
// the user measured as the frame, so not "no frame found" as an image of two blobs would be).
TEST(RegistrationRefusal, UnderDeterminedIsItsOwnStatus)
{
  const std::string dir = Work("under-determined");
  std::ofstream(dir + "/two.csv") << "slice,x,y,z,nx,ny,nz\n0,10,0,5,0,0,1\n0,-10,3,5,0,0,1\n";
  const ToolRun run = Register(dir, { "--points", dir + "/two.csv" });
  ExpectRefusal(dir, run, ExitRegistrationFailed, "under-determined");
  EXPECT_TRUE(run.report["refusal"]["best_pose"].is_null());
}

TEST(RegistrationRefusal, AmbiguousListsEveryPose)
{
  const std::string dir = Work("ambiguous");
  const ToolRun     run = Register(dir, { "--input", ZFrameImage, "--pattern", "zframe-z001" });
  ExpectRefusal(dir, run, ExitRegistrationAmbiguous, "ambiguous");
  ExpectBestPose(run);
  EXPECT_GE(run.report["alternatives"].size(), 2u);
  EXPECT_NE(run.returns.find("--pattern zframe-z001"), std::string::npos) << run.returns;
}

TEST(RegistrationRefusal, SearchSpentSaysWhatEndedIt)
{
  const std::string dir = Work("budget-spent");
  std::ofstream     points(dir + "/coplanar.csv");
  points << "slice,x,y,z\n";
  std::mt19937                           rng(3);
  std::uniform_real_distribution<double> u(-40, 40);
  for (int i = 0; i < 64; ++i)
  {
    points << "s0," << u(rng) << ',' << u(rng) << ",0\n"; // no tracks: nothing ends this search early
  }
  points.close();
  const ToolRun run = Register(dir, { "--points", dir + "/coplanar.csv", "--timeLimit", "0.2" });
  ExpectRefusal(dir, run, ExitSearchSpent, "budget-spent");
  EXPECT_EQ(run.report["refusal"]["search_end"], "time-limit");
  EXPECT_NE(run.report["refusal"]["search_spent"].get<std::string>().find("time limit"), std::string::npos);
}

TEST(RegistrationRefusal, NoCandidateIsNoFiducials)
{
  const std::string dir = Work("no-fiducials");
  ASSERT_EQ(RunTokens("CurveFiducialPhantom",
                      { "--outputVolume", dir + "/ct.nrrd", "--truthPoints", dir + "/p.csv", "--progress", "none" }),
            ExitSuccess);
  const ToolRun run = Register(dir, { "--points", dir + "/p.csv", "--roi", "500,500,500,5,5,5" });
  ExpectRefusal(dir, run, ExitNoFiducials, "no-fiducials");
  EXPECT_TRUE(run.report["refusal"]["best_pose"].is_null());
}

// Frameless CT and MR phantoms (tissue, bones, calcifications, air; no tubes) and a slab of the
// real Z-frame image that cuts no rod: "no frame found" (4) from the evidence, in seconds.
TEST(RegistrationRefusal, FramelessImagesAreNoFrameFound)
{
  const std::string dir = Work("frameless");
  for (const std::string modality : { "CT", "MR" })
  {
    const std::string image = dir + "/" + modality + ".nrrd";
    ASSERT_EQ(
      RunTokens("CurveFiducialPhantom",
                { "--modality", modality, "--noFiducials", "--tissue", "--outputVolume", image, "--progress", "none" }),
      ExitSuccess);
    for (const std::string pattern : { "paper", "zframe-z001", "leksell-g" })
    {
      const auto    start = std::chrono::steady_clock::now();
      const ToolRun run = Register(dir, { "--input", image, "--pattern", pattern });
      EXPECT_EQ(run.code, ExitNoFiducials) << modality << " " << pattern << ": " << run.returns;
      EXPECT_TRUE(run.returns.find("status = no-frame\n") != std::string::npos ||
                  run.returns.find("status = no-fiducials\n") != std::string::npos)
        << run.returns;
      EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30);
      EXPECT_FALSE(std::filesystem::exists(dir + "/t.tfm"));
      ASSERT_TRUE(run.report.is_object()) << modality << " " << pattern;
      EXPECT_EQ(run.report["refusal"]["exit_code"], ExitNoFiducials);
      EXPECT_FALSE(run.report["refusal"]["rule"].get<std::string>().empty()); // the rule the refusal applied
      std::filesystem::remove_all(dir + "/r.json");
      std::filesystem::remove_all(dir + "/qc.png");
    }
  }
  // The real Z-frame image's slices 12-19, above its rods, as a slab.
  const ToolRun run =
    Register(dir, { "--input", ZFrameImage, "--pattern", "zframe-z001", "--roi", "0,0,-85.5,200,200,9" });
  ExpectRefusal(dir, run, ExitNoFiducials, "no-fiducials");
}

// A pattern file of 10,000 fiducials is refused before any work (exit 2), naming the file and the
// limit, in well under a second: the search's steps grow as the square of the fiducials.
TEST(RegistrationRefusal, APatternTooLargeToSearchIsRefusedUpFront)
{
  const std::string dir = Work("large-pattern");
  const std::string pattern = dir + "/huge.json";
  {
    std::ofstream out(pattern);
    out << "{\"format\":\"curve-fiducial-pattern\",\"version\":1,\"name\":\"huge\",\"units\":\"mm\","
           "\"tube_diameter_mm\":3.0,\"fiducials\":[";
    for (int i = 0; i < 10000; ++i)
    {
      out << (i ? "," : "") << "{\"name\":\"rod" << i << "\",\"type\":\"line\",\"point\":[" << (i % 100) * 4 << ","
          << (i / 100) * 4 << ",0],\"direction\":[0," << (i % 7) * 0.1 << ",1],\"range\":[0,75]}";
    }
    out << "]}\n";
  }
  const std::string points = dir + "/p.csv";
  std::ofstream(points) << "slice,x,y,z\n0,0,0,0\n0,4,0,0\n0,0,4,0\n0,8,4,0\n";
  const auto    start = std::chrono::steady_clock::now();
  const ToolRun run = Register(dir, { "--points", points, "--pattern", pattern, "--timeLimit", "5" });
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5);
  EXPECT_EQ(run.code, ExitBadArguments);
  EXPECT_NE(run.returns.find("status = bad-arguments"), std::string::npos) << run.returns;
  EXPECT_NE(run.returns.find(pattern + ": 10000 fiducials, over the limit of 200"), std::string::npos) << run.returns;
  EXPECT_FALSE(std::filesystem::exists(dir + "/r.json")); // refused before the registration ran
}

// A 200-fiducial pattern (the largest taken) on 10 slices of 30 random points: weighing its
// pairs of fiducials for every triangle once took 13 s past a 1 s --timeLimit; the limit now
// ends every step of the search.
TEST(RegistrationRefusal, ALargePatternEndsWithinTheTimeLimit)
{
  const std::string dir = Work("time-limit");
  std::mt19937      rng(1);
  {
    std::uniform_real_distribution<double> tilt(-0.3, 0.3);
    std::ofstream                          out(dir + "/p200.json");
    out << "{\"format\":\"curve-fiducial-pattern\",\"version\":1,\"name\":\"many\",\"units\":\"mm\","
           "\"tube_diameter_mm\":3.0,\"fiducials\":[";
    for (int i = 0; i < 200; ++i)
    {
      out << (i ? "," : "") << "{\"name\":\"rod" << i << "\",\"type\":\"line\",\"point\":[" << (i % 20) * 6 << ","
          << (i / 20) * 6 << ",0],\"direction\":[" << tilt(rng) << "," << tilt(rng) << ",1],\"range\":[0,75]}";
    }
    out << "]}\n";
  }
  {
    std::uniform_real_distribution<double> u(0, 120), v(0, 60);
    std::ofstream                          out(dir + "/p.csv");
    out << "slice,x,y,z\n";
    for (int k = 0; k < 10; ++k)
    {
      for (int i = 0; i < 30; ++i)
      {
        out << k << ',' << u(rng) << ',' << v(rng) << ',' << 3 * k << "\n";
      }
    }
  }
  const auto    start = std::chrono::steady_clock::now();
  const ToolRun run =
    Register(dir, { "--points", dir + "/p.csv", "--pattern", dir + "/p200.json", "--timeLimit", "1" });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ExpectRefusal(dir, run, ExitSearchSpent, "budget-spent");
  EXPECT_EQ(run.report["refusal"]["search_end"], "time-limit");
  EXPECT_LT(seconds, 10) << "the time limit of 1 s did not end the search";
}

} // namespace
} // namespace cli
} // namespace cfr
