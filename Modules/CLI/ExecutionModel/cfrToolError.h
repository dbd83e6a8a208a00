/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrToolError_h
#define cfrToolError_h

#include <stdexcept>
#include <string>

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

} // namespace cli
} // namespace cfr

#endif
