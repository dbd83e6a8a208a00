/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrParameterTable.h"

#include "cfrCommandLineDetail.h"
#include "cfrEnumNames.h"

#include <algorithm>
#include <sstream>

namespace cfr
{
namespace cli
{
namespace
{
// How --help shows each type's value; a file of any kind (image, transform, file) is a path.
constexpr EnumNames<ParameterType, 9> ValueHints{ {
  { ParameterType::Boolean, "" },
  { ParameterType::Integer, " <integer>" },
  { ParameterType::Float, " <number>" },
  { ParameterType::Point, " <x,y,z>" },
  { ParameterType::Region, " <cx,cy,cz,rx,ry,rz[,axes]>" },
  { ParameterType::FloatVector, " <n,n,...>" },
  { ParameterType::Directory, " <directory>" },
  { ParameterType::StringEnumeration, " <choice>" },
  { ParameterType::String, " <text>" },
} };

// The description column and the width the text is wrapped at.
constexpr std::size_t DescriptionColumn = 38;
constexpr std::size_t LineWidth = 110;

// The left column: the flags and the value hint, or a return parameter's name.
std::string
Head(const Parameter & p, bool returned)
{
  std::string head = "  ";
  if (returned)
  {
    return head + p.name;
  }
  head += p.flag ? std::string("-") + p.flag + ", " : std::string("    ");
  return head + "--" + p.longFlag + detail::ValueHint(p);
}

// The description with the choices, the default and whether it may be repeated.
std::string
HelpText(const Parameter & p)
{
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
  return text;
}

// The text's words from `column` on, wrapped under the description column.
void
WriteWrapped(std::ostream & out, const std::string & text, std::size_t column)
{
  std::istringstream words(text);
  std::string        word;
  bool               firstWord = true;
  while (words >> word)
  {
    if (!firstWord && column + 1 + word.size() > LineWidth)
    {
      out << "\n" << std::string(DescriptionColumn, ' ');
      column = DescriptionColumn;
      firstWord = true;
    }
    out << (firstWord ? "" : " ") << word;
    column += (firstWord ? 0 : 1) + word.size();
    firstWord = false;
  }
  out << "\n";
}

// The section `label`: the group's parameters, or with `returned` the return parameters.
void
WriteSection(std::ostream & out, const std::vector<Parameter> & parameters, const std::string & label, bool returned)
{
  bool first = true;
  for (const Parameter & p : parameters)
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
    const std::string head = Head(p, returned);
    out << head;
    out << std::string(head.size() < DescriptionColumn ? DescriptionColumn - head.size() : 1, ' ');
    WriteWrapped(out, HelpText(p), std::max(head.size(), DescriptionColumn));
  }
}
} // namespace

const char *
detail::ValueHint(const Parameter & p)
{
  return NameOf(ValueHints, p.type, " <path>");
}

std::string
ParameterTable::Usage() const
{
  std::ostringstream out;
  out << executable << " " << version << " - " << title << "\n\n" << description << "\n";
  for (const Group & g : m_Groups)
  {
    WriteSection(out, m_Parameters, g.label, false);
  }
  WriteSection(out,
               m_Parameters,
               "Return parameters (written as name = value lines to the file given with --returnparameterfile)",
               true);
  out << "\nGeneral:\n  -h, --help                          This text.\n"
         "      --xml                           The SlicerExecutionModel description (3D Slicer CLI module).\n"
         "      --version                       The version.\n"
         "      --returnparameterfile <path>    Where to write the return parameters (3D Slicer gives it).\n";
  return out.str();
}

} // namespace cli
} // namespace cfr
