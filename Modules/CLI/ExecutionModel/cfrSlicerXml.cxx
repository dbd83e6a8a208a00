/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrParameterTable.h"

#include "cfrCommandLineDetail.h"
#include "cfrEnumNames.h"

#include <sstream>

namespace cfr
{
namespace cli
{
namespace
{
// Each type's element in SlicerExecutionModel's XML.
constexpr EnumNames<ParameterType, 12> ParameterTypeElements{ {
  { ParameterType::Boolean, "boolean" },
  { ParameterType::Integer, "integer" },
  { ParameterType::Float, "float" },
  { ParameterType::String, "string" },
  { ParameterType::StringEnumeration, "string-enumeration" },
  { ParameterType::Image, "image" },
  { ParameterType::Transform, "transform" },
  { ParameterType::File, "file" },
  { ParameterType::Directory, "directory" },
  { ParameterType::Point, "point" },
  { ParameterType::Region, "region" },
  { ParameterType::FloatVector, "float-vector" },
} };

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

void
WriteExecutableHeader(std::ostream & out, const ParameterTable & t)
{
  out << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<executable>\n";
  out << "  <category>" << Escape(t.category) << "</category>\n";
  out << "  <title>" << Escape(t.title) << "</title>\n";
  out << "  <description>" << Escape(t.description) << "</description>\n";
  out << "  <version>" << Escape(t.version) << "</version>\n";
  if (!t.documentationUrl.empty())
  {
    out << "  <documentation-url>" << Escape(t.documentationUrl) << "</documentation-url>\n";
  }
  out << "  <license>" << Escape(t.license) << "</license>\n";
  out << "  <contributor>" << Escape(t.contributor) << "</contributor>\n";
  out << "  <acknowledgements>" << Escape(t.acknowledgements) << "</acknowledgements>\n";
}

// The parameter's opening tag, with the attributes its type and row call for.
void
WriteOpeningTag(std::ostream & out, const Parameter & p)
{
  out << "    <" << NameOf(ParameterTypeElements, p.type);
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
}

// Slicer's widgets take all three; an open end becomes the wide bound the parser keeps.
void
WriteConstraints(std::ostream & out, const Parameter & p)
{
  const bool integer = p.type == ParameterType::Integer;
  out << "      <constraints>\n"
      << "        <minimum>" << detail::XmlNumber(p, EffectiveMinimum(p)) << "</minimum>\n"
      << "        <maximum>" << detail::XmlNumber(p, EffectiveMaximum(p)) << "</maximum>\n"
      << "        <step>" << detail::XmlNumber(p, p.step > 0 ? p.step : (integer ? 1 : 0.1)) << "</step>\n"
      << "      </constraints>\n";
}

void
WriteParameter(std::ostream & out, const Parameter & p)
{
  WriteOpeningTag(out, p);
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
  if (detail::HasBounds(p))
  {
    WriteConstraints(out, p);
  }
  out << "    </" << NameOf(ParameterTypeElements, p.type) << ">\n";
}
} // namespace

std::string
ParameterTable::Xml() const
{
  std::ostringstream out;
  WriteExecutableHeader(out, *this);
  for (const Group & g : m_Groups)
  {
    out << "  <parameters" << (g.advanced ? " advanced=\"true\"" : "") << ">\n";
    out << "    <label>" << Escape(g.label) << "</label>\n";
    out << "    <description>" << Escape(g.description) << "</description>\n";
    for (const Parameter & p : m_Parameters)
    {
      if (p.group == g.label)
      {
        WriteParameter(out, p);
      }
    }
    out << "  </parameters>\n";
  }
  out << "</executable>\n";
  return out.str();
}

} // namespace cli
} // namespace cfr
