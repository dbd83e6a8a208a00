/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrServerSettings.h"

#include "cfrPacsOutput.h"
#include "cfrPatternFile.h"
#include "cfrRegistrationTool.h"
#include "itkOpenIGTLinkTransformSender.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <unistd.h>

namespace cfr
{
namespace cli
{
namespace
{
// The tool's rows the node fills itself for each series: the input and the output files.
const std::set<std::string> &
NodeSetRows()
{
  static const std::set<std::string> rows = { "inputVolume",       "seriesUID",      "pointsFile",
                                              "outputTransform",   "outputReport",   "outputVolume",
                                              "resampleSpacing",   "resampleRegion", "resampleGrid",
                                              "volumeCompression", "qcPicture",      "outputRegistrationObject",
                                              "progress" };
  return rows;
}

void
AddNodeParameters(ParameterTable & t)
{
  Parameter p;
  t.AddGroup("DICOM node", "Where the node listens, whom it accepts and where series go.");
  p = { "config",
        "config",
        0,
        ParameterType::File,
        "input",
        "Configuration file",
        "A JSON object whose keys are this tool's long flags (\"port\": 11112, \"pattern\": \"zframe-z001\", "
        "\"target\": [[0,0,0]]); the command line overrides it." };
  p.fileExtensions = ".json";
  t.Add(p);
  p = {
    "aeTitle", "aeTitle", 0, ParameterType::String, "", "AE title", "The node's own AE title (at most 16 characters)."
  };
  p.defaultValue = "CFR";
  t.Add(p);
  p = { "port", "port", 0, ParameterType::Integer, "", "Port", "The TCP port the node listens on." };
  p.defaultValue = "11112";
  p.hasMinimum = true;
  p.minimum = 1;
  p.hasMaximum = true;
  p.maximum = 65535;
  t.Add(p);
  p = { "callingAETitles",
        "callingAE",
        0,
        ParameterType::String,
        "",
        "Accepted calling AE titles",
        "A scanner allowed to send (repeat for each); an association from any other is refused. None given: any." };
  p.multiple = true;
  t.Add(p);
  p = { "outputDirectory",
        "outputDirectory",
        0,
        ParameterType::Directory,
        "output",
        "Output folder",
        "Where each series is stored and registered: <folder>/<Series Instance UID>/<n>/ (created if missing)." };
  t.Add(p);
  p = { "quietTime",
        "quietTime",
        0,
        ParameterType::Float,
        "",
        "Quiet time (s)",
        "A series that does not declare its number of instances is complete after this many seconds without a new "
        "one." };
  p.defaultValue = "10";
  p.hasMinimum = true;
  p.minimum = 0.1;
  p.hasMaximum = true;
  p.maximum = 3600;
  t.Add(p);
  p = { "skipQCPicture",
        "skipQCPicture",
        0,
        ParameterType::Boolean,
        "",
        "No QC picture",
        "Write no QC picture: on a 512 x 512 x 200 CT it takes most of the time from the last instance to the "
        "transform written (docs/performance.md)." };
  t.Add(p);
}

// A JSON value as the command-line tokens of `flag`.
void
AppendConfigValue(const nlohmann::json & value, const Parameter & p, std::vector<std::string> & tokens)
{
  const std::string flag = "--" + p.longFlag;
  const auto        text = [](const nlohmann::json & v) { return v.is_string() ? v.get<std::string>() : v.dump(); };
  const auto        joined = [&](const nlohmann::json & list) {
    std::string s;
    for (const auto & v : list)
    {
      s += (s.empty() ? "" : ",") + text(v);
    }
    return s;
  };
  if (value.is_boolean())
  {
    tokens.push_back(flag + "=" + (value.get<bool>() ? "true" : "false"));
    return;
  }
  if (!value.is_array())
  {
    tokens.insert(tokens.end(), { flag, text(value) });
    return;
  }
  const bool listOfValues = p.multiple && (value.empty() || value[0].is_array() || value[0].is_string());
  if (!listOfValues)
  {
    tokens.insert(tokens.end(), { flag, joined(value) }); // one point or vector
    return;
  }
  for (const auto & v : value)
  {
    tokens.insert(tokens.end(), { flag, v.is_array() ? joined(v) : text(v) });
  }
}

std::string
ConfigPath(int argc, const char * const * argv)
{
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--config" && i + 1 < argc)
    {
      return argv[i + 1];
    }
    if (a.rfind("--config=", 0) == 0)
    {
      return a.substr(9);
    }
  }
  return {};
}

bool
GivenOnCommandLine(int argc, const char * const * argv, const std::string & longFlag)
{
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--" + longFlag || a.rfind("--" + longFlag + "=", 0) == 0)
    {
      return true;
    }
  }
  return false;
}

nlohmann::json
ReadConfig(const std::string & path)
{
  std::ifstream in(path);
  if (!in)
  {
    throw ToolError(ExitUnreadableInput, "--config " + path + " cannot be read; give a JSON file");
  }
  nlohmann::json config;
  try
  {
    in >> config;
  }
  catch (const nlohmann::json::exception & e)
  {
    throw ToolError(ExitUnreadableInput, "--config " + path + " is not JSON: " + e.what());
  }
  if (!config.is_object())
  {
    throw ToolError(ExitUnreadableInput, "--config " + path + " must hold one JSON object of flags and values");
  }
  return config;
}

// The outputs' arguments checked as the tool checks them for every series (the robot's host
// resolved, --pacs read), so that a typo is refused at start.
void
CheckToolArguments(const ServerSettings & s)
{
  RegistrationOutputs            outputs = NodeRegistrationOutputs(s.aeTitle);
  const std::vector<std::string> line = ToolCommandLine(s, s.outputDirectory, s.outputDirectory + "/check");
  std::vector<const char *>      argv;
  for (const std::string & token : line)
  {
    argv.push_back(token.c_str());
  }
  const Arguments toolArgs = RegistrationParameters(outputs).Parse(static_cast<int>(argv.size()), argv.data());
  RunInputs       inputs;
  inputs.input = s.outputDirectory;
  outputs.Read(toolArgs, inputs);
}

bool
IsWritableDirectory(const std::string & path)
{
  std::error_code error;
  std::filesystem::create_directories(path, error);
  return std::filesystem::is_directory(path) && access(path.c_str(), W_OK | X_OK) == 0;
}
// The tool's rows given to the node, as the tool's own tokens.
void
AddRegistrationTokens(const Arguments & args, const ParameterTable & table, ServerSettings & s)
{
  for (const Parameter & p : table.GetParameters())
  {
    if (p.group != "Registration" || !args.given.count(p.name))
    {
      continue;
    }
    for (const std::string & value : args.given.at(p.name))
    {
      s.registrationTokens.push_back("--" + p.longFlag + "=" + value);
    }
  }
}

// With brp the node holds the robot's session and sends each calibration itself: the tool's
// OpenIGTLink flags leave the per-series command line (after the tool has checked them).
void
TakeRobotSession(const Arguments & args, ServerSettings & s)
{
  if (args.GetString("igtlProtocol") != "brp" || args.GetString("igtlServer").empty())
  {
    return;
  }
  if (!args.GetString("robotFromDevice").empty())
  {
    throw ToolError(ExitBadArguments,
                    "--igtlProtocol brp sends the BRP robot image_from_frame (its kinematics hold the frame's "
                    "pose): leave out --robotFromDevice");
  }
  auto sender = itk::OpenIGTLinkTransformSender::New();
  sender->SetServer(args.GetString("igtlServer")); // checked with the tool's arguments
  s.robot.host = sender->GetHostname();
  s.robot.port = sender->GetPort();
  s.robot.headerVersion = args.GetString("igtlHeaderVersion") == "2" ? 2 : 1;
  s.robot.replyTimeout = args.GetDouble("igtlTimeout");
  s.registrationTokens.erase(std::remove_if(s.registrationTokens.begin(),
                                            s.registrationTokens.end(),
                                            [](const std::string & t) { return t.rfind("--igtl", 0) == 0; }),
                             s.registrationTokens.end());
}
} // namespace

