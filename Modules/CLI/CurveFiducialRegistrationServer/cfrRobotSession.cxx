/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobotSession.h"

#include "cfrToolError.h"
#include "itkOpenIGTLinkTransformSender.h"

#include <nlohmann/json.hpp>

#include <fstream>
#include <stdexcept>

namespace cfr
{
namespace cli
{
namespace
{
constexpr double ConnectSeconds = 2; // per attempt: a robot on the local network answers at once
constexpr int    QuickAttempts = 5;  // a second apart, then every SlowDelay
constexpr auto   QuickDelay = std::chrono::seconds(1);
constexpr auto   SlowDelay = std::chrono::seconds(5);
constexpr auto   WatchPeriod = std::chrono::milliseconds(200); // a break is seen within this
} // namespace

RobotSession::RobotSession(const RobotSessionSettings & s, ServerLog & log)
  : m_Robot(s.host, s.port, s.headerVersion, s.replyTimeout, ConnectSeconds)
  , m_Log(log)
{}

RobotSession::~RobotSession()
{
  this->Stop();
}

void
RobotSession::Start()
{
  m_NextAttempt = Clock::now();
  m_Thread = std::thread([this] { this->Run(); });
}

void
RobotSession::Stop()
{
  if (!m_Thread.joinable())
  {
    return;
  }
  m_Stopping = true;
  m_Wake.notify_all();
  m_Thread.join();
  const std::lock_guard<std::mutex> lock(m_Mutex);
  const bool                        wasOpen = m_Robot.IsOpen();
  m_Robot.Close();
  m_Log.Write(std::string("robot session closed") + (wasOpen ? "" : " (it was not connected)") +
              ": the robot resets its calibration" +
              (m_HasPending ? "; the calibration of series " + m_PendingSeries + " was never sent" : ""));
}

void
RobotSession::Run()
{
  std::unique_lock<std::mutex> lock(m_Mutex);
  while (!m_Stopping)
  {
    if (m_Robot.IsOpen())
    {
      const std::string why = m_Robot.Check();
      if (!why.empty())
      {
        this->Lost(why, false);
      }
    }
    if (!m_Robot.IsOpen() && Clock::now() >= m_NextAttempt)
    {
      this->Reconnect();
    }
    m_Wake.wait_for(lock, WatchPeriod);
  }
}

void
RobotSession::Lost(const std::string & why, bool afterSending)
{
  m_Robot.Close();
  m_Log.Write("robot connection lost: " + m_Robot.GetServer() + ": " + why + "; reconnecting");
  m_Failures = afterSending ? m_Failures + 1 : 0;
  m_NextAttempt = Clock::now() + (m_Failures < QuickAttempts ? QuickDelay : SlowDelay);
}

void
RobotSession::Reconnect()
{
  try
  {
    m_Robot.Open();
  }
  catch (const itk::ExceptionObject & e)
  {
    if (m_Failures++ == 0)
    {
      m_Log.Write(std::string("robot unreachable: ") + e.GetDescription() +
                  "; trying again every second, then every 5 s; calibrations are sent once it answers");
    }
    m_NextAttempt = Clock::now() + (m_Failures < QuickAttempts ? QuickDelay : SlowDelay);
    return;
  }
  const bool        first = !m_EverOpen;
  const std::string sent = this->Resend();
  m_EverOpen = true;
  if (!m_Robot.IsOpen())
  {
    return; // lost again while sending: logged, the next attempt is due
  }
  m_Failures = 0;
  m_Log.Write(
    std::string(first ? "robot session open with " + m_Robot.GetServer() + " (START_UP, CALIBRATION)" : "reconnected") +
    (sent.empty() ? "" : ", " + sent));
}

std::string
RobotSession::Resend()
{
  if (!m_HasPending && !m_HasLast)
  {
    return std::string();
  }
  const bool        pending = m_HasPending;
  const std::string what = pending ? "calibration of series " + m_PendingSeries + " sent: " : "calibration re-sent: ";
  try
  {
    m_Robot.Calibrate(pending ? m_Pending : m_Last);
  }
  catch (const itk::OpenIGTLinkRobotRefusal & e)
  {
    m_HasPending = false; // refused for good: not offered again
    return what + "refused: " + e.GetDescription();
  }
  catch (const itk::ExceptionObject & e)
  {
    this->Lost(e.GetDescription(), true);
    return std::string();
  }
  if (pending)
  {
    m_Last = m_Pending;
    m_HasLast = true;
    m_HasPending = false;
  }
  return what + "accepted";
}

std::pair<int, std::string>
RobotSession::Send(const std::string & series, const MatrixType & imageFromFrame)
{
  const std::lock_guard<std::mutex> lock(m_Mutex);
  if (m_Robot.IsOpen())
  {
    try
    {
      m_Robot.Calibrate(imageFromFrame);
      m_Last = imageFromFrame;
      m_HasLast = true;
      m_HasPending = false;
      return { ExitSuccess, "accepted" };
    }
    catch (const itk::OpenIGTLinkRobotRefusal & e)
    {
      return { ExitRobotSendFailed, std::string("refused: ") + e.GetDescription() };
    }
    catch (const itk::ExceptionObject & e)
    {
      this->Lost(e.GetDescription(), false);
    }
  }
  m_Pending = imageFromFrame;
  m_PendingSeries = series;
  m_HasPending = true; // the robot holds one calibration: the latest series' replaces an earlier
  m_Wake.notify_all();
  return { ExitSuccess, "pending (the robot is not connected: sent when it is)" };
}

itk::BRPRobotConnection::MatrixType
CalibrationFromReport(const std::string & reportPath)
{
  std::ifstream  in(reportPath);
  nlohmann::json report;
  try
  {
    in >> report;
  }
  catch (const nlohmann::json::exception & e)
  {
    throw std::runtime_error("the report " + reportPath + " cannot be read: " + e.what());
  }
  const nlohmann::json & m = report.contains("image_from_robot") ? report["image_from_robot"] : nlohmann::json();
  if (!m.is_array() || m.size() != 4)
  {
    throw std::runtime_error("the report " + reportPath + " has no 4x4 image_from_robot");
  }
  itk::BRPRobotConnection::MatrixType out;
  for (unsigned int r = 0; r < 4; ++r)
  {
    for (unsigned int c = 0; c < 4; ++c)
    {
      const double ras = r < 2 ? -1.0 : 1.0; // LPS to RAS on the image side, as the tool sends it
      out(r, c) = (r < 3 ? ras : 1.0) * m.at(r).at(c).get<double>();
    }
  }
  return out;
}

} // namespace cli
} // namespace cfr
