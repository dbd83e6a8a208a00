/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrSeriesTracker_h
#define cfrSeriesTracker_h

#include "cfrServerSettings.h"

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** \class ServerLog
 * \brief The node's log: one line per association and per series, on standard output and
 * appended to <outputDirectory>/server.log, each line written whole.
 * \ingroup CurveFiducialRegistration */
class ServerLog
{
public:
  explicit ServerLog(const std::string & path);
  void
  Write(const std::string & line);

private:
  std::mutex  m_Mutex;
  std::string m_Path;
};

/** \class SeriesTracker
 * \brief The series being received: each instance stored under its series' folder (under a
 * temporary name, then renamed), each series registered by the tool's pipeline once complete
 * (the count it declares reached, or else the quiet time passed), a re-sent series into a new
 * numbered folder. Instances come from the network thread; Run() registers on its own thread.
 * \ingroup CurveFiducialRegistration */
class SeriesTracker
{
public:
  using Clock = std::chrono::steady_clock;
  using Registrar = std::function<int(const std::vector<std::string> & commandLine, const std::string & logPath)>;

  /** After a registration that converged: the exit code and a note of what the robot did with it. */
  using RobotHandOff =
    std::function<std::pair<int, std::string>(const std::string & seriesUID, const std::string & outputFolder)>;

  SeriesTracker(const ServerSettings & settings, ServerLog & log, Registrar registrar);
  /** The node's own robot session (brp) takes each converged registration. */
  void
  SetRobotHandOff(RobotHandOff handOff)
  {
    m_RobotHandOff = std::move(handOff);
  }
  /** Stores one instance: `write` writes the file at the path it is given; `declared` is the
   * series' declared number of instances (0: none). Throws std::runtime_error (the reason) when
   * the file cannot be stored. Returns the series' folder. */
  std::string
  Store(const std::string & seriesUID, const std::string & sopInstanceUID, int declared, const std::string & callingAE,
        const std::function<void(const std::string & path)> & write);
  /** Registers complete series until Stop(); then those complete, and leaves the others with a note. */
  void
  Run();
  void
  Stop();

private:
  enum class State
  {
    Receiving,
    Registering,
    Done
  };
  struct Series
  {
    std::string           uid, folder, callingAE;
    int                   attempt = 0, declared = 0;
    std::set<std::string> instances;
    Clock::time_point     last;
    State                 state = State::Receiving;
    bool                  waitingNoted = false;
  };
  Series &
  Begin(const std::string & seriesUID, const std::string & callingAE);
  /** A series complete by its declared count, or without one quiet since the quiet time. */
  Series *
  NextComplete(Clock::time_point now);
  void
  Register(Series & series);
  /** <folder>/outcome.json: the series, the tool's exit code and message, the files written. */
  void
  WriteOutcome(const Series & series, int code, const std::string & outcome, double latency, const std::string & robot);
  void
  LeaveIncomplete(Series & series);

  ServerSettings                       m_Settings;
  ServerLog &                          m_Log;
  Registrar                            m_Registrar;
  RobotHandOff                         m_RobotHandOff;
  std::mutex                           m_Mutex;
  std::condition_variable              m_Wake;
  std::vector<std::unique_ptr<Series>> m_All;    ///< every attempt, in order of arrival
  std::map<std::string, Series *>      m_Latest; ///< by Series Instance UID: its latest attempt
  bool                                 m_Stopping = false;
};

/** The current UTC time as ISO 8601 (the log's first field). */
std::string
UtcNow();

/** `text` with every character outside [A-Za-z0-9._-] replaced, for a file or folder name. */
std::string
SafeName(const std::string & text);

} // namespace cli
} // namespace cfr

#endif