ParameterTable
ServerParameters()
{
  ParameterTable t;
  t.executable = "CurveFiducialRegistrationServer";
  t.title = "Curve Fiducial Registration Server";
  t.category = "Registration";
  t.description =
    "A DICOM storage node (C-STORE SCP) beside the scanner: it stores each series as it arrives and, once the "
    "series is complete, registers it to the robot as CurveFiducialRegistration does (transform, report, QC "
    "picture, DICOM registration object; optionally sent to the robot). Runs until SIGTERM or SIGINT.";
  t.acknowledgements = "DICOM networking by DCMTK (OFFIS).";
  AddNodeParameters(t);
  const ParameterTable tool = RegistrationParameters(NodeRegistrationOutputs("CFR"));
  t.AddGroup("Registration", "As for CurveFiducialRegistration (docs/slicer.md), for every series.");
  for (Parameter p : tool.GetParameters())
  {
    if (p.IsReturnParameter() || NodeSetRows().count(p.name))
    {
      continue;
    }
    p.group.clear();
    if (p.name == "igtlProtocol")
    {
      p.description += " This node holds the brp session while it runs: it connects at its start, sends each "
                       "converged series' calibration on that connection, and after a break reconnects and sends "
                       "the last accepted calibration again (docs/server.md).";
    }
    t.Add(p);
  }
  return t;
}

