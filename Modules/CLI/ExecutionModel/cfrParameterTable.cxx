/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrParameterTable.h"

#include "cfrCommandLineDetail.h"
#include "cfrToolError.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace cfr
{
namespace cli
{
double
EffectiveMinimum(const Parameter & p)
{
  return p.hasMinimum ? p.minimum : (p.type == ParameterType::Integer ? -double(INT_MAX / 100) : -1e6);
}

double
EffectiveMaximum(const Parameter & p)
{
  return p.hasMaximum ? p.maximum : (p.type == ParameterType::Integer ? double(INT_MAX / 100) : 1e6);
}

namespace detail
{
[[noreturn]] void
Bad(const std::string & message)
{
  throw ToolError(ExitBadArguments, message + "; see --help");
}

bool
HasBounds(const Parameter & p)
{
  return p.hasMinimum || p.hasMaximum;
}

bool
IsInteger(const std::string & text, long long & value)
{
  char * end = nullptr;
  errno = 0;
  value = std::strtoll(text.c_str(), &end, 10);
  return !text.empty() && *end == '\0' && errno != ERANGE;
}

// Slicer's widgets take the digits after the point as the number of decimals to show.
std::string
XmlNumber(const Parameter & p, double v)
{
  if (p.type == ParameterType::Integer)
  {
    return std::to_string(std::llround(v));
  }
  char       buffer[400];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::fixed);
  return std::string(buffer, r.ptr);
}
} // namespace detail

// The checks of one value, by its parameter's type.
namespace
{
using detail::Bad;
using detail::HasBounds;

void
CheckInteger(const Parameter & p, const std::string & flag, const std::string & value)
{
  long long v = 0;
  if (!detail::IsInteger(value, v))
  {
    Bad(flag + " expects an integer, not \"" + value + "\"");
  }
  if ((HasBounds(p) && (v < EffectiveMinimum(p) || v > EffectiveMaximum(p))) || v < INT_MIN || v > INT_MAX)
  {
    Bad(flag + " = " + value + " is outside [" + detail::XmlNumber(p, HasBounds(p) ? EffectiveMinimum(p) : INT_MIN) +
        ", " + detail::XmlNumber(p, HasBounds(p) ? EffectiveMaximum(p) : INT_MAX) + "]");
  }
}

void
CheckFloat(const Parameter & p, const std::string & flag, const std::string & value)
{
  const std::vector<double> v = ParseNumberList(value);
  if (v.size() != 1)
  {
    Bad(flag + " expects one number, not \"" + value + "\"");
  }
  if (HasBounds(p) && (v[0] < EffectiveMinimum(p) || v[0] > EffectiveMaximum(p)))
  {
    Bad(flag + " = " + value + " is outside [" + detail::XmlNumber(p, EffectiveMinimum(p)) + ", " +
        detail::XmlNumber(p, EffectiveMaximum(p)) + "]");
  }
}

void
CheckRegion(const std::string & flag, const std::string & value)
{
  try
  {
    OrientedBoxFromNumbers(ParseNumberList(value));
  }
  catch (const std::invalid_argument & e)
  {
    Bad(flag + " " + e.what() + ": \"" + value +
        "\" (a region is cx,cy,cz,rx,ry,rz: centre and half-widths, LPS mm; optionally followed by the nine "
        "values of its axes, as 3D Slicer passes a rotated ROI)");
  }
}

void
CheckChoice(const Parameter & p, const std::string & flag, const std::string & value)
{
  if (std::find(p.elements.begin(), p.elements.end(), value) == p.elements.end())
  {
    std::string choices;
    for (const std::string & e : p.elements)
    {
      choices += (choices.empty() ? "" : ", ") + e;
    }
    Bad(flag + " = \"" + value + "\" is not one of " + choices);
  }
}

void
CheckValueOfType(const Parameter & p, const std::string & flag, const std::string & value)
{
  switch (p.type)
  {
    case ParameterType::Integer:
      return CheckInteger(p, flag, value);
    case ParameterType::Float:
      return CheckFloat(p, flag, value);
    case ParameterType::Point:
      if (ParseNumberList(value).size() != 3)
      {
        Bad(flag + " expects a point x,y,z (LPS mm), not \"" + value + "\"");
      }
      return;
    case ParameterType::Region:
      return CheckRegion(flag, value);
    case ParameterType::FloatVector:
      ParseNumberList(value);
      return;
    case ParameterType::StringEnumeration:
      return CheckChoice(p, flag, value);
    case ParameterType::Boolean:
      if (value != "true" && value != "false" && value != "1" && value != "0")
      {
        Bad(flag + " is a switch: give it alone, or =true/=false, not \"" + value + "\"");
      }
      return;
    default:
      if (value.empty())
      {
        Bad(flag + " needs a non-empty value");
      }
  }
}
} // namespace

void
detail::CheckValue(const Parameter & p, const std::string & value)
{
  const std::string flag = "--" + p.longFlag;
  try
  {
    CheckValueOfType(p, flag, value);
  }
  catch (const std::invalid_argument & e)
  {
    Bad(flag + ": " + e.what());
  }
}

// The checks of a table row: a row a tool cannot ship is caught when the table is built, i.e.
// by every test.
namespace
{
void
CheckReturnRow(const Parameter & p, const std::string & row)
{
  const ParameterType t = p.type;
  if (t != ParameterType::Boolean && t != ParameterType::Integer && t != ParameterType::Float &&
      t != ParameterType::String && t != ParameterType::FloatVector)
  {
    throw std::logic_error(row + "a return parameter must be a boolean, integer, float, string or float vector");
  }
}

void
CheckNumberDefault(const Parameter & p, const std::string & row)
{
  const bool          integer = p.type == ParameterType::Integer;
  long long           i = 0;
  std::vector<double> v;
  try
  {
    v = ParseNumberList(p.defaultValue);
  }
  catch (const std::invalid_argument &)
  {}
  if (v.size() != 1 || (integer && !detail::IsInteger(p.defaultValue, i)))
  {
    throw std::logic_error(row + "the default \"" + p.defaultValue + "\" is not " +
                           (integer ? "an integer" : "a number"));
  }
  if (HasBounds(p) && (v[0] < EffectiveMinimum(p) || v[0] > EffectiveMaximum(p)))
  {
    throw std::logic_error(row + "the default is outside the bounds");
  }
}

void
CheckNumberRow(const Parameter & p, const std::string & row)
{
  const bool integer = p.type == ParameterType::Integer;
  for (double bound : { p.minimum, p.maximum, p.step })
  {
    if (integer && (bound != std::round(bound) || std::abs(bound) > INT_MAX))
    {
      throw std::logic_error(row + "an integer's bounds and step must be integers");
    }
  }
  if (HasBounds(p) && !(EffectiveMinimum(p) <= EffectiveMaximum(p)))
  {
    throw std::logic_error(row + "minimum above maximum");
  }
  if (!p.defaultValue.empty())
  {
    CheckNumberDefault(p, row);
  }
}

void
CheckRow(const Parameter & p)
{
  const std::string row = "ParameterTable: " + p.name + ": ";
  if (p.IsReturnParameter())
  {
    return CheckReturnRow(p, row);
  }
  if (p.longFlag.empty())
  {
    throw std::logic_error(row +
                           "needs a long flag (only an output of a simple type may go without: a return parameter)");
  }
  if (p.type == ParameterType::Integer || p.type == ParameterType::Float)
  {
    CheckNumberRow(p, row);
  }
}

void
CheckUnique(const std::vector<Parameter> & parameters, const Parameter & parameter)
{
  for (const Parameter & p : parameters)
  {
    if (p.name == parameter.name || (!parameter.longFlag.empty() && p.longFlag == parameter.longFlag) ||
        (parameter.flag && p.flag == parameter.flag))
    {
      throw std::logic_error("ParameterTable: duplicate parameter " + parameter.name);
    }
  }
  for (const char * reserved : { "help", "xml", "version", "returnparameterfile", "processinformationaddress" })
  {
    if (parameter.longFlag == reserved)
    {
      throw std::logic_error("ParameterTable: --" + parameter.longFlag + " is reserved");
    }
  }
}
} // namespace

void
ParameterTable::AddGroup(const std::string & label, const std::string & description, bool advanced)
{
  m_Groups.push_back({ label, description, advanced });
}

Parameter &
ParameterTable::Add(Parameter parameter)
{
  if (m_Groups.empty())
  {
    throw std::logic_error("ParameterTable: AddGroup before Add");
  }
  CheckRow(parameter);
  CheckUnique(m_Parameters, parameter);
  parameter.group = m_Groups.back().label;
  parameter.advanced = m_Groups.back().advanced;
  m_Parameters.push_back(std::move(parameter));
  return m_Parameters.back();
}

const Parameter *
ParameterTable::Find(const std::string & name) const
{
  for (const Parameter & p : m_Parameters)
  {
    if (p.name == name)
    {
      return &p;
    }
  }
  return nullptr;
}

} // namespace cli
} // namespace cfr
