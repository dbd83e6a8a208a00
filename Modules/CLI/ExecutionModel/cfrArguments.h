/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrArguments_h
#define cfrArguments_h

#include "cfrGeometry.h"
#include "cfrOrientedBox.h"

#include <map>
#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** \class Arguments
 * \brief Parsed values by parameter name; defaults fill what was not given.
 * \ingroup CurveFiducialRegistration
 */
class Arguments
{
public:
  bool
  Has(const std::string & name) const; ///< given on the command line (not just defaulted)
  std::string
  GetString(const std::string & name) const;
  double
  GetDouble(const std::string & name) const;
  int
  GetInt(const std::string & name) const;
  bool
  GetBool(const std::string & name) const;
  std::vector<double>
  GetNumbers(const std::string & name) const; ///< the numbers of one Point/Region/FloatVector value
  std::vector<Vector3>
  GetPoints(const std::string & name) const; ///< every value of a (multiple) Point parameter
  OrientedBox
  GetRegion(const std::string & name) const; ///< a Region parameter's box (call only when Has(name))

  bool        helpRequested = false;
  bool        xmlRequested = false;
  bool        versionRequested = false;
  int         count = 0;           ///< how many parameters were given
  int         tokens = 0;          ///< how many command-line arguments there were at all (argc - 1)
  std::string returnParameterFile; ///< --returnparameterfile: where the return parameters go

  std::map<std::string, std::vector<std::string>> given;
  std::map<std::string, std::string>              defaults;
};

/** Numbers separated by commas (or spaces), e.g. "1.5,-2,3"; throws std::invalid_argument. */
std::vector<double>
ParseNumberList(const std::string & text);

} // namespace cli
} // namespace cfr

#endif
