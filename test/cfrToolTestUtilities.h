/*=========================================================================
 *  CurveFiducialRegistration — what the tools' in-process tests share: a fresh work folder,
 *  a file's text, a tool run on its arguments.
 *=========================================================================*/
#ifndef cfrToolTestUtilities_h
#define cfrToolTestUtilities_h

#include "cfrPhantomTool.h"
#include "cfrRegistrationTool.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
namespace tooltest
{
/** An empty folder `suite/name` under the tests' temporary folder. */
inline std::string
FreshWorkFolder(const std::string & suite, const std::string & name)
{
  const std::string dir = std::string(CFR_TEST_TEMP) + "/" + suite + "/" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string
ReadText(const std::string & path)
{
  std::ifstream      in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/** The exit code of `tool` ("CurveFiducialPhantom", else the registration tool with `outputs`)
 * run in this process on `tokens`. */
inline int
RunTool(const std::string & tool, std::vector<std::string> tokens,
        RegistrationOutputs outputs = StandardRegistrationOutputs())
{
  tokens.insert(tokens.begin(), tool);
  std::vector<const char *> argv;
  for (const std::string & t : tokens)
  {
    argv.push_back(t.c_str());
  }
  return tool == "CurveFiducialPhantom" ? RunPhantomTool(int(argv.size()), argv.data())
                                        : RunRegistrationTool(int(argv.size()), argv.data(), {}, std::move(outputs));
}

} // namespace tooltest
} // namespace cli
} // namespace cfr

#endif
