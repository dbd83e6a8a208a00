/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrServerTool.h"

#include "cfrPacsOutput.h"
#include "cfrRegistrationTool.h"
#include "cfrRobotSession.h"
#include "cfrServerSettings.h"
#include "cfrStorageNode.h"

#include "dcmtk/oflog/oflog.h"

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <memory>
#include <pthread.h>
#include <thread>

namespace cfr
{
namespace cli
{
namespace
{
/** \class RedirectedStreams
 * \brief std::cout and std::cerr into one file while the tool runs (the node's own log lines
 * do not use them), restored on destruction.
 * \ingroup CurveFiducialRegistration */
class RedirectedStreams
{
public:
  explicit RedirectedStreams(std::streambuf * into)
    : m_Out(std::cout.rdbuf(into))
    , m_Err(std::cerr.rdbuf(into))
  {}
  RedirectedStreams(const RedirectedStreams &) = delete;
  RedirectedStreams &
  operator=(const RedirectedStreams &) = delete;
  ~RedirectedStreams()
  {
    std::cout.flush();
    std::cerr.flush();
    std::cout.rdbuf(m_Out);
    std::cerr.rdbuf(m_Err);
  }

private:
  std::streambuf * m_Out;
  std::streambuf * m_Err;
};

// One series through the registration tool's own pipeline, in this process; its messages (the
// summary, or the refusal and its advice) into `logPath`.
int
RegisterSeries(const std::vector<std::string> & commandLine, const std::string & logPath, const std::string & aeTitle)
{
  std::ofstream log(logPath);
  for (const std::string & token : commandLine)
  {
    log << (&token == &commandLine.front() ? "" : " ") << token;
  }
  log << "\n\n";
  std::vector<const char *> argv;
  for (const std::string & token : commandLine)
  {
    argv.push_back(token.c_str());
  }
  const RedirectedStreams redirected(log.rdbuf());
  try
  {
    return RunRegistrationTool(static_cast<int>(argv.size()), argv.data(), nullptr, NodeRegistrationOutputs(aeTitle));
  }
  catch (const std::exception & e)
  {
    std::cerr << "CurveFiducialRegistration: internal error: " << e.what() << std::endl;
    return ExitInternalError;
  }
}

// A converged series' calibration (its report's) to the node's robot session.
std::pair<int, std::string>
SendToRobot(RobotSession & robot, const std::string & uid, const std::string & outputFolder)
{
  try
  {
    return robot.Send(uid, CalibrationFromReport(outputFolder + "/report.json"));
  }
  catch (const std::runtime_error & e)
  {
    return { ExitRobotSendFailed, std::string("not sent: ") + e.what() };
  }
}

sigset_t
StopSignals()
{
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  return set;
}

// Waits for SIGTERM or SIGINT (blocked in every thread, so only this one takes them) until `done`.
void
WatchSignals(std::atomic<bool> & stop, const std::atomic<bool> & done, ServerLog & log)
{
  const sigset_t        set = StopSignals();
  const struct timespec tick = { 0, 200 * 1000 * 1000 };
  while (!done)
  {
    const int signal = sigtimedwait(&set, nullptr, &tick);
    if (signal > 0 && !stop)
    {
      log.Write(std::string("stopping on ") + (signal == SIGTERM ? "SIGTERM" : "SIGINT") +
                ": no new association; the one in progress and the series in flight are finished");
      stop = true;
    }
  }
}

int
Serve(const ServerSettings & settings)
{
  const sigset_t signals = StopSignals();
  pthread_sigmask(SIG_BLOCK, &signals, nullptr); // before any thread starts, so all inherit it
  OFLog::configure(OFLogger::ERROR_LOG_LEVEL);
  // Nagle's algorithm against DICOM's small PDUs costs tens of milliseconds an instance on
  // loopback; DCMTK disables it on its sockets when TCP_NODELAY is set.
  setenv("TCP_NODELAY", "1", 0);
  ServerLog         log(settings.outputDirectory + "/server.log");
  std::atomic<bool> stop{ false }, done{ false };
  SeriesTracker tracker(settings, log, [&settings](const std::vector<std::string> & line, const std::string & path) {
    return RegisterSeries(line, path, settings.aeTitle);
  });
  std::unique_ptr<RobotSession> robot;
  if (!settings.robot.host.empty())
  {
    robot = std::make_unique<RobotSession>(settings.robot, log);
    tracker.SetRobotHandOff(
      [&robot](const std::string & uid, const std::string & folder) { return SendToRobot(*robot, uid, folder); });
    robot->Start();
  }
  std::thread       watcher(WatchSignals, std::ref(stop), std::cref(done), std::ref(log));
  std::thread       worker([&tracker] { tracker.Run(); });
  auto              node = std::make_unique<StorageNode>(settings, tracker, log, stop);
  const OFCondition opened = node->openListenPort();
  std::string       failure;
  if (opened.good())
  {
    log.Write("listening as " + settings.aeTitle + " on port " + std::to_string(settings.port) + ", series into " +
              settings.outputDirectory);
    const OFCondition ended = node->acceptAssociations();
    if (!stop && ended.bad())
    {
      failure = std::string("the network failed: ") + ended.text();
    }
  }
  else
  {
    failure = "--port " + std::to_string(settings.port) + " cannot be opened (" + opened.text() +
              "): another program may listen there; choose another --port";
  }
  node.reset(); // closes the port: nothing new is accepted while the series in flight end
  tracker.Stop();
  worker.join();
  robot.reset(); // closes the robot's session once no series can reach it
  done = true;
  watcher.join();
  if (!failure.empty())
  {
    log.Write("stopped: " + failure);
    throw ToolError(opened.good() ? ExitInternalError : ExitBadArguments, failure);
  }
  log.Write("stopped");
  return ExitSuccess;
}
} // namespace

int
RunRegistrationServer(int argc, const char * const * argv)
{
  const ParameterTable     table = ServerParameters();
  std::vector<std::string> tokens;
  try
  {
    tokens = ArgumentsWithConfig(argc, argv, table);
  }
  catch (const ToolError & e)
  {
    std::cerr << table.executable << ": error: " << e.what() << std::endl;
    return e.GetCode();
  }
  std::vector<const char *> withConfig;
  for (const std::string & token : tokens)
  {
    withConfig.push_back(token.c_str());
  }
  return RunTool(
    table,
    static_cast<int>(withConfig.size()),
    withConfig.data(),
    [&table](const Arguments & args) -> int { return Serve(SettingsFromArguments(args, table)); },
    true);
}

} // namespace cli
} // namespace cfr
