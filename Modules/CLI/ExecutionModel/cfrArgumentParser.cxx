/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrParameterTable.h"

#include "cfrCommandLineDetail.h"

#include <algorithm>

namespace cfr
{
namespace cli
{
namespace
{
using detail::Bad;

/** \class Tokens
 * \brief The command line as the parser walks it, one token after another.
 * \ingroup CurveFiducialRegistration */
struct Tokens
{
  int                  argc;
  const char * const * argv;
  int                  i = 1;

  bool
  HasNext() const
  {
    return i + 1 < argc;
  }
  std::string
  Next()
  {
    return argv[++i];
  }
};

/** \class Option
 * \brief One option as written: "--flag value", "--flag=value" or "-f value".
 * \ingroup CurveFiducialRegistration */
struct Option
{
  std::string token; ///< the flag, without "=value"
  std::string value;
  bool        hasValue = false;
};

Option
SplitOption(std::string token)
{
  Option     option;
  const auto eq = token.find('=');
  if (token.rfind("--", 0) == 0 && eq != std::string::npos)
  {
    option.value = token.substr(eq + 1);
    token = token.substr(0, eq);
    option.hasValue = true;
  }
  option.token = token;
  return option;
}

// --help, -h, --xml and --version, which ask the tool to describe itself rather than run.
bool
ReadRequest(const std::string & token, Arguments & args)
{
  bool * request = token == "--help" || token == "-h" ? &args.helpRequested
                   : token == "--xml"                 ? &args.xmlRequested
                   : token == "--version"             ? &args.versionRequested
                                                      : nullptr;
  if (request)
  {
    *request = true;
  }
  return request != nullptr;
}

// Slicer's own two: where the return parameters go, and (for shared-object modules, which we
// are not) its progress structure.
bool
ReadSlicerOption(const Option & option, Tokens & tokens, Arguments & args)
{
  if (option.token != "--returnparameterfile" && option.token != "--processinformationaddress")
  {
    return false;
  }
  if (!option.hasValue && !tokens.HasNext())
  {
    Bad(option.token + " needs a value");
  }
  const std::string value = option.hasValue ? option.value : tokens.Next();
  if (option.token == "--returnparameterfile")
  {
    if (value.empty())
    {
      Bad("--returnparameterfile needs a file name");
    }
    args.returnParameterFile = value;
  }
  return true;
}

// A long flag that looks like the one the user meant: the same but for case, or one inside the other.
std::string
Suggestion(const std::vector<Parameter> & parameters, const std::string & token)
{
  std::string suggestion;
  for (const Parameter & p : parameters)
  {
    if (p.longFlag.empty())
    {
      continue;
    }
    std::string a = token.substr(std::min(token.size(), token.find_first_not_of('-'))), b = p.longFlag;
    std::transform(a.begin(), a.end(), a.begin(), ::tolower);
    std::transform(b.begin(), b.end(), b.begin(), ::tolower);
    if (!a.empty() && (a == b || b.find(a) != std::string::npos || a.find(b) != std::string::npos))
    {
      suggestion = " (did you mean --" + p.longFlag + "?)";
    }
  }
  return suggestion;
}

const Parameter &
FindOption(const std::vector<Parameter> & parameters, const std::string & token)
{
  const Parameter * match = nullptr;
  for (const Parameter & p : parameters)
  {
    if ((!p.longFlag.empty() && token == "--" + p.longFlag) || (p.flag && token == std::string("-") + p.flag))
    {
      match = &p;
    }
  }
  if (!match)
  {
    if (token.empty() || token[0] != '-')
    {
      Bad("unexpected argument \"" + token + "\": every value follows its flag, e.g. --input " + token);
    }
    Bad("unknown option \"" + token + "\"" + Suggestion(parameters, token));
  }
  return *match;
}

// The option's value: after "=", the next token, or "true" for a switch given alone.
std::string
ReadValue(const Parameter & p, const Option & option, Tokens & tokens)
{
  if (p.type == ParameterType::Boolean)
  {
    return option.hasValue ? option.value : "true";
  }
  if (option.hasValue)
  {
    return option.value;
  }
  if (!tokens.HasNext())
  {
    Bad("--" + p.longFlag + " needs a value" + detail::ValueHint(p));
  }
  return tokens.Next();
}
} // namespace

Arguments
ParameterTable::Parse(int argc, const char * const * argv) const
{
  Arguments args;
  args.tokens = argc > 0 ? argc - 1 : 0;
  for (const Parameter & p : m_Parameters)
  {
    args.defaults[p.name] = p.type == ParameterType::Boolean && p.defaultValue.empty() ? "false" : p.defaultValue;
  }
  for (Tokens tokens{ argc, argv }; tokens.i < argc; ++tokens.i)
  {
    const std::string token = argv[tokens.i];
    if (ReadRequest(token, args))
    {
      continue;
    }
    const Option option = SplitOption(token);
    if (ReadSlicerOption(option, tokens, args))
    {
      continue;
    }
    const Parameter & match = FindOption(m_Parameters, option.token);
    const std::string value = ReadValue(match, option, tokens);
    detail::CheckValue(match, value);
    if (!match.multiple && args.given.count(match.name))
    {
      Bad("--" + match.longFlag + " is given twice");
    }
    args.given[match.name].push_back(value);
    ++args.count;
  }
  return args;
}

} // namespace cli
} // namespace cfr
