/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrEnumNames_h
#define cfrEnumNames_h

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace cfr
{
/** \class EnumName
 * \brief One value of an enumeration and the name it has in files, reports and on the command
 * line. A table of them is the one place that pairs the two: NameOf, ValueOf and NamesOf read it.
 * A value may stand twice (an alias, accepted by ValueOf); NameOf gives its first name.
 * \ingroup CurveFiducialRegistration */
template <typename TEnum>
struct EnumName
{
  TEnum        value;
  const char * name;
};

template <typename TEnum, std::size_t N>
using EnumNames = std::array<EnumName<TEnum>, N>;

/** The first name of `value` in `table`; `fallback` for a value the table does not hold. */
template <typename TEnum, std::size_t N>
const char *
NameOf(const EnumNames<TEnum, N> & table, TEnum value, const char * fallback = "unknown")
{
  for (const EnumName<TEnum> & e : table)
  {
    if (e.value == value)
    {
      return e.name;
    }
  }
  return fallback;
}

/** The value named `name` (exactly), or none. */
template <typename TEnum, std::size_t N>
std::optional<TEnum>
ValueOf(const EnumNames<TEnum, N> & table, const std::string & name)
{
  for (const EnumName<TEnum> & e : table)
  {
    if (name == e.name)
    {
      return e.value;
    }
  }
  return std::nullopt;
}

/** The names for a message, each value once (aliases left out): "a, b or c". */
template <typename TEnum, std::size_t N>
std::string
NamesOf(const EnumNames<TEnum, N> & table, const std::string & lastSeparator = " or ")
{
  std::vector<const char *> names;
  for (std::size_t i = 0; i < N; ++i)
  {
    if (NameOf(table, table[i].value) == table[i].name) // its first name
    {
      names.push_back(table[i].name);
    }
  }
  std::string text;
  for (std::size_t i = 0; i < names.size(); ++i)
  {
    text += (i == 0 ? "" : (i + 1 == names.size() ? lastSeparator : ", ")) + std::string(names[i]);
  }
  return text;
}

} // namespace cfr

#endif
