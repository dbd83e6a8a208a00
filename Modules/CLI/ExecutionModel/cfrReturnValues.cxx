/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrReturnValues.h"

#include "cfrParameterTable.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace cfr
{
namespace cli
{
namespace
{
std::string
ShortestNumber(double v)
{
  if (!std::isfinite(v))
  {
    return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  }
  char       buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}
} // namespace

void
ReturnValues::Store(const std::string & name, ParameterType type, std::string value)
{
  const Parameter * p = m_Table->Find(name);
  if (!p || !p->IsReturnParameter())
  {
    throw std::logic_error("ReturnValues: " + name + " is not a return parameter of " + m_Table->executable);
  }
  if (p->type != type)
  {
    throw std::logic_error("ReturnValues: " + name + " is set with a value of another type than its table row");
  }
  // One line per value: Slicer reads the file line by line.
  std::replace(value.begin(), value.end(), '\n', ' ');
  std::replace(value.begin(), value.end(), '\r', ' ');
  m_Values[name] = value;
}

void
ReturnValues::SetString(const std::string & name, const std::string & value)
{
  Store(name, ParameterType::String, value);
}

void
ReturnValues::SetInteger(const std::string & name, long long value)
{
  Store(name, ParameterType::Integer, std::to_string(value));
}

void
ReturnValues::SetFloat(const std::string & name, double value)
{
  Store(name, ParameterType::Float, ShortestNumber(value));
}

void
ReturnValues::SetBoolean(const std::string & name, bool value)
{
  Store(name, ParameterType::Boolean, value ? "true" : "false");
}

void
ReturnValues::SetFloats(const std::string & name, const std::vector<double> & values)
{
  std::string text;
  for (double v : values)
  {
    text += (text.empty() ? "" : ",") + ShortestNumber(v);
  }
  Store(name, ParameterType::FloatVector, text);
}

std::string
ReturnValues::Text() const
{
  std::string text;
  for (const Parameter & p : m_Table->GetParameters())
  {
    if (p.IsReturnParameter())
    {
      const auto v = m_Values.find(p.name);
      text += p.name + " = " + (v == m_Values.end() ? std::string() : v->second) + "\n";
    }
  }
  return text;
}

} // namespace cli
} // namespace cfr
