/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrFiducialPattern_h
#define cfrFiducialPattern_h

#include "cfrFiducialCurve.h"

#include "cfrPatternSymmetry.h"

#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>

namespace cfr
{
/** \class Fiducial
 * \brief One named fiducial of a pattern.
 * \ingroup CurveFiducialRegistration
 */
struct Fiducial
{
  std::string   name;
  FiducialCurve curve;
  double        tubeDiameter = 0.0; ///< mm; 0: the pattern's
  double        tolerance = 0.0;    ///< mm: how far the built fiducial may lie from its curve (0: the pattern's)
};

/** \class PatternError
 * \brief A pattern that cannot be used; the message names the source, the field and the fault.
 * \ingroup CurveFiducialRegistration
 */
class PatternError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/** \class FiducialPattern
 * \brief The ordered, named fiducials of one frame, in the device frame (mm), with the
 * diameter of the fiducial tubes. Built-in patterns: "paper" (the seed paper's cylinder,
 * Table 1, the default), "zframe-z001" (the BWH Z-frame), "zframe-z003" (the BRP nine-rod
 * Z-frame), "nlocalizer-3n" (three N-localizers, generic) and "leksell-g" (the Leksell G
 * N-localizer box) and "brw" (the BRW localizer's three N-plates).
 * \ingroup CurveFiducialRegistration
 */
class FiducialPattern
{
public:
  FiducialPattern() = default;
  FiducialPattern(std::string name, double tubeDiameter, std::vector<Fiducial> fiducials);

  const std::string &
  GetName() const
  {
    return m_Name;
  }
  double
  GetTubeDiameter() const
  {
    return m_TubeDiameter;
  }
  const std::vector<Fiducial> &
  GetFiducials() const
  {
    return m_Fiducials;
  }
  std::size_t
  size() const
  {
    return m_Fiducials.size();
  }
  const FiducialCurve &
  Curve(std::size_t i) const
  {
    return m_Fiducials[i].curve;
  }
  /** mm: how far a fiducial of the built frame may lie from its nominal curve (1σ per axis),
   * DefaultTolerance unless the pattern file says otherwise. */
  double
  GetTolerance() const
  {
    return m_Tolerance;
  }
  void
  SetTolerance(double tolerance)
  {
    m_Tolerance = tolerance;
  }
  /** Fiducial i's own tolerance, else the pattern's (mm). */
  double
  ToleranceOf(std::size_t i) const
  {
    return m_Fiducials[i].tolerance > 0 ? m_Fiducials[i].tolerance : m_Tolerance;
  }
  /** The built-ins' tolerance: a machined frame's rods sit within about 0.1 mm of the drawing. */
  static constexpr double DefaultTolerance = 0.1;

  /** Fiducial i's tube diameter: its own, or the pattern's. */
  double
  TubeDiameter(std::size_t i) const
  {
    return m_Fiducials[i].tubeDiameter > 0 ? m_Fiducials[i].tubeDiameter : m_TubeDiameter;
  }
  /** The pattern's symmetry group (FindPatternSymmetries), the identity first; found on first
   * use and shared by the pattern's copies (a pattern does not change once made). */
  const std::vector<PatternSymmetry> &
  Symmetries() const;
  /** The index of the fiducial named `name`, or -1. */
  int
  IndexOf(const std::string & name) const;

  /** Throws PatternError (prefixed by `source`) unless the pattern is usable. */
  void
  Validate(const std::string & source) const;

  /** The seed paper's frame: r = 25 mm, L = 75 mm, one line and four helices (Table 1). */
  static FiducialPattern
  Paper();
  /** The BWH Z-frame z001: seven rods on a 60 mm cube, in the axes of its configuration (as they are). */
  static FiducialPattern
  ZFrame();
  /** The BRP nine-rod Z-frame z003 (prostate robot cover template): three faces of three rods, 6 mm
   * tubes, in its configuration's axes as they are. A half turn about y maps it onto itself. */
  static FiducialPattern
  ZFrameZ003();
  /** A stereotactic-style localizer of three N's (nine rods) on three faces of a box. */
  static FiducialPattern
  NLocalizer();
  /** The Leksell G stereotactic frame's N-localizer box (CT): three N-plates, left, right and
   * anterior, 120 mm tall and wide, 2 mm rods; not symmetric. */
  static FiducialPattern
  LeksellG();
  /** The BRW (Brown-Roberts-Wells) CT localizer: three N-plates, 189 mm tall, on alternate sides
   * of a hexagon of 140 mm sides about the head; a turn of 120° about z and a half turn about
   * each plate's horizontal centre line map it onto itself (6 symmetries). */
  static FiducialPattern
  BRW();
  /** A built-in pattern by name; throws PatternError listing the names for an unknown one. */
  static FiducialPattern
  BuiltIn(const std::string & name);
  static std::vector<std::string>
  BuiltInNames();
  /** The built-in names as text for messages and help: "paper, zframe-z001, …". */
  static std::string
  BuiltInNamesText();

  /** Constants of the paper's frame (section 3). */
  static constexpr double PaperRadius = 25.0;
  static constexpr double PaperLength = 75.0;

private:
  /** The symmetry group once found (std::call_once: patterns are shared across threads). */
  struct SymmetryCache
  {
    std::once_flag               once;
    std::vector<PatternSymmetry> group;
  };

  std::string                    m_Name;
  double                         m_TubeDiameter = 0.0;
  double                         m_Tolerance = DefaultTolerance;
  std::vector<Fiducial>          m_Fiducials;
  std::shared_ptr<SymmetryCache> m_Symmetries = std::make_shared<SymmetryCache>();
};

/** The crossings of an image plane with a pattern at a pose: the forward model.
 * `deviceFromImage` maps image points to device points (x = R y + b, the paper's R, b). */
struct Crossing
{
  int     fiducial = -1;
  double  parameter = 0.0;
  Vector3 imagePoint = Vector3::Zero();
};

/** Every crossing of `plane` (image space) with every fiducial, in pattern order; a fiducial
 * may cross none, once or several times. */
std::vector<Crossing>
ComputeCrossings(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const ImagePlane & plane);

/** What a perfect image of `plane` shows: its crossings as observed points, labelled with their
 * fiducial (the paper's known correspondence) or, with labelled = false, unlabelled. */
SliceObservation
SimulateSlice(const FiducialPattern & pattern, const RigidTransform & deviceFromImage, const ImagePlane & plane,
              bool labelled = true);

} // namespace cfr

#endif
