/*=========================================================================
 *  CurveFiducialRegistration — runs a fuzz target once on each file given (or each file of each
 *  directory given), without libFuzzer: how every build (gcc included) replays the seed corpus
 *  and the regression inputs under ctest.
 *=========================================================================*/
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size);

// A target may initialise itself as under libFuzzer.
extern "C" __attribute__((weak)) int
LLVMFuzzerInitialize(int * argc, char *** argv);

// A custom mutator may call libFuzzer's; replaying never mutates.
extern "C" std::size_t
LLVMFuzzerMutate(std::uint8_t *, std::size_t size, std::size_t)
{
  return size;
}

int
main(int argc, char ** argv)
{
  namespace fs = std::filesystem;
  if (LLVMFuzzerInitialize)
  {
    LLVMFuzzerInitialize(&argc, &argv);
  }
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i)
  {
    if (fs::is_directory(argv[i]))
    {
      for (const auto & entry : fs::directory_iterator(argv[i]))
      {
        if (entry.is_regular_file() && entry.path().filename().string()[0] != '.')
        {
          files.push_back(entry.path().string());
        }
      }
    }
    else if (fs::exists(argv[i]))
    {
      files.emplace_back(argv[i]);
    }
    else
    {
      std::fprintf(stderr, "%s: no such file or directory\n", argv[i]);
      return 2;
    }
  }
  std::sort(files.begin(), files.end());
  for (const std::string & file : files)
  {
    std::ifstream                   in(file, std::ios::binary);
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::printf("%s (%zu bytes)\n", file.c_str(), bytes.size());
    std::fflush(stdout);
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
  }
  std::printf("%zu inputs replayed\n", files.size());
  return files.empty() ? 1 : 0;
}
