/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrCommandLine.h"

#include "cfrFileUtilities.h"

#include "itkMacro.h"
#include "itkObject.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace cfr
{
namespace cli
{
namespace
{
const char *
XmlTag(ParameterType type)
{
  switch (type)
  {
    case ParameterType::Boolean:
      return "boolean";
    case ParameterType::Integer:
      return "integer";
    case ParameterType::Float:
      return "float";
    case ParameterType::String:
      return "string";
    case ParameterType::StringEnumeration:
      return "string-enumeration";
    case ParameterType::Image:
      return "image";
    case ParameterType::Transform:
      return "transform";
    case ParameterType::File:
      return "file";
    case ParameterType::Directory:
      return "directory";
    case ParameterType::Point:
      return "point";
    case ParameterType::Region:
      return "region";
    case ParameterType::FloatVector:
      break;
  }
  return "float-vector";
}

const char *
ValueHint(const Parameter & p)
{
  switch (p.type)
  {
    case ParameterType::Boolean:
      return "";
    case ParameterType::Integer:
      return " <integer>";
    case ParameterType::Float:
      return " <number>";
    case ParameterType::Point:
      return " <x,y,z>";
    case ParameterType::Region:
      return " <cx,cy,cz,rx,ry,rz[,axes]>";
    case ParameterType::FloatVector:
      return " <n,n,...>";
    case ParameterType::Directory:
      return " <directory>";
    case ParameterType::StringEnumeration:
      return " <choice>";
    case ParameterType::String:
      return " <text>";
    default:
      break;
  }
  return " <path>";
}

std::string
Escape(const std::string & text)
{
  std::string out;
  for (char c : text)
  {
    switch (c)
    {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string
Number(double v)
{
  std::ostringstream out;
  out << v;
  return out.str();
}

// The shortest decimal that reads back as v, never in exponent form (Slicer's widgets take
// the digits after the point as the number of decimals to show).
std::string
PlainNumber(double v)
{
  char       buffer[400];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::fixed);
  return std::string(buffer, r.ptr);
}

// A number as the XML states it: an Integer parameter's as an integer (QString::toInt).
std::string
XmlNumber(const Parameter & p, double v)
{
  return p.type == ParameterType::Integer ? std::to_string(std::llround(v)) : PlainNumber(v);
}

bool
IsInteger(const std::string & text, long long & value)
{
  char * end = nullptr;
  errno = 0;
  value = std::strtoll(text.c_str(), &end, 10);
  return !text.empty() && *end == '\0' && errno != ERANGE;
}

bool
HasBounds(const Parameter & p)
{
  return p.hasMinimum || p.hasMaximum;
}

[[noreturn]] void
Bad(const std::string & message)
{
  throw ToolError(ExitBadArguments, message + "; see --help");
}

// Checks one value against its parameter's type, so errors name the flag at parse time.
void
CheckValue(const Parameter & p, const std::string & value)
{
  const std::string flag = "--" + p.longFlag;
  try
  {
    switch (p.type)
    {
      case ParameterType::Integer: {
        long long v = 0;
        if (!IsInteger(value, v))
        {
          Bad(flag + " expects an integer, not \"" + value + "\"");
        }
        if ((HasBounds(p) && (v < EffectiveMinimum(p) || v > EffectiveMaximum(p))) || v < INT_MIN || v > INT_MAX)
        {
          Bad(flag + " = " + value + " is outside [" + XmlNumber(p, HasBounds(p) ? EffectiveMinimum(p) : INT_MIN) +
              ", " + XmlNumber(p, HasBounds(p) ? EffectiveMaximum(p) : INT_MAX) + "]");
        }
        break;
      }
      case ParameterType::Float: {
        const std::vector<double> v = ParseNumberList(value);
        if (v.size() != 1)
        {
          Bad(flag + " expects one number, not \"" + value + "\"");
        }
        if (HasBounds(p) && (v[0] < EffectiveMinimum(p) || v[0] > EffectiveMaximum(p)))
        {
          Bad(flag + " = " + value + " is outside [" + XmlNumber(p, EffectiveMinimum(p)) + ", " +
              XmlNumber(p, EffectiveMaximum(p)) + "]");
        }
        break;
      }
      case ParameterType::Point:
        if (ParseNumberList(value).size() != 3)
        {
          Bad(flag + " expects a point x,y,z (LPS mm), not \"" + value + "\"");
        }
        break;
      case ParameterType::Region:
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
        break;
      case ParameterType::FloatVector:
        ParseNumberList(value);
        break;
      case ParameterType::StringEnumeration:
        if (std::find(p.elements.begin(), p.elements.end(), value) == p.elements.end())
        {
          std::string choices;
          for (const std::string & e : p.elements)
          {
            choices += (choices.empty() ? "" : ", ") + e;
          }
          Bad(flag + " = \"" + value + "\" is not one of " + choices);
        }
        break;
      case ParameterType::Boolean:
        if (value != "true" && value != "false" && value != "1" && value != "0")
        {
          Bad(flag + " is a switch: give it alone, or =true/=false, not \"" + value + "\"");
        }
        break;
      default:
        if (value.empty())
        {
          Bad(flag + " needs a non-empty value");
        }
    }
  }
  catch (const std::invalid_argument & e)
  {
    Bad(flag + ": " + e.what());
  }
}
} // namespace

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

namespace
{
// A table row a tool cannot ship: caught when the table is built, i.e. by every test.
void
CheckRow(const Parameter & p)
{
  const std::string row = "ParameterTable: " + p.name + ": ";
  if (p.IsReturnParameter())
  {
    const ParameterType t = p.type;
    if (t != ParameterType::Boolean && t != ParameterType::Integer && t != ParameterType::Float &&
        t != ParameterType::String && t != ParameterType::FloatVector)
    {
      throw std::logic_error(row + "a return parameter must be a boolean, integer, float, string or float vector");
    }
    return;
  }
  if (p.longFlag.empty())
  {
    throw std::logic_error(row +
                           "needs a long flag (only an output of a simple type may go without: a return parameter)");
  }
  if (p.type != ParameterType::Integer && p.type != ParameterType::Float)
  {
    return;
  }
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
    long long           i = 0;
    std::vector<double> v;
    try
    {
      v = ParseNumberList(p.defaultValue);
    }
    catch (const std::invalid_argument &)
    {}
    if (v.size() != 1 || (integer && !IsInteger(p.defaultValue, i)))
    {
      throw std::logic_error(row + "the default \"" + p.defaultValue + "\" is not " +
                             (integer ? "an integer" : "a number"));
    }
    if (HasBounds(p) && (v[0] < EffectiveMinimum(p) || v[0] > EffectiveMaximum(p)))
    {
      throw std::logic_error(row + "the default is outside the bounds");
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
  for (const Parameter & p : m_Parameters)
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

Arguments
ParameterTable::Parse(int argc, const char * const * argv) const
{
  Arguments args;
  args.tokens = argc > 0 ? argc - 1 : 0;
  for (const Parameter & p : m_Parameters)
  {
    args.defaults[p.name] = p.type == ParameterType::Boolean && p.defaultValue.empty() ? "false" : p.defaultValue;
  }
  for (int i = 1; i < argc; ++i)
  {
    std::string token = argv[i];
    if (token == "--help" || token == "-h")
    {
      args.helpRequested = true;
      continue;
    }
    if (token == "--xml")
    {
      args.xmlRequested = true;
      continue;
    }
    if (token == "--version")
    {
      args.versionRequested = true;
      continue;
    }
    std::string value;
    bool        hasValue = false;
    const auto  eq = token.find('=');
    if (token.rfind("--", 0) == 0 && eq != std::string::npos)
    {
      value = token.substr(eq + 1);
      token = token.substr(0, eq);
      hasValue = true;
    }
    // Slicer's own two: where the return parameters go, and (for shared-object modules,
    // which we are not) its progress structure.
    if (token == "--returnparameterfile" || token == "--processinformationaddress")
    {
      if (!hasValue && i + 1 >= argc)
      {
        Bad(token + " needs a value");
      }
      value = hasValue ? value : argv[++i];
      if (token == "--returnparameterfile")
      {
        if (value.empty())
        {
          Bad("--returnparameterfile needs a file name");
        }
        args.returnParameterFile = value;
      }
      continue;
    }
    const Parameter * match = nullptr;
    for (const Parameter & p : m_Parameters)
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
      std::string suggestion;
      for (const Parameter & p : m_Parameters)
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
      Bad("unknown option \"" + token + "\"" + suggestion);
    }
    if (match->type == ParameterType::Boolean)
    {
      value = hasValue ? value : "true";
    }
    else if (!hasValue)
    {
      if (i + 1 >= argc)
      {
        Bad("--" + match->longFlag + " needs a value" + ValueHint(*match));
      }
      value = argv[++i];
    }
    CheckValue(*match, value);
    if (!match->multiple && args.given.count(match->name))
    {
      Bad("--" + match->longFlag + " is given twice");
    }
    args.given[match->name].push_back(value);
    ++args.count;
  }
  return args;
}

std::string
ParameterTable::Xml() const
{
  std::ostringstream out;
  out << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<executable>\n";
  out << "  <category>" << Escape(category) << "</category>\n";
  out << "  <title>" << Escape(title) << "</title>\n";
  out << "  <description>" << Escape(description) << "</description>\n";
  out << "  <version>" << Escape(version) << "</version>\n";
  if (!documentationUrl.empty())
  {
    out << "  <documentation-url>" << Escape(documentationUrl) << "</documentation-url>\n";
  }
  out << "  <license>" << Escape(license) << "</license>\n";
  out << "  <contributor>" << Escape(contributor) << "</contributor>\n";
  out << "  <acknowledgements>" << Escape(acknowledgements) << "</acknowledgements>\n";
  for (const Group & g : m_Groups)
  {
    out << "  <parameters" << (g.advanced ? " advanced=\"true\"" : "") << ">\n";
    out << "    <label>" << Escape(g.label) << "</label>\n";
    out << "    <description>" << Escape(g.description) << "</description>\n";
    for (const Parameter & p : m_Parameters)
    {
      if (p.group != g.label)
      {
        continue;
      }
      out << "    <" << XmlTag(p.type);
      if (p.multiple)
      {
        out << " multiple=\"true\"";
      }
      if (p.type == ParameterType::Point || p.type == ParameterType::Region)
      {
        out << " coordinateSystem=\"lps\"";
      }
      if (p.type == ParameterType::Image)
      {
        out << " type=\"scalar\"";
      }
      if (p.type == ParameterType::Transform)
      {
        out << " type=\"linear\"";
      }
      if (!p.fileExtensions.empty())
      {
        out << " fileExtensions=\"" << Escape(p.fileExtensions) << "\"";
      }
      if (!p.reference.empty())
      {
        out << " reference=\"" << Escape(p.reference) << "\"";
      }
      out << ">\n";
      out << "      <name>" << Escape(p.name) << "</name>\n";
      if (p.flag)
      {
        out << "      <flag>-" << p.flag << "</flag>\n";
      }
      if (!p.longFlag.empty())
      {
        out << "      <longflag>--" << Escape(p.longFlag) << "</longflag>\n";
      }
      out << "      <label>" << Escape(p.label) << "</label>\n";
      out << "      <description>" << Escape(p.description) << "</description>\n";
      if (!p.channel.empty())
      {
        out << "      <channel>" << p.channel << "</channel>\n";
      }
      if (!p.defaultValue.empty() || (p.type == ParameterType::Boolean && !p.IsReturnParameter()))
      {
        out << "      <default>" << Escape(p.defaultValue.empty() ? "false" : p.defaultValue) << "</default>\n";
      }
      for (const std::string & e : p.elements)
      {
        out << "      <element>" << Escape(e) << "</element>\n";
      }
      if (HasBounds(p))
      {
        // Slicer's widgets take all three; an open end becomes the wide bound the parser keeps.
        const bool integer = p.type == ParameterType::Integer;
        out << "      <constraints>\n"
            << "        <minimum>" << XmlNumber(p, EffectiveMinimum(p)) << "</minimum>\n"
            << "        <maximum>" << XmlNumber(p, EffectiveMaximum(p)) << "</maximum>\n"
            << "        <step>" << XmlNumber(p, p.step > 0 ? p.step : (integer ? 1 : 0.1)) << "</step>\n"
            << "      </constraints>\n";
      }
      out << "    </" << XmlTag(p.type) << ">\n";
    }
    out << "  </parameters>\n";
  }
  out << "</executable>\n";
  return out.str();
}

std::string
ParameterTable::Usage() const
{
  std::ostringstream out;
  out << executable << " " << version << " - " << title << "\n\n" << description << "\n";
  const auto section = [&](const std::string & label, bool returned) {
    bool first = true;
    for (const Parameter & p : m_Parameters)
    {
      if ((returned ? !p.IsReturnParameter() : (p.group != label || p.IsReturnParameter())))
      {
        continue;
      }
      if (first)
      {
        out << "\n" << label << ":\n";
        first = false;
      }
      std::string head = "  ";
      if (returned)
      {
        head += p.name;
      }
      else
      {
        head += p.flag ? std::string("-") + p.flag + ", " : std::string("    ");
        head += "--" + p.longFlag + ValueHint(p);
      }
      out << head;
      out << std::string(head.size() < 38 ? 38 - head.size() : 1, ' ');
      std::string text = p.description;
      if (!p.elements.empty())
      {
        text += " Choices:";
        for (const std::string & e : p.elements)
        {
          text += " " + e;
        }
        text += ".";
      }
      if (!p.defaultValue.empty())
      {
        text += " Default: " + p.defaultValue + ".";
      }
      if (p.multiple)
      {
        text += " May be repeated.";
      }
      // Wrapped at 110 columns under the description column.
      std::istringstream words(text);
      std::string        word;
      std::size_t        column = std::max<std::size_t>(head.size(), 38);
      bool               firstWord = true;
      while (words >> word)
      {
        if (!firstWord && column + 1 + word.size() > 110)
        {
          out << "\n" << std::string(38, ' ');
          column = 38;
          firstWord = true;
        }
        out << (firstWord ? "" : " ") << word;
        column += (firstWord ? 0 : 1) + word.size();
        firstWord = false;
      }
      out << "\n";
    }
  };
  for (const Group & g : m_Groups)
  {
    section(g.label, false);
  }
  section("Return parameters (written as name = value lines to the file given with --returnparameterfile)", true);
  out << "\nGeneral:\n  -h, --help                          This text.\n"
         "      --xml                           The SlicerExecutionModel description (3D Slicer CLI module).\n"
         "      --version                       The version.\n"
         "      --returnparameterfile <path>    Where to write the return parameters (3D Slicer gives it).\n";
  return out.str();
}

namespace
{
// Writes what the body returned, if Slicer asked for it; a failure to write is an output error.
int
WriteReturnValues(const ParameterTable & table, const Arguments & args, const ReturnValues & values, int code)
{
  if (args.returnParameterFile.empty())
  {
    return code;
  }
  try
  {
    WriteFileAtomically(args.returnParameterFile, values.Text());
  }
  catch (const std::exception & e)
  {
    std::cerr << table.executable << ": error: --returnparameterfile: " << e.what() << std::endl;
    return code == ExitSuccess ? ExitOutputFailed : code;
  }
  return code;
}
} // namespace

int
RunTool(const ParameterTable & table, int argc, const char * const * argv,
        const std::function<int(const Arguments &, ReturnValues &)> & body, bool usageWhenEmpty)
{
  // ITK's warnings (e.g. GDCM's "No Series were found") repeat what our messages say better.
  itk::Object::GlobalWarningDisplayOff();
  Arguments    args;
  ReturnValues values(table);
  try
  {
    args = table.Parse(argc, argv);
    if (args.xmlRequested)
    {
      std::cout << table.Xml();
      return ExitSuccess;
    }
    if (args.versionRequested)
    {
      std::cout << table.executable << " " << table.version << "\n";
      return ExitSuccess;
    }
    if (args.helpRequested || (usageWhenEmpty && args.count == 0))
    {
      std::cout << table.Usage();
      return args.helpRequested ? ExitSuccess : ExitBadArguments;
    }
    const int code = body(args, values);
    return WriteReturnValues(table, args, values, code);
  }
  catch (const ToolError & e)
  {
    std::cout << std::flush;
    std::cerr << table.executable << ": error: " << e.what() << std::endl;
    return WriteReturnValues(table, args, values, e.GetCode());
  }
  catch (const itk::ExceptionObject & e)
  {
    std::cerr << table.executable << ": internal error: " << e.GetDescription() << std::endl;
    return WriteReturnValues(table, args, values, ExitInternalError);
  }
  catch (const std::exception & e)
  {
    std::cerr << table.executable << ": internal error: " << e.what() << std::endl;
    return WriteReturnValues(table, args, values, ExitInternalError);
  }
}

int
RunTool(const ParameterTable & table, int argc, const char * const * argv,
        const std::function<int(const Arguments &)> & body, bool usageWhenEmpty)
{
  return RunTool(
    table, argc, argv, [&body](const Arguments & args, ReturnValues &) { return body(args); }, usageWhenEmpty);
}

} // namespace cli
} // namespace cfr
