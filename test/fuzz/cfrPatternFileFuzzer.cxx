/*=========================================================================
 *  CurveFiducialRegistration — libFuzzer target: the pattern file parser.
 *  Any bytes: a pattern or a PatternError, never a crash; a pattern that parses writes and reads
 *  back.
 *=========================================================================*/
#include "cfrPatternFile.h"

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size)
{
  cfr::FiducialPattern pattern;
  try
  {
    pattern = cfr::ParsePattern(std::string(reinterpret_cast<const char *>(data), size), "fuzz.json");
  }
  catch (const cfr::PatternError &)
  {
    return 0;
  }
  // What was accepted must survive its own file format.
  const cfr::FiducialPattern again = cfr::ParsePattern(cfr::PatternToJson(pattern), "again.json");
  if (again.size() != pattern.size() || again.GetTubeDiameter() != pattern.GetTubeDiameter())
  {
    std::abort();
  }
  return 0;
}
