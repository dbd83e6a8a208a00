/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrFiducialPattern.h"

#include <cmath>
#include <set>
#include <sstream>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

bool
Finite(const Vector3 & v)
{
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}
} // namespace

FiducialPattern::FiducialPattern(std::string name, double tubeDiameter, std::vector<Fiducial> fiducials)
  : m_Name(std::move(name))
  , m_TubeDiameter(tubeDiameter)
  , m_Fiducials(std::move(fiducials))
{}

int
FiducialPattern::IndexOf(const std::string & name) const
{
  for (std::size_t i = 0; i < m_Fiducials.size(); ++i)
  {
    if (m_Fiducials[i].name == name)
    {
      return static_cast<int>(i);
    }
  }
  return -1;
}

void
FiducialPattern::Validate(const std::string & source) const
{
  const auto fail = [&](const std::string & what) { throw PatternError(source + ": " + what); };
  if (!(std::isfinite(m_TubeDiameter) && m_TubeDiameter > 0))
  {
    fail("tube_diameter_mm must be a positive number");
  }
  for (std::size_t i = 0; i < m_Fiducials.size(); ++i)
  {
    if (!(std::isfinite(m_Fiducials[i].tubeDiameter) && m_Fiducials[i].tubeDiameter >= 0))
    {
      fail("fiducials[" + std::to_string(i) + "].tube_diameter must be a positive number");
    }
  }
  if (m_Fiducials.size() < 3)
  {
    fail("a pattern needs at least 3 fiducials to fix a pose; it has " + std::to_string(m_Fiducials.size()));
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < m_Fiducials.size(); ++i)
  {
    const Fiducial &      f = m_Fiducials[i];
    const std::string     where = "fiducials[" + std::to_string(i) + "]";
    const FiducialCurve & c = f.curve;
    if (f.name.empty())
    {
      fail(where + ".name must not be empty");
    }
    if (!names.insert(f.name).second)
    {
      fail(where + ".name: duplicate name \"" + f.name + "\"");
    }
    if (!(Finite(c.GetPoint()) && Finite(c.GetDirection()) && std::isfinite(c.GetS0()) && std::isfinite(c.GetS1())))
    {
      fail(where + " (\"" + f.name + "\"): every number must be finite");
    }
    if (!(c.GetS1() > c.GetS0()))
    {
      fail(where + ".range (\"" + f.name + "\"): the end must be greater than the start");
    }
    if (c.GetKind() == FiducialCurve::Kind::Helix)
    {
      if (!(Finite(c.GetReference()) && std::isfinite(c.GetRadius()) && std::isfinite(c.GetAxialPitch()) &&
            std::isfinite(c.GetAngularRate()) && std::isfinite(c.GetPhase())))
      {
        fail(where + " (\"" + f.name + "\"): every number must be finite");
      }
      if (!(c.GetRadius() > 0))
      {
        fail(where + ".radius (\"" + f.name + "\"): must be positive");
      }
      if (!(c.GetAngularRate() > 0))
      {
        fail(where + ".angular_rate (\"" + f.name + "\"): must be positive (handedness gives the sense)");
      }
      if (c.GetAxialPitch() == 0)
      {
        fail(where + ".axial_pitch (\"" + f.name + "\"): must not be zero (a helix must advance along its axis)");
      }
    }
  }
}

FiducialPattern
FiducialPattern::Paper()
{
  const double r = PaperRadius, L = PaperLength, a = L / (2 * Pi);
  const double omega[4] = { 60.0 / 360.0, 57.0 / 360.0, 63.0 / 360.0, 53.0 / 360.0 };       // Table 1
  const double beta[4] = { 70 * Pi / 180, 110 * Pi / 180, 250 * Pi / 180, 290 * Pi / 180 }; // Table 1
  const FiducialCurve::Handedness hand[4] = { FiducialCurve::Handedness::Left,
                                              FiducialCurve::Handedness::Right,
                                              FiducialCurve::Handedness::Left,
                                              FiducialCurve::Handedness::Right };
  std::vector<Fiducial>           f;
  f.push_back({ "line1", FiducialCurve::Line(Vector3(r, 0, 0), Vector3::UnitZ(), 0.0, L) });
  for (int i = 0; i < 4; ++i)
  {
    f.push_back(
      { "helix" + std::to_string(i + 2),
        FiducialCurve::Helix(
          Vector3::Zero(), Vector3::UnitZ(), Vector3::UnitX(), r, a, omega[i], beta[i], hand[i], 0.0, 2 * Pi) });
  }
  // The paper gives no tube size; 3 mm is a common MR/CT marker tube.
  return FiducialPattern("paper", 3.0, std::move(f));
}

