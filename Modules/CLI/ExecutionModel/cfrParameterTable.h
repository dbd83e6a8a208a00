/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrParameterTable_h
#define cfrParameterTable_h

#include "cfrArguments.h"
#include "cfrParameter.h"

#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** \class ParameterTable
 * \brief The one description of a tool's parameters, from which come the parser, the
 * --help text and the SlicerExecutionModel XML (so they cannot drift apart).
 * \ingroup CurveFiducialRegistration
 */
class ParameterTable
{
public:
  std::string executable; ///< file name, no dot
  std::string title, category, description, acknowledgements, documentationUrl;
  // The same for every tool of the project (CFR_VERSION comes from CMake's project version).
  std::string version = CFR_VERSION;
  std::string contributor = "CurveFiducialRegistration contributors";
  std::string license = "Apache 2.0";

  /** Start a parameter group (a <parameters> block, a --help section). */
  void
  AddGroup(const std::string & label, const std::string & description, bool advanced = false);
  /** Add a parameter to the current group; throws std::logic_error on a duplicate name or
   * flag, a row without a long flag that is not a return parameter, or an Integer/Float row
   * whose default or bounds are not numbers of its type (Slicer reads integers with
   * QString::toInt: "1e+06" would be 0). */
  Parameter &
  Add(Parameter parameter);

  /** Parse argv; throws ToolError(ExitBadArguments) naming the flag and what is expected.
   * --help/-h, --xml and --version set the matching fields. */
  Arguments
  Parse(int argc, const char * const * argv) const;

  std::string
  Xml() const;
  std::string
  Usage() const;

  const std::vector<Parameter> &
  GetParameters() const
  {
    return m_Parameters;
  }
  const Parameter *
  Find(const std::string & name) const;

private:
  struct Group
  {
    std::string label, description;
    bool        advanced = false;
  };
  std::vector<Group>     m_Groups;
  std::vector<Parameter> m_Parameters;
};

} // namespace cli
} // namespace cfr

#endif
