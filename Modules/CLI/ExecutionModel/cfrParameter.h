/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrParameter_h
#define cfrParameter_h

#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** The SlicerExecutionModel parameter types we use. */
enum class ParameterType
{
  Boolean,
  Integer,
  Float,
  String,
  StringEnumeration,
  Image,
  Transform,
  File,
  Directory,
  Point,  ///< "x,y,z", LPS mm
  Region, ///< centre and half-widths, LPS mm, then optionally the 3x3 axes (15 numbers): an OrientedBox
  FloatVector
};

/** \class Parameter
 * \brief One row of the parameter table: everything the parser, --help and --xml need.
 *
 * A row with channel "output", no flags and a simple type (Boolean, Integer, Float, String,
 * FloatVector) is a return parameter, as SlicerExecutionModel defines it: not on the command
 * line, but written by the tool, as "name = value", to the file Slicer names with
 * --returnparameterfile; Slicer shows it in the module after the run.
 * \ingroup CurveFiducialRegistration
 */
struct Parameter
{
  std::string              name;     ///< SlicerExecutionModel name, and the key for Arguments
  std::string              longFlag; ///< without the dashes; empty for a return parameter
  char                     flag = 0; ///< one-letter flag, 0 for none
  ParameterType            type = ParameterType::String;
  std::string              channel; ///< "input", "output" or "" for plain values
  std::string              label;
  std::string              description;
  std::string              defaultValue;
  std::vector<std::string> elements; ///< StringEnumeration choices
  bool                     multiple = false;
  std::string              fileExtensions; ///< e.g. ".tfm,.h5,.mat"
  std::string              reference;      ///< an image parameter's name (transforms, output images)
  bool                     hasMinimum = false, hasMaximum = false;
  double                   minimum = 0, maximum = 0, step = 0;
  bool                     advanced = false; ///< in the "Advanced" group of --help
  std::string              group;            ///< filled by ParameterTable::Add

  bool
  IsReturnParameter() const
  {
    return channel == "output" && longFlag.empty() && flag == 0;
  }
};

/** The bounds a parameter's values must keep, as the parser checks them and the XML's
 * <constraints> state them: the given ones, or else wide ones (for an Integer, 3D Slicer's own
 * default range, ±(2^31 - 1)/100). */
double
EffectiveMinimum(const Parameter & p);
double
EffectiveMaximum(const Parameter & p);

} // namespace cli
} // namespace cfr

#endif
