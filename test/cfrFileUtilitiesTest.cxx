/*=========================================================================
 *  CurveFiducialRegistration — tests of the atomic file writes and their temporaries.
 *=========================================================================*/
#include "cfrFileUtilities.h"

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace cfr;

namespace
{
// A fresh, empty directory for one test.
std::string
FreshDirectory(const std::string & name)
{
  const fs::path dir = fs::path(CFR_TEST_TEMP) / ("files-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

std::vector<std::string>
Listing(const std::string & dir)
{
  std::vector<std::string> names;
  for (const auto & entry : fs::directory_iterator(dir))
  {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string
Contents(const std::string & path)
{
  std::ifstream      in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::size_t
Count(const std::string & text, const std::string & part)
{
  std::size_t n = 0;
  for (auto at = text.find(part); at != std::string::npos; at = text.find(part, at + 1))
  {
    ++n;
  }
  return n;
}
} // namespace

TEST(FileUtilities, TemporaryNamesSitBesideTheFileAndKeepItsName)
{
  const std::string a = TemporarySibling("/some/dir/out.nii.gz");
  const std::string b = TemporarySibling("/some/dir/out.nii.gz");
  EXPECT_NE(a, b);
  EXPECT_EQ(fs::path(a).parent_path(), fs::path("/some/dir"));
  EXPECT_EQ(a.substr(a.size() - 10), "out.nii.gz");
  EXPECT_EQ(fs::path(a).filename().string().rfind(".cfr-tmp-", 0), 0u);
  EXPECT_EQ(fs::path(TemporarySibling("plain.tfm")).parent_path(), fs::path());
  DiscardTemporary(a);
  DiscardTemporary(b);
}

TEST(FileUtilities, TheTemporaryOfATemporaryHasOnePrefix)
{
  const std::string first = TemporarySibling("/d/report.json");
  const std::string second = TemporarySibling(first);
  EXPECT_NE(first, second);
  EXPECT_EQ(Count(second, ".cfr-tmp-"), 1u) << second;
  EXPECT_EQ(second.substr(second.size() - 11), "report.json");
  // A user's file that merely starts like ours keeps its whole name.
  const std::string odd = TemporarySibling("/d/.cfr-tmp-x-report.json");
  EXPECT_EQ(odd.substr(odd.size() - 23), "-.cfr-tmp-x-report.json") << odd;
  for (const std::string & t : { first, second, odd })
  {
    DiscardTemporary(t);
  }
}

TEST(FileUtilities, WriteReplacesTheFileAndLeavesNothingElse)
{
  const std::string dir = FreshDirectory("write");
  const std::string path = dir + "/out.txt";
  WriteFileAtomically(path, "first");
  WriteFileAtomically(path, std::string("second\0with a NUL", 17));
  EXPECT_EQ(Contents(path), std::string("second\0with a NUL", 17));
  EXPECT_EQ(Listing(dir), std::vector<std::string>{ "out.txt" });
}

TEST(FileUtilities, AFailedWriteNamesThePathAndLeavesNoTemporary)
{
  const std::string dir = FreshDirectory("fail");
  try
  {
    WriteFileAtomically(dir + "/missing/out.txt", "x");
    FAIL() << "no error";
  }
  catch (const std::runtime_error & e)
  {
    EXPECT_NE(std::string(e.what()).find(dir + "/missing/out.txt: cannot write the file"), std::string::npos)
      << e.what();
  }
  // A rename onto a directory fails after the write: the temporary goes, the directory stays.
  fs::create_directory(dir + "/taken");
  fs::create_directory(dir + "/taken/inside");
  EXPECT_THROW(WriteFileAtomically(dir + "/taken", "x"), std::runtime_error);
  EXPECT_EQ(Listing(dir), std::vector<std::string>{ "taken" });
}

TEST(FileUtilities, CommitMovesAFileWrittenByAnotherWriter)
{
  const std::string dir = FreshDirectory("commit");
  const std::string temporary = TemporarySibling(dir + "/image.nrrd");
  std::ofstream(temporary) << "pixels";
  CommitTemporary(temporary, dir + "/image.nrrd");
  EXPECT_EQ(Listing(dir), std::vector<std::string>{ "image.nrrd" });
  EXPECT_THROW(CommitTemporary(dir + "/never-written", dir + "/x"), std::runtime_error);
}

// A run killed while writing leaves no temporary: each signal in a child process of its own.
class FileUtilitiesSignal : public ::testing::TestWithParam<int>
{};

TEST(FileUtilities, WriteThroughTemporaryCommitsOrDiscardsAndPassesTheWritersErrorOn)
{
  const std::string dir = FreshDirectory("through");
  std::string       given;
  WriteThroughTemporary(dir + "/t.tfm", [&](const std::string & temporary) {
    given = temporary;
    std::ofstream(temporary) << "transform";
  });
  EXPECT_EQ(fs::path(given).parent_path().string(), dir);
  EXPECT_EQ(fs::path(given).filename().string().rfind(".cfr-tmp-", 0), 0u) << given;
  EXPECT_EQ(Listing(dir), std::vector<std::string>{ "t.tfm" });
  // The writer fails after writing part of the file: its own exception, nothing left.
  struct WriterError
  {};
  EXPECT_THROW(WriteThroughTemporary(dir + "/u.tfm",
                                     [](const std::string & temporary) {
                                       std::ofstream(temporary) << "half";
                                       throw WriterError{};
                                     }),
               WriterError);
  EXPECT_EQ(Listing(dir), std::vector<std::string>{ "t.tfm" });
  // The writer succeeds but the file cannot be moved into place (a directory there): named.
  fs::create_directories(dir + "/taken/inside");
  try
  {
    WriteThroughTemporary(dir + "/taken", [](const std::string & temporary) { std::ofstream(temporary) << "x"; });
    FAIL() << "no error";
  }
  catch (const std::runtime_error & e)
  {
    EXPECT_NE(std::string(e.what()).find(dir + "/taken: cannot move the written file into place"), std::string::npos)
      << e.what();
  }
  EXPECT_EQ(Listing(dir), (std::vector<std::string>{ "t.tfm", "taken" }));
}

TEST_P(FileUtilitiesSignal, RemovesTheLiveTemporaries)
{
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const int         signal = GetParam();
  const std::string dir = FreshDirectory("signal-" + std::to_string(signal));
  WriteFileAtomically(dir + "/kept.txt", "an earlier output");
  const auto killedWhileWriting = [&] {
    const std::string outer = TemporarySibling(dir + "/out.tfm");
    const std::string inner = TemporarySibling(outer); // a writer that writes atomically itself
    std::ofstream(outer) << "half";
    std::ofstream(inner) << "half";
    std::raise(signal);
  };
  EXPECT_EXIT(killedWhileWriting(), ::testing::KilledBySignal(signal), "");
  EXPECT_EQ(Listing(dir), std::vector<std::string>{ "kept.txt" });
  EXPECT_EQ(Contents(dir + "/kept.txt"), "an earlier output");
}

TEST_P(FileUtilitiesSignal, RemovesALiveTemporaryDirectoryWithItsFiles)
{
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const int         signal = GetParam();
  const std::string dir = FreshDirectory("signal-directory-" + std::to_string(signal));
  WriteFileAtomically(dir + "/kept.txt", "an earlier output");
  const auto killedWhileWritingASeries = [&] {
    const std::string series = TemporaryDirectorySibling(dir + "/series");
    for (int k = 0; k < 300; ++k) // more names than one read of the directory returns
    {
      std::ofstream(series + "/slice-with-a-long-name-" + std::to_string(k) + ".dcm") << "half";
    }
    std::raise(signal);
  };
  EXPECT_EXIT(killedWhileWritingASeries(), ::testing::KilledBySignal(signal), "");
  EXPECT_EQ(Listing(dir), std::vector<std::string>{ "kept.txt" });
}

INSTANTIATE_TEST_SUITE_P(Signals, FileUtilitiesSignal, ::testing::Values(SIGINT, SIGTERM, SIGHUP));

TEST(FileUtilities, ATemporaryDirectoryIsNamedLikeAFilesAndForgottenWithWhatIsLeft)
{
  const std::string dir = FreshDirectory("temporary-directory");
  const std::string series = TemporaryDirectorySibling(dir + "/series");
  EXPECT_EQ(fs::path(series).parent_path().string(), dir);
  EXPECT_EQ(fs::path(series).filename().string().rfind(".cfr-tmp-", 0), 0u) << series;
  EXPECT_TRUE(fs::is_directory(series));
  std::ofstream(series + "/a.dcm") << "x";
  ForgetTemporaryDirectory(series);
  EXPECT_TRUE(Listing(dir).empty());
  // Where it cannot be created: the final name in the message.
  EXPECT_THROW(TemporaryDirectorySibling(dir + "/no-such-parent/series"), std::runtime_error);
}

TEST(FileUtilities, ManyForgottenTemporariesDoNotExhaustTheRegistry)
{
  const std::string dir = FreshDirectory("many");
  // Callers that remove their temporaries themselves: the registry reclaims the vanished names.
  for (int i = 0; i < 200; ++i)
  {
    const std::string t = TemporarySibling(dir + "/x.txt");
    std::ofstream(t) << i;
    fs::remove(t);
  }
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
    {
      std::ofstream(TemporarySibling(dir + "/last.txt")) << "half";
      std::raise(SIGTERM);
    },
    ::testing::KilledBySignal(SIGTERM),
    "");
  EXPECT_TRUE(Listing(dir).empty());
}
