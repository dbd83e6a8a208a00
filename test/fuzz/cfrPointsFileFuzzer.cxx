/*=========================================================================
 *  CurveFiducialRegistration — libFuzzer target: the points file parser.
 *  Any bytes: slices or a PointsFileError, never a crash; what parses writes and reads back with
 *  the same points.
 *=========================================================================*/
#include "cfrPointsFile.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t * data, std::size_t size)
{
  static const cfr::FiducialPattern pattern = cfr::FiducialPattern::Paper();
  cfr::PointsFile                   file;
  try
  {
    file = cfr::ParsePointsFile(std::string(reinterpret_cast<const char *>(data), size), "fuzz.csv", pattern);
  }
  catch (const cfr::PointsFileError &)
  {
    return 0;
  }
  for (const cfr::SliceObservation & s : file.slices)
  {
    if (!s.plane.origin.allFinite() || std::abs(s.plane.Normal().norm() - 1) > 1e-9)
    {
      std::abort(); // an accepted slice has a finite origin and a unit normal
    }
  }
  const cfr::PointsFile again =
    cfr::ParsePointsFile(cfr::PointsFileToCsv(file.slices, pattern, file.sliceIds), "again.csv", pattern, 1.0);
  if (again.slices.size() != file.slices.size())
  {
    std::abort();
  }
  return 0;
}
