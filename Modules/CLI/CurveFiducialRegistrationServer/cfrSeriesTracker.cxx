/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrSeriesTracker.h"

#include "cfrFileUtilities.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace cfr
{
namespace cli
{
namespace fs = std::filesystem;

namespace
{
// The outcome of the tool's exit code, for the log.
std::string
OutcomeName(int code)
{
  switch (code)
  {
    case ExitSuccess:
      return "registered";
    case ExitBadArguments:
      return "bad-arguments";
    case ExitUnreadableInput:
      return "unreadable-series";
    case ExitNoFiducials:
      return "no-frame";
    case ExitRegistrationFailed:
      return "registration-failed";
    case ExitRegistrationAmbiguous:
      return "ambiguous";
    case ExitOutputFailed:
      return "output-failed";
    case ExitSearchSpent:
      return "search-spent";
    case ExitRobotUnreachable:
      return "robot-unreachable";
    case ExitRobotSendFailed:
      return "robot-send-failed";
    default:
      return "internal-error";
  }
}

std::string
Seconds(double s)
{
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << s << " s";
  return out.str();
}

// The tool's refusal in its log (its "error:" line), or empty.
std::string
ToolMessage(const std::string & logPath)
{
  std::ifstream     in(logPath);
  const std::string marker = ": error: ";
  for (std::string line; std::getline(in, line);)
  {
    const auto at = line.find(marker);
    if (at != std::string::npos)
    {
      return line.substr(at + marker.size());
    }
  }
  return {};
}

std::string
Count(std::size_t received, int declared)
{
  return std::to_string(received) + (declared > 0 ? " of " + std::to_string(declared) : "");
}
} // namespace

std::string
UtcNow()
{
  const auto        now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto        ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm           utc{};
  gmtime_r(&t, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%S", &utc);
  std::ostringstream out;
  out << text << '.' << std::setw(3) << std::setfill('0') << ms << 'Z';
  return out.str();
}

std::string
SafeName(const std::string & text)
{
  std::string name = text.empty() ? "unnamed" : text;
  for (char & c : name)
  {
    const bool safe =
      (c >= '0' && c <= '9') || (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '.' || c == '-' || c == '_';
    c = safe ? c : '_';
  }
  return name == "." || name == ".." ? "_" + name : name;
}

ServerLog::ServerLog(const std::string & path)
  : m_Path(path)
{}

void
ServerLog::Write(const std::string & line)
{
  std::string oneLine = line; // DCMTK's condition texts hold line breaks
  std::replace(oneLine.begin(), oneLine.end(), '\n', ' ');
  const std::lock_guard<std::mutex> lock(m_Mutex);
  const std::string                 text = UtcNow() + " " + oneLine + "\n";
  std::fwrite(text.data(), 1, text.size(), stdout);
  std::fflush(stdout);
  std::ofstream file(m_Path, std::ios::app);
  file << text << std::flush;
}

SeriesTracker::SeriesTracker(const ServerSettings & settings, ServerLog & log, Registrar registrar)
  : m_Settings(settings)
  , m_Log(log)
  , m_Registrar(std::move(registrar))
{}

SeriesTracker::Series &
SeriesTracker::Begin(const std::string & seriesUID, const std::string & callingAE)
{
  auto found = m_Latest.find(seriesUID);
  if (found != m_Latest.end() && found->second->state == State::Receiving)
  {
    return *found->second;
  }
  auto           series = std::make_unique<Series>();
  const int      previous = found == m_Latest.end() ? 0 : found->second->attempt;
  const fs::path base = fs::path(m_Settings.outputDirectory) / SafeName(seriesUID);
  series->attempt = previous + 1;
  std::error_code error;
  while (fs::exists(base / std::to_string(series->attempt), error))
  {
    ++series->attempt; // a folder a previous run of the node left
  }
  const fs::path folder = base / std::to_string(series->attempt);
  for (const char * sub : { "instances", ".incoming" })
  {
    if (!fs::create_directories(folder / sub, error) && error)
    {
      throw std::runtime_error("cannot create " + (folder / sub).string() + ": " + error.message());
    }
  }
  series->uid = seriesUID;
  series->folder = folder.string();
  series->callingAE = callingAE;
  if (previous > 0)
  {
    m_Log.Write("series " + seriesUID + " re-sent by " + callingAE + ": registered again into " + series->folder);
  }
  m_All.push_back(std::move(series));
  m_Latest[seriesUID] = m_All.back().get();
  return *m_All.back();
}

std::string
SeriesTracker::Store(const std::string & seriesUID, const std::string & sopInstanceUID, int declared,
                     const std::string & callingAE, const std::function<void(const std::string & path)> & write)
{
  Series * series = nullptr;
  {
    const std::lock_guard<std::mutex> lock(m_Mutex);
    series = &Begin(seriesUID, callingAE);
    series->declared = std::max(series->declared, declared);
    series->callingAE = callingAE;
  }
  const std::string name = SafeName(sopInstanceUID) + ".dcm";
  const std::string temporary = series->folder + "/.incoming/" + name;
  const std::string path = series->folder + "/instances/" + name;
  try
  {
    write(temporary);
  }
  catch (...)
  {
    std::remove(temporary.c_str());
    throw;
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0)
  {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    throw std::runtime_error("cannot rename into " + path + ": " + reason);
  }
  const std::lock_guard<std::mutex> lock(m_Mutex);
  if (series->state == State::Receiving)
  {
    series->instances.insert(sopInstanceUID);
    series->last = Clock::now();
  }
  m_Wake.notify_all();
  return series->folder;
}

SeriesTracker::Series *
SeriesTracker::NextComplete(Clock::time_point now)
{
  for (auto & series : m_All)
  {
    Series & s = *series;
    if (s.state != State::Receiving || s.instances.empty())
    {
      continue;
    }
    const bool quiet = std::chrono::duration<double>(now - s.last).count() >= m_Settings.quietTime;
    if (s.declared > 0 && static_cast<int>(s.instances.size()) >= s.declared)
    {
      return &s;
    }
    if (s.declared == 0 && quiet)
    {
      return &s;
    }
    if (s.declared > 0 && quiet && !s.waitingNoted)
    {
      s.waitingNoted = true;
      m_Log.Write("series " + s.uid + " from " + s.callingAE + " instances=" + Count(s.instances.size(), s.declared) +
                  " outcome=waiting (quiet for " + Seconds(m_Settings.quietTime) +
                  " with instances missing; registered when the rest arrive) folder=" + s.folder);
    }
  }
  return nullptr;
}

void
SeriesTracker::Register(Series & s)
{
  const std::string output = s.folder + "/registration";
  std::error_code   error;
  fs::remove(s.folder + "/.incoming", error); // empty once every instance is in place
  fs::create_directories(output, error);
  const double waited = std::chrono::duration<double>(Clock::now() - s.last).count();
  const auto   start = Clock::now();
  int code = m_Registrar(ToolCommandLine(m_Settings, s.folder + "/instances", output), s.folder + "/registration.log");
  std::string robot;
  if (code == ExitSuccess && m_RobotHandOff)
  {
    std::tie(code, robot) = m_RobotHandOff(s.uid, output);
  }
  const std::string outcome = robot.rfind("refused", 0) == 0 ? "robot-refused" : OutcomeName(code);
  const double      took = std::chrono::duration<double>(Clock::now() - start).count();
  std::string       line = "series " + s.uid + " from " + s.callingAE +
                     " instances=" + Count(s.instances.size(), s.declared) + " attempt=" + std::to_string(s.attempt) +
                     " outcome=" + outcome + " (exit " + std::to_string(code) + ")";
  line += " latency=" + Seconds(waited + took) + " (registration " + Seconds(took) + ")";
  if (!robot.empty())
  {
    line += " robot=" + robot;
  }
  else if (code != ExitSuccess)
  {
    line += " nothing sent";
  }
  WriteOutcome(s, code, outcome, waited + took, robot);
  m_Log.Write(line + " folder=" + s.folder);
}

void
SeriesTracker::WriteOutcome(const Series & s, int code, const std::string & outcome, double latency,
                            const std::string & robot)
{
  nlohmann::json record = { { "series_instance_uid", s.uid },
                            { "calling_ae_title", s.callingAE },
                            { "attempt", s.attempt },
                            { "instances", s.instances.size() },
                            { "declared_instances", s.declared },
                            { "outcome", outcome },
                            { "exit_code", code },
                            { "message", ToolMessage(s.folder + "/registration.log") },
                            { "latency_seconds", latency },
                            { "files", nlohmann::json::array() } };
  if (!robot.empty())
  {
    record["robot"] = robot;
  }
  std::error_code error;
  for (const auto & entry : fs::directory_iterator(s.folder + "/registration", error))
  {
    record["files"].push_back("registration/" + entry.path().filename().string());
  }
  try
  {
    WriteFileAtomically(s.folder + "/outcome.json", record.dump(2) + "\n");
  }
  catch (const std::exception & e)
  {
    m_Log.Write("series " + s.uid + ": the outcome record cannot be written: " + e.what());
  }
}

void
SeriesTracker::LeaveIncomplete(Series & s)
{
  std::ostringstream note;
  note << "Not registered: the node stopped at " << UtcNow() << " with " << Count(s.instances.size(), s.declared)
       << " instances of series " << s.uid << " from " << s.callingAE << ", not known to be complete.\n"
       << "The instances in instances/ are whole. To register them:\n  CurveFiducialRegistration";
  for (const std::string & token : ToolCommandLine(m_Settings, s.folder + "/instances", s.folder + "/registration"))
  {
    if (token != "CurveFiducialRegistration")
    {
      note << " '" << token << "'";
    }
  }
  note << "\n";
  std::string where = s.folder + "/NOT-REGISTERED.txt";
  try
  {
    WriteFileAtomically(where, note.str());
  }
  catch (const std::exception & e)
  {
    where = std::string("(no note: ") + e.what() + ")";
  }
  m_Log.Write("series " + s.uid + " from " + s.callingAE + " instances=" + Count(s.instances.size(), s.declared) +
              " attempt=" + std::to_string(s.attempt) + " outcome=left-unregistered (node stopping) note=" + where +
              " folder=" + s.folder);
}

void
SeriesTracker::Run()
{
  std::unique_lock<std::mutex> lock(m_Mutex);
  while (true)
  {
    if (Series * s = NextComplete(Clock::now()))
    {
      s->state = State::Registering;
      lock.unlock();
      Register(*s);
      lock.lock();
      s->state = State::Done;
      continue;
    }
    if (m_Stopping)
    {
      break;
    }
    m_Wake.wait_for(lock, std::chrono::milliseconds(100));
  }
  for (auto & series : m_All)
  {
    if (series->state == State::Receiving && !series->instances.empty())
    {
      LeaveIncomplete(*series);
    }
  }
}

void
SeriesTracker::Stop()
{
  const std::lock_guard<std::mutex> lock(m_Mutex);
  m_Stopping = true;
  m_Wake.notify_all();
}

} // namespace cli
} // namespace cfr
