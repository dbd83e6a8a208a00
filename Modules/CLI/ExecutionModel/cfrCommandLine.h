/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrCommandLine_h
#define cfrCommandLine_h

#include "cfrGeometry.h"
#include "cfrOrientedBox.h"

#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** The exit codes of the tools (docs/slicer.md lists them): one per kind of failure, so a
 * script can tell a typo from a scan without fiducials. */
enum ExitCode : int
{
  ExitSuccess = 0,
  ExitInternalError = 1,      ///< a bug: please report it
  ExitBadArguments = 2,       ///< unknown flag, bad value, missing or conflicting options
  ExitUnreadableInput = 3,    ///< an input file (image, points, pattern, transform) cannot be read
  ExitNoFiducials = 4,        ///< no frame found: no fiducial cross-section, or none the pattern explains beyond chance
  ExitRegistrationFailed = 5, ///< the pattern does not fit, or no pose (failed, not converged, under-determined)
  ExitRegistrationAmbiguous = 6, ///< several poses fit about equally well (report and QC written, no transform)
  ExitOutputFailed = 7,          ///< an output file cannot be written
  ExitSearchSpent = 8,           ///< the search's budget or --timeLimit ran out before it could end
  ExitRobotUnreachable = 71,     ///< the robot's OpenIGTLink server cannot be reached (after one retry)
  ExitRobotSendFailed = 72       ///< connected to the robot, but sending the registration failed
};

/** \class ToolError
 * \brief A failure the user can act on: the exit code and a message naming the input and
 * what to do.
 * \ingroup CurveFiducialRegistration
 */
class ToolError : public std::runtime_error
{
public:
  ToolError(ExitCode code, const std::string & message)
    : std::runtime_error(message)
    , m_Code(code)
  {}
  ExitCode
  GetCode() const
  {
    return m_Code;
  }

private:
  ExitCode m_Code;
};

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

/** \class Arguments
 * \brief Parsed values by parameter name; defaults fill what was not given.
 * \ingroup CurveFiducialRegistration
 */
class Arguments
{
public:
  bool
  Has(const std::string & name) const; ///< given on the command line (not just defaulted)
  std::string
  GetString(const std::string & name) const;
  double
  GetDouble(const std::string & name) const;
  int
  GetInt(const std::string & name) const;
  bool
  GetBool(const std::string & name) const;
  std::vector<double>
  GetNumbers(const std::string & name) const; ///< the numbers of one Point/Region/FloatVector value
  std::vector<Vector3>
  GetPoints(const std::string & name) const; ///< every value of a (multiple) Point parameter
  OrientedBox
  GetRegion(const std::string & name) const; ///< a Region parameter's box (call only when Has(name))

  bool        helpRequested = false;
  bool        xmlRequested = false;
  bool        versionRequested = false;
  int         count = 0;           ///< how many parameters were given
  int         tokens = 0;          ///< how many command-line arguments there were at all (argc - 1)
  std::string returnParameterFile; ///< --returnparameterfile: where the return parameters go

  std::map<std::string, std::vector<std::string>> given;
  std::map<std::string, std::string>              defaults;
};

class ParameterTable;

/** \class ReturnValues
 * \brief The values of a tool's return parameters, set by the tool's body as it learns them
 * and written by RunTool to --returnparameterfile. Each setter checks that the table declares
 * the name as a return parameter of that type (std::logic_error otherwise: a bug).
 * \ingroup CurveFiducialRegistration
 */
class ReturnValues
{
public:
  explicit ReturnValues(const ParameterTable & table)
    : m_Table(&table)
  {}
  void
  SetString(const std::string & name, const std::string & value);
  void
  SetInteger(const std::string & name, long long value);
  void
  SetFloat(const std::string & name, double value); ///< shortest exact decimal; "nan" when not finite
  void
  SetBoolean(const std::string & name, bool value);
  void
  SetFloats(const std::string & name, const std::vector<double> & values); ///< a FloatVector, comma-separated
  bool
  Has(const std::string & name) const
  {
    return m_Values.count(name) > 0;
  }
  /** "name = value" lines, one per return parameter of the table in its order; those not set
   * are written empty, so Slicer clears what an earlier run showed. */
  std::string
  Text() const;

private:
  void
  Store(const std::string & name, ParameterType type, std::string value);

  const ParameterTable *             m_Table;
  std::map<std::string, std::string> m_Values;
};

/** \class ParameterTable
 * \brief The one description of a tool's parameters, from which come the parser, the
 * --help text and the SlicerExecutionModel XML (so they cannot drift apart).
 * \ingroup CurveFiducialRegistration
 */
class ParameterTable
{
public:
  std::string executable; ///< file name, no dot
  std::string title, category, description, acknowledgements, documentationUrl;
  // The same for every tool of the project (CFR_VERSION comes from CMake's project version).
  std::string version = CFR_VERSION;
  std::string contributor = "CurveFiducialRegistration contributors";
  std::string license = "Apache 2.0";

  /** Start a parameter group (a <parameters> block, a --help section). */
  void
  AddGroup(const std::string & label, const std::string & description, bool advanced = false);
  /** Add a parameter to the current group; throws std::logic_error on a duplicate name or
   * flag, a row without a long flag that is not a return parameter, or an Integer/Float row
   * whose default or bounds are not numbers of its type (Slicer reads integers with
   * QString::toInt: "1e+06" would be 0). */
  Parameter &
  Add(Parameter parameter);

  /** Parse argv; throws ToolError(ExitBadArguments) naming the flag and what is expected.
   * --help/-h, --xml and --version set the matching fields. */
  Arguments
  Parse(int argc, const char * const * argv) const;

  std::string
  Xml() const;
  std::string
  Usage() const;

  const std::vector<Parameter> &
  GetParameters() const
  {
    return m_Parameters;
  }
  const Parameter *
  Find(const std::string & name) const;

private:
  struct Group
  {
    std::string label, description;
    bool        advanced = false;
  };
  std::vector<Group>     m_Groups;
  std::vector<Parameter> m_Parameters;
};

/** Numbers separated by commas (or spaces), e.g. "1.5,-2,3"; throws std::invalid_argument. */
std::vector<double>
ParseNumberList(const std::string & text);

/** The bounds a parameter's values must keep, as the parser checks them and the XML's
 * <constraints> state them: the given ones, or else wide ones (for an Integer, 3D Slicer's own
 * default range, ±(2^31 - 1)/100). */
double
EffectiveMinimum(const Parameter & p);
double
EffectiveMaximum(const Parameter & p);

/** Run a tool: parse `argv` by `table`, answer --xml, --help and --version, else call `body`.
 * Every error ends as its message on standard error and its exit code. With
 * `usageWhenEmpty`, no arguments at all print the usage and exit with ExitBadArguments.
 * With --returnparameterfile, what the body set in its ReturnValues is written there once
 * the body has returned or thrown (atomically); a file that cannot be written turns a
 * success into ExitOutputFailed. */
int
RunTool(const ParameterTable & table, int argc, const char * const * argv,
        const std::function<int(const Arguments &, ReturnValues &)> & body, bool usageWhenEmpty = false);
/** The same for a tool without return parameters. */
int
RunTool(const ParameterTable & table, int argc, const char * const * argv,
        const std::function<int(const Arguments &)> & body, bool usageWhenEmpty = false);

} // namespace cli
} // namespace cfr

#endif