FiducialPattern
FiducialPattern::ZFrame()
{
  const double          h = 30.0;
  const Vector3         ends[8] = { { h, -h, -h }, { h, -h, h }, { h, h, -h },   { h, h, h },
                                    { -h, h, -h }, { -h, h, h }, { -h, -h, -h }, { -h, -h, h } };
  std::vector<Fiducial> f;
  for (int i = 0; i < 7; ++i)
  {
    f.push_back({ "rod" + std::to_string(i + 1), FiducialCurve::Segment(ends[i], ends[i + 1]) });
  }
  // The rods measure 5.9 mm across in the real z001 MR image (shared/data/zframe).
  return FiducialPattern("zframe-z001", 6.0, std::move(f));
}

FiducialPattern
FiducialPattern::NLocalizer()
{
  // Three N-localizers (two upright rods and the diagonal between them) on the left, right and
  // front faces of a 190 × 190 × 120 mm box; generic dimensions, not a vendor's drawing.
  const double          w = 95.0, e = 60.0, top = 120.0;
  std::vector<Fiducial> f;
  const auto            addN = [&](const std::string & face, const Vector3 & origin, const Vector3 & across) {
    const Vector3 a = origin - e * across, b = origin + e * across, up(0, 0, top);
    f.push_back({ face + "-a", FiducialCurve::Segment(a, a + up) });
    f.push_back({ face + "-diagonal", FiducialCurve::Segment(a + up, b) });
    f.push_back({ face + "-b", FiducialCurve::Segment(b, b + up) });
  };
  addN("left", Vector3(-w, 0, 0), Vector3::UnitY());
  addN("right", Vector3(w, 0, 0), Vector3::UnitY());
  addN("front", Vector3(0, w, 0), Vector3::UnitX());
  return FiducialPattern("nlocalizer-3n", 3.0, std::move(f));
}

FiducialPattern
FiducialPattern::ZFrameZ003()
{
  // The BRP cover template's nine rods in its configuration's own axes, as they are
  // (shared/data/frames/README.md): SlicerZFrameRegistration and the BRP robot use these axes.
  const Vector3         ends[9][2] = { { { 61, 35, 35 }, { 61, 35, -35 } },      { { 61, 35, -35 }, { 61, -35, 35 } },
                                       { { 61, -35, 35 }, { 61, -35, -35 } },    { { 35, -115, 35 }, { 35, -115, -35 } },
                                       { { 35, -115, -35 }, { -35, -115, 35 } }, { { -35, -115, 35 }, { -35, -115, -35 } },
                                       { { -61, -35, 35 }, { -61, -35, -35 } },  { { -61, -35, -35 }, { -61, 35, 35 } },
                                       { { -61, 35, 35 }, { -61, 35, -35 } } };
  std::vector<Fiducial> f;
  for (int i = 0; i < 9; ++i)
  {
    f.push_back({ "rod" + std::to_string(i + 1), FiducialCurve::Segment(ends[i][0], ends[i][1]) });
  }
  // Filled tubes of about 6 mm in MR.
  return FiducialPattern("zframe-z003", 6.0, std::move(f));
}

FiducialPattern
FiducialPattern::LeksellG()
{
  // Three N-plates, 120 mm tall and wide, centred on the box (shared/data/frames/README.md): x
  // toward the patient's left, y posterior, z superior.
  struct Rod
  {
    const char * name;
    Vector3      from, to;
  };
  const Rod             rods[9] = { { "left-A", { -95, 60, -60 }, { -95, 60, 60 } },
                                    { "left-diagonal", { -95, 60, 60 }, { -95, -60, -60 } },
                                    { "left-C", { -95, -60, -60 }, { -95, -60, 60 } },
                                    { "anterior-D", { -60, -115, -60 }, { -60, -115, 60 } },
                                    { "anterior-diagonal", { -60, -115, 60 }, { 60, -115, -60 } },
                                    { "anterior-F", { 60, -115, -60 }, { 60, -115, 60 } },
                                    { "right-G", { 95, 60, -60 }, { 95, 60, 60 } },
                                    { "right-diagonal", { 95, 60, 60 }, { 95, -60, -60 } },
                                    { "right-I", { 95, -60, -60 }, { 95, -60, 60 } } };
  std::vector<Fiducial> f;
  for (const Rod & r : rods)
  {
    f.push_back({ r.name, FiducialCurve::Segment(r.from, r.to) });
  }
  // The rods show as bright dots of about 2 mm in CT.
  return FiducialPattern("leksell-g", 2.0, std::move(f));
}

