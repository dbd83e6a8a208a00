/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrServerSettings_h
#define cfrServerSettings_h

#include "cfrCommandLine.h"

#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** \class RobotSessionSettings
 * \brief The BRP robot whose calibration session the node holds (--igtlProtocol brp).
 * \ingroup CurveFiducialRegistration */
struct RobotSessionSettings
{
  std::string host; ///< empty: the node holds no session
  int         port = 0;
  int         headerVersion = 1;
  double      replyTimeout = 5; ///< seconds each reply is awaited
};

/** \class ServerSettings
 * \brief What the node was started with: its DICOM identity, where series go, when a series is
 * complete, and the registration tool's own arguments, given to it for every series.
 * \ingroup CurveFiducialRegistration */
struct ServerSettings
{
  std::string              aeTitle = "CFR";
  int                      port = 11112;
  std::vector<std::string> callingAETitles; ///< accepted peers; empty: any
  std::string              outputDirectory;
  double                   quietTime = 10;     ///< seconds without a new instance that end a series
  bool                     qcPicture = true;   ///< the tool writes its QC picture for every series
  std::vector<std::string> registrationTokens; ///< the tool's flags and values, as on its command line
  RobotSessionSettings     robot;              ///< with brp: the node sends, not the tool
};

/** The server's parameter table: its own rows, then the registration tool's (those that do not
 * name the input or an output file, which the node sets for each series). */
ParameterTable
ServerParameters();

/** `argv` with the tokens of the --config file (if any) before the command line's own; a key the
 * command line gives again is left to the command line. ToolError naming the file and the key. */
std::vector<std::string>
ArgumentsWithConfig(int argc, const char * const * argv, const ParameterTable & table);

/** The settings from parsed arguments; checks them (ToolError). */
ServerSettings
SettingsFromArguments(const Arguments & args, const ParameterTable & table);

/** The registration tool's command line for one series: its folder in, its outputs in `outputFolder`. */
std::vector<std::string>
ToolCommandLine(const ServerSettings & settings, const std::string & seriesFolder, const std::string & outputFolder);

} // namespace cli
} // namespace cfr

#endif