std::vector<std::string>
ArgumentsWithConfig(int argc, const char * const * argv, const ParameterTable & table)
{
  std::vector<std::string> tokens{ argc > 0 ? argv[0] : "CurveFiducialRegistrationServer" };
  const std::string        path = ConfigPath(argc, argv);
  if (!path.empty())
  {
    const nlohmann::json config = ReadConfig(path); // items() refers into it
    for (const auto & item : config.items())
    {
      const std::string key = item.key(); // a lambda below captures it (not a structured binding)
      const auto &      rows = table.GetParameters();
      const auto row = std::find_if(rows.begin(), rows.end(), [&](const Parameter & p) { return p.longFlag == key; });
      if (row == rows.end() || key == "config")
      {
        throw ToolError(ExitBadArguments,
                        "--config " + path + ": unknown key \"" + key +
                          "\"; the keys are this tool's long flags without dashes (--help)");
      }
      if (!GivenOnCommandLine(argc, argv, key))
      {
        AppendConfigValue(item.value(), *row, tokens);
      }
    }
  }
  tokens.insert(tokens.end(), argv + std::min(argc, 1), argv + argc);
  return tokens;
}

ServerSettings
SettingsFromArguments(const Arguments & args, const ParameterTable & table)
{
  ServerSettings s;
  s.aeTitle = args.GetString("aeTitle");
  if (s.aeTitle.empty() || s.aeTitle.size() > 16)
  {
    throw ToolError(ExitBadArguments, "--aeTitle \"" + s.aeTitle + "\": an AE title has 1 to 16 characters");
  }
  s.port = args.GetInt("port");
  if (args.given.count("callingAETitles"))
  {
    s.callingAETitles = args.given.at("callingAETitles");
  }
  s.outputDirectory = args.GetString("outputDirectory");
  if (s.outputDirectory.empty())
  {
    throw ToolError(ExitBadArguments, "no --outputDirectory: give the folder where series are stored and registered");
  }
  if (!IsWritableDirectory(s.outputDirectory))
  {
    throw ToolError(ExitOutputFailed,
                    "--outputDirectory " + s.outputDirectory +
                      " cannot be created or written; give a folder this user may write");
  }
  s.quietTime = args.GetDouble("quietTime");
  s.qcPicture = !args.GetBool("skipQCPicture");
  try
  {
    LoadPattern(args.GetString("pattern")); // refused now, not at the first patient's series
  }
  catch (const PatternError & e)
  {
    throw ToolError(ExitBadArguments, std::string("--pattern: ") + e.what());
  }
  AddRegistrationTokens(args, table, s);
  CheckToolArguments(s);
  TakeRobotSession(args, s);
  return s;
}


std::vector<std::string>
ToolCommandLine(const ServerSettings & settings, const std::string & seriesFolder, const std::string & outputFolder)
{
  std::vector<std::string> line{ "CurveFiducialRegistration",
                                 "--input",
                                 seriesFolder,
                                 "--outputTransform",
                                 outputFolder + "/image_from_robot.tfm",
                                 "--report",
                                 outputFolder + "/report.json",
                                 "--outputRegistrationObject",
                                 outputFolder + "/registration.dcm",
                                 "--progress",
                                 "none" };
  if (settings.qcPicture)
  {
    line.insert(line.end(), { "--qcPicture", outputFolder + "/qc.png" });
  }
  line.insert(line.end(), settings.registrationTokens.begin(), settings.registrationTokens.end());
  return line;
}

} // namespace cli
} // namespace cfr
