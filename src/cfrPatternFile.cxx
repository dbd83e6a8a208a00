/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPatternFile.h"

#include "cfrFileUtilities.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace cfr
{
namespace
{
using Json = nlohmann::json;
constexpr double       Pi = 3.14159265358979323846;
constexpr const char * FormatName = "curve-fiducial-pattern";
constexpr int          FormatVersion = 1;
constexpr double       NumberLimit = 1e6;

// Reads one JSON object, naming `where` in every complaint, and refuses unread fields.
class Reader
{
public:
  Reader(const Json & object, std::string source, std::string where)
    : m_Object(object)
    , m_Source(std::move(source))
    , m_Where(std::move(where))
  {
    if (!m_Object.is_object())
    {
      Fail(m_Where, "must be a JSON object");
    }
  }

  [[noreturn]] void
  Fail(const std::string & field, const std::string & what) const
  {
    throw PatternError(m_Source + ": " + field + ": " + what);
  }
  // Every number of a pattern is a length (mm), an angle or a rate: beyond ±1e6 it is no frame's,
  // and refusing it keeps the forward model's products finite.
  double
  InRange(const std::string & field, double v) const
  {
    if (!std::isfinite(v))
    {
      Fail(field, "must be a finite number");
    }
    if (std::abs(v) > NumberLimit)
    {
      std::ostringstream what;
      what << "is out of range (" << v << "): the numbers of a pattern must lie within ±" << NumberLimit;
      Fail(field, what.str());
    }
    return v;
  }
  std::string
  Field(const std::string & key) const
  {
    return m_Where.empty() ? key : m_Where + "." + key;
  }
  bool
  Has(const std::string & key) const
  {
    return m_Object.contains(key);
  }
  const Json &
  Get(const std::string & key)
  {
    if (!Has(key))
    {
      Fail(Field(key), "missing");
    }
    m_Read.insert(key);
    return m_Object.at(key);
  }
  double
  Number(const std::string & key)
  {
    const Json & j = Get(key);
    if (!j.is_number())
    {
      Fail(Field(key), "must be a number");
    }
    return InRange(Field(key), j.get<double>());
  }
  std::string
  String(const std::string & key)
  {
    const Json & j = Get(key);
    if (!j.is_string())
    {
      Fail(Field(key), "must be a string");
    }
    return j.get<std::string>();
  }
  std::vector<double>
  Numbers(const std::string & key, std::size_t count)
  {
    const Json & j = Get(key);
    if (!j.is_array() || j.size() != count)
    {
      Fail(Field(key), "must be an array of " + std::to_string(count) + " numbers");
    }
    std::vector<double> v;
    for (const Json & e : j)
    {
      if (!e.is_number())
      {
        Fail(Field(key), "must hold numbers only");
      }
      v.push_back(InRange(Field(key), e.get<double>()));
    }
    return v;
  }
  Vector3
  Point(const std::string & key)
  {
    const std::vector<double> v = Numbers(key, 3);
    return { v[0], v[1], v[2] };
  }
  Vector3
  Direction(const std::string & key)
  {
    const Vector3 d = Point(key);
    if (d.cwiseAbs().maxCoeff() == 0)
    {
      Fail(Field(key), "must not be a zero-length vector");
    }
    return d; // FiducialCurve normalises it (without underflow for tiny components)
  }
  void
  RefuseUnread() const
  {
    for (auto it = m_Object.begin(); it != m_Object.end(); ++it)
    {
      if (!m_Read.count(it.key()))
      {
        Fail(Field(it.key()), "unknown field (check its spelling against docs/pattern-format.md)");
      }
    }
  }

private:
  const Json &          m_Object;
  std::string           m_Source;
  std::string           m_Where;
  std::set<std::string> m_Read;
};

FiducialCurve
ParseCurve(Reader & r)
{
  const std::string type = r.String("type");
  if (type == "line")
  {
    if (r.Has("from") || r.Has("to"))
    {
      const Vector3 from = r.Point("from"), to = r.Point("to");
      if (!((to - from).norm() > 0))
      {
        r.Fail(r.Field("to"), "must differ from \"from\" (a zero-length line)");
      }
      return FiducialCurve::Segment(from, to);
    }
    const Vector3             p = r.Point("point");
    const Vector3             v = r.Direction("direction");
    const std::vector<double> range = r.Numbers("range", 2);
    return FiducialCurve::Line(p, v, range[0], range[1]);
  }
  if (type == "helix")
  {
    const Vector3 c = r.Point("center");
    const Vector3 axis = r.Direction("axis");
    const Vector3 ref = r.Direction("reference");
    if (!(UnitVector(ref).cross(UnitVector(axis)).norm() > 1e-9))
    {
      r.Fail(r.Field("reference"), "must not be parallel to the axis");
    }
    const double radius = r.Number("radius");
    if (!(radius > 0))
    {
      r.Fail(r.Field("radius"), "must be positive");
    }
    const double pitch = r.Number("axial_pitch");
    const double rate = r.Number("angular_rate");
    if (r.Has("phase") && r.Has("phase_deg"))
    {
      r.Fail(r.Field("phase_deg"), "give phase (radians) or phase_deg, not both");
    }
    const double      phase = r.Has("phase_deg") ? r.Number("phase_deg") * Pi / 180 : r.Number("phase");
    const std::string hand = r.String("handedness");
    if (hand != "left" && hand != "right")
    {
      r.Fail(r.Field("handedness"), "must be \"left\" or \"right\", not \"" + hand + "\"");
    }
    const std::vector<double> range = r.Numbers("range", 2);
    return FiducialCurve::Helix(c,
                                axis,
                                ref,
                                radius,
                                pitch,
                                rate,
                                phase,
                                hand == "left" ? FiducialCurve::Handedness::Left : FiducialCurve::Handedness::Right,
                                range[0],
                                range[1]);
  }
  r.Fail(r.Field("type"), "must be \"line\" or \"helix\", not \"" + type + "\"");
}

// Where the parser is, so a number that overflows (1e999) can be named by its field.
class ParsePosition
{
public:
  // The parser's callback: follows every object, array, key and array element.
  bool
  Follow(Json::parse_event_t event, Json & parsed)
  {
    using E = Json::parse_event_t;
    if ((event == E::object_start || event == E::array_start || event == E::value) && !m_Path.empty() &&
        m_Path.back().array)
    {
      ++m_Path.back().index;
    }
    if (event == E::object_start || event == E::array_start)
    {
      m_Path.push_back({ event == E::array_start, "", -1 });
    }
    else if ((event == E::object_end || event == E::array_end) && !m_Path.empty())
    {
      m_Path.pop_back();
    }
    else if (event == E::key && !m_Path.empty())
    {
      m_Path.back().key = parsed.get<std::string>();
    }
    return true;
  }
  // The field being read, as the Reader names it ("fiducials[2].radius").
  std::string
  Field() const
  {
    std::string field;
    for (std::size_t i = 0; i < m_Path.size(); ++i)
    {
      if (m_Path[i].array && i + 1 < m_Path.size())
      {
        field += "[" + std::to_string(m_Path[i].index) + "]";
      }
      else if (!m_Path[i].array && !m_Path[i].key.empty())
      {
        field += (field.empty() ? "" : ".") + m_Path[i].key;
      }
    }
    return field;
  }

private:
  struct Frame
  {
    bool        array;
    std::string key;
    int         index;
  };
  std::vector<Frame> m_Path;
};

// The file's JSON, its text checked first (cfrFileUtilities.h: PrepareTextInput).
Json
ParseJson(const std::string & jsonText, const std::string & source)
{
  ParsePosition     position;
  std::string       text = jsonText;
  const std::string problem = PrepareTextInput(text);
  if (!problem.empty())
  {
    throw PatternError(source + ": " + problem);
  }
  try
  {
    return Json::parse(
      text, [&position](int, Json::parse_event_t event, Json & parsed) { return position.Follow(event, parsed); });
  }
  catch (const Json::out_of_range &)
  {
    throw PatternError(source + ": " + position.Field() + ": is out of range: it overflows a double");
  }
  catch (const Json::exception & e)
  {
    throw PatternError(source + ": not valid JSON: " + e.what());
  }
}

// The header: this format, its version, and millimetres if units are given.
void
CheckFormat(Reader & top)
{
  if (top.String("format") != FormatName)
  {
    top.Fail("format", std::string("must be \"") + FormatName + "\"");
  }
  const double version = top.Number("version");
  if (version != FormatVersion)
  {
    top.Fail("version", "this library reads version " + std::to_string(FormatVersion));
  }
  if (top.Has("units") && top.String("units") != "mm")
  {
    top.Fail("units", "must be \"mm\"");
  }
}

// The optional "tolerance_mm" of the pattern or of one fiducial: 0 when absent.
double
Tolerance(Reader & r)
{
  if (!r.Has("tolerance_mm"))
  {
    return 0.0;
  }
  const double t = r.Number("tolerance_mm");
  if (!(t > 0))
  {
    r.Fail(r.Field("tolerance_mm"), "must be positive (mm: how far the built fiducial may lie from its curve)");
  }
  return t;
}

std::vector<Fiducial>
ParseFiducials(Reader & top, const std::string & source)
{
  const Json & list = top.Get("fiducials");
  if (!list.is_array())
  {
    top.Fail("fiducials", "must be an array");
  }
  std::vector<Fiducial> fiducials;
  for (std::size_t i = 0; i < list.size(); ++i)
  {
    Reader            r(list[i], source, "fiducials[" + std::to_string(i) + "]");
    const std::string fname = r.String("name");
    FiducialCurve     curve = ParseCurve(r);
    double            tube = 0.0; // the pattern's
    if (r.Has("tube_diameter_mm"))
    {
      tube = r.Number("tube_diameter_mm");
      if (!(tube > 0))
      {
        r.Fail(r.Field("tube_diameter_mm"), "must be positive (leave it out for the pattern's tube_diameter_mm)");
      }
    }
    const double tolerance = Tolerance(r);
    r.RefuseUnread();
    fiducials.push_back({ fname, curve, tube, tolerance });
  }
  return fiducials;
}
} // namespace

FiducialPattern
ParsePattern(const std::string & jsonText, const std::string & source)
{
  const Json root = ParseJson(jsonText, source);
  Reader     top(root, source, "");
  CheckFormat(top);
  const std::string     name = top.String("name");
  const double          tube = top.Number("tube_diameter_mm");
  const double          tolerance = Tolerance(top);
  std::vector<Fiducial> fiducials = ParseFiducials(top, source);
  top.RefuseUnread();
  FiducialPattern pattern(name, tube, std::move(fiducials));
  if (tolerance > 0)
  {
    pattern.SetTolerance(tolerance);
  }
  pattern.Validate(source);
  return pattern;
}

FiducialPattern
ReadPatternFile(const std::string & path)
{
  std::ifstream in(path);
  if (!in)
  {
    throw PatternError(path + ": cannot open the pattern file");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return ParsePattern(text.str(), path);
}

std::string
PatternToJson(const FiducialPattern & pattern)
{
  using Ordered = nlohmann::ordered_json; // fields in the documented order
  const auto         array = [](const Vector3 & v) { return Ordered::array({ v.x(), v.y(), v.z() }); };
  std::ostringstream out;
  out << "{\n  \"format\": \"" << FormatName << "\",\n  \"version\": " << FormatVersion
      << ",\n  \"name\": " << Ordered(pattern.GetName()).dump()
      << ",\n  \"units\": \"mm\",\n  \"tube_diameter_mm\": " << Ordered(pattern.GetTubeDiameter()).dump();
  if (pattern.GetTolerance() != FiducialPattern::DefaultTolerance)
  {
    out << ",\n  \"tolerance_mm\": " << Ordered(pattern.GetTolerance()).dump();
  }
  out << ",\n  \"fiducials\": [";
  const char * separator = "\n    ";
  for (const Fiducial & f : pattern.GetFiducials())
  {
    const FiducialCurve & c = f.curve;
    Ordered               j;
    j["name"] = f.name;
    if (c.GetKind() == FiducialCurve::Kind::Line)
    {
      j["type"] = "line";
      j["point"] = array(c.GetPoint());
      j["direction"] = array(c.GetDirection());
    }
    else
    {
      j["type"] = "helix";
      j["center"] = array(c.GetPoint());
      j["axis"] = array(c.GetDirection());
      j["reference"] = array(c.GetReference());
      j["radius"] = c.GetRadius();
      j["axial_pitch"] = c.GetAxialPitch();
      j["angular_rate"] = c.GetAngularRate();
      j["phase"] = c.GetPhase();
      j["handedness"] = c.GetHandedness() == FiducialCurve::Handedness::Left ? "left" : "right";
    }
    j["range"] = Ordered::array({ c.GetS0(), c.GetS1() });
    if (f.tubeDiameter > 0)
    {
      j["tube_diameter_mm"] = f.tubeDiameter;
    }
    if (f.tolerance > 0)
    {
      j["tolerance_mm"] = f.tolerance;
    }
    out << separator << j.dump(); // one fiducial a line
    separator = ",\n    ";
  }
  out << "\n  ]\n}\n";
  return out.str();
}

void
WritePatternFile(const FiducialPattern & pattern, const std::string & path)
{
  try
  {
    WriteFileAtomically(path, PatternToJson(pattern));
  }
  catch (const std::runtime_error & e)
  {
    throw PatternError(e.what());
  }
}

FiducialPattern
LoadPattern(const std::string & nameOrPath)
{
  for (const std::string & name : FiducialPattern::BuiltInNames())
  {
    if (nameOrPath == name)
    {
      return FiducialPattern::BuiltIn(name);
    }
  }
  if (!std::ifstream(nameOrPath))
  {
    throw PatternError(nameOrPath + ": neither a built-in pattern (" + FiducialPattern::BuiltInNamesText() +
                       ") nor a readable pattern file");
  }
  return ReadPatternFile(nameOrPath);
}

} // namespace cfr