FiducialPattern
FiducialPattern::BRW()
{
  // The BRW localizer as greydongilmore/trajectoryGuideModules (helpers/helpers.py) gives it, in
  // its coordinates: rods 189 mm tall (z from -86 to 103) at the corners (±70, ±121.25) and
  // (±140, 0) of a hexagon, three N-plates on alternate sides, each named and lettered as there
  // (rods a and c, the diagonal between them rising counter-clockwise seen from +z).
  const double          zBottom = -86, zTop = 103, x = 70, y = 121.25, far = 140;
  std::vector<Fiducial> f;
  const auto            addN = [&](const std::string & plate, const Vector3 & a, const Vector3 & c, bool aAtBottom) {
    const Vector3 low = zBottom * Vector3::UnitZ(), high = zTop * Vector3::UnitZ();
    f.push_back({ plate + "-a", FiducialCurve::Segment(a + low, a + high) });
    f.push_back({ plate + "-diagonal",
                  aAtBottom ? FiducialCurve::Segment(a + low, c + high) : FiducialCurve::Segment(c + low, a + high) });
    f.push_back({ plate + "-c", FiducialCurve::Segment(c + low, c + high) });
  };
  addN("localizer1", Vector3(-x, y, 0), Vector3(-far, 0, 0), true);
  addN("localizer2", Vector3(far, 0, 0), Vector3(x, y, 0), true);
  addN("localizer3", Vector3(x, -y, 0), Vector3(-x, -y, 0), false);
  // Thin rods as Leksell's: bright dots of about 2 mm in CT.
  return FiducialPattern("brw", 2.0, std::move(f));
}

const std::vector<PatternSymmetry> &
FiducialPattern::Symmetries() const
{
  std::call_once(m_Symmetries->once, [this] { m_Symmetries->group = FindPatternSymmetries(*this); });
  return m_Symmetries->group;
}

std::vector<std::string>
FiducialPattern::BuiltInNames()
{
  return { "paper", "zframe-z001", "zframe-z003", "nlocalizer-3n", "leksell-g", "brw" };
}

std::string
FiducialPattern::BuiltInNamesText()
{
  std::string text;
  for (const std::string & name : BuiltInNames())
  {
    text += (text.empty() ? "" : ", ") + name;
  }
  return text;
}

FiducialPattern
FiducialPattern::BuiltIn(const std::string & name)
{
  if (name == "paper")
  {
    return Paper();
  }
  if (name == "zframe-z001")
  {
    return ZFrame();
  }
  if (name == "zframe-z003")
  {
    return ZFrameZ003();
  }
  if (name == "nlocalizer-3n")
  {
    return NLocalizer();
  }
  if (name == "leksell-g")
  {
    return LeksellG();
  }
  if (name == "brw")
  {
    return BRW();
  }
  throw PatternError("unknown built-in pattern \"" + name + "\"; the built-in patterns are " + BuiltInNamesText() +
                     " (or give the path of a pattern file)");
}

std::vector<Crossing>
ComputeCrossings(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const ImagePlane & plane)
{
  // Intersect in the device frame, where the curves live, then map the points back.
  const Vector3         q = deviceFromImage(plane.origin);
  const Vector3         n = deviceFromImage.R * plane.Normal();
  const RigidTransform  imageFromDevice = deviceFromImage.Inverse();
  std::vector<Crossing> out;
  for (std::size_t i = 0; i < pattern.size(); ++i)
  {
    for (double s : pattern.Curve(i).PlaneCrossings(q, n))
    {
      out.push_back({ static_cast<int>(i), s, imageFromDevice(pattern.Curve(i).Position(s)) });
    }
  }
  return out;
}

SliceObservation
SimulateSlice(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const ImagePlane & plane,
              bool labelled)
{
  SliceObservation slice;
  slice.plane = plane;
  for (const Crossing & c : ComputeCrossings(pattern, deviceFromImage, plane))
  {
    ObservedPoint p;
    p.position = c.imagePoint;
    p.label = labelled ? c.fiducial : -1;
    slice.points.push_back(p);
  }
  return slice;
}

} // namespace cfr
