/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrReturnValues_h
#define cfrReturnValues_h

#include "cfrParameter.h"

#include <map>
#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
class ParameterTable;

/** \class ReturnValues
 * \brief The values of a tool's return parameters, set by the tool's body as it learns them
 * and written by RunTool to --returnparameterfile. Each setter checks that the table declares
 * the name as a return parameter of that type (std::logic_error otherwise: a bug).
 * \ingroup CurveFiducialRegistration
 */
class ReturnValues
{
public:
  explicit ReturnValues(const ParameterTable & table)
    : m_Table(&table)
  {}
  void
  SetString(const std::string & name, const std::string & value);
  void
  SetInteger(const std::string & name, long long value);
  void
  SetFloat(const std::string & name, double value); ///< shortest exact decimal; "nan" when not finite
  void
  SetBoolean(const std::string & name, bool value);
  void
  SetFloats(const std::string & name, const std::vector<double> & values); ///< a FloatVector, comma-separated
  bool
  Has(const std::string & name) const
  {
    return m_Values.count(name) > 0;
  }
  /** "name = value" lines, one per return parameter of the table in its order; those not set
   * are written empty, so Slicer clears what an earlier run showed. */
  std::string
  Text() const;

private:
  void
  Store(const std::string & name, ParameterType type, std::string value);

  const ParameterTable *             m_Table;
  std::map<std::string, std::string> m_Values;
};

} // namespace cli
} // namespace cfr

#endif
