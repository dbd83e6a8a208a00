/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrArguments.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace cfr
{
namespace cli
{
std::vector<double>
ParseNumberList(const std::string & text)
{
  std::vector<double> values;
  std::string         item;
  std::string         s = text;
  std::replace(s.begin(), s.end(), ',', ' ');
  std::istringstream in(s);
  while (in >> item)
  {
    char * end = nullptr;
    errno = 0;
    const double v = std::strtod(item.c_str(), &end);
    if (*end != '\0' || errno == ERANGE || !std::isfinite(v))
    {
      throw std::invalid_argument("\"" + item + "\" is not a finite number");
    }
    values.push_back(v);
  }
  if (values.empty())
  {
    throw std::invalid_argument("expected numbers, got \"" + text + "\"");
  }
  return values;
}

bool
Arguments::Has(const std::string & name) const
{
  return given.count(name) > 0;
}

std::string
Arguments::GetString(const std::string & name) const
{
  const auto g = given.find(name);
  if (g != given.end())
  {
    return g->second.back();
  }
  const auto d = defaults.find(name);
  if (d == defaults.end())
  {
    throw std::logic_error("no parameter named " + name);
  }
  return d->second;
}

double
Arguments::GetDouble(const std::string & name) const
{
  const std::string v = GetString(name);
  return v.empty() ? 0.0 : ParseNumberList(v).at(0);
}

int
Arguments::GetInt(const std::string & name) const
{
  const std::string v = GetString(name);
  return v.empty() ? 0 : int(std::strtol(v.c_str(), nullptr, 10));
}

bool
Arguments::GetBool(const std::string & name) const
{
  const std::string v = GetString(name);
  return v == "true" || v == "1";
}

std::vector<double>
Arguments::GetNumbers(const std::string & name) const
{
  const std::string v = GetString(name);
  return v.empty() ? std::vector<double>{} : ParseNumberList(v);
}

std::vector<Vector3>
Arguments::GetPoints(const std::string & name) const
{
  std::vector<Vector3> points;
  const auto           g = given.find(name);
  if (g == given.end())
  {
    return points;
  }
  for (const std::string & value : g->second)
  {
    const std::vector<double> v = ParseNumberList(value);
    points.emplace_back(v.at(0), v.at(1), v.at(2));
  }
  return points;
}

OrientedBox
Arguments::GetRegion(const std::string & name) const
{
  return OrientedBoxFromNumbers(ParseNumberList(GetString(name)));
}

} // namespace cli
} // namespace cfr
