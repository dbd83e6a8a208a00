/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkBRPCalibrationSession.h"

#include "itkOpenIGTLinkTransformSender.h"
#include "itkOpenIGTLinkWire.h"

#include "igtlStatusMessage.h"
#include "igtlStringMessage.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

namespace itk
{
using namespace igtlwire;

BRPCalibrationSession::BRPCalibrationSession(int fd, const std::string & server, int headerVersion, int milliseconds)
  : m_Fd(fd)
  , m_Server(server)
  , m_HeaderVersion(headerVersion)
  , m_Milliseconds(milliseconds)
  , m_Id(unsigned(std::time(nullptr)) % 100000000u) // ids unique across the robot's sessions
{}

std::string
BRPCalibrationSession::NextId()
{
  return std::to_string(m_Id) + std::to_string(++m_Count);
}

void
BRPCalibrationSession::Send(igtl::MessageBase * message, const std::string & what)
{
  igtl::TimeStamp::Pointer now = igtl::TimeStamp::New();
  now->GetTime();
  message->SetTimeStamp(now);
  SendFramed(m_Fd,
             Frame(message, m_HeaderVersion, { { "MRMLNodeName", message->GetDeviceName() } }, m_Count),
             m_Milliseconds,
             what,
             m_Server);
}

igtlwire::Received
BRPCalibrationSession::Await(const std::string & type, const std::string & name, const std::string & after)
{
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(m_Milliseconds);
  while (true)
  {
    Received          message;
    const std::string why = ReceiveMessage(m_Fd, deadline, message);
    if (why == "timeout")
    {
      FailSend(m_Server + " sent no " + type + " " + name + " within " + Seconds(m_Milliseconds) + " after " + after +
               ": the robot has not taken the calibration (is it the BRP robot, serving "
               "another client?)");
    }
    if (!why.empty())
    {
      const std::string hint = why == "the connection was closed" || why == std::strerror(ECONNRESET)
                                 ? " (the BRP robot serves one client at a time: is another connected?)"
                                 : "";
      FailSend("awaiting " + type + " " + name + " after " + after + " from " + m_Server + ": " + why + hint +
               "; the robot has not taken the calibration");
    }
    if (message.type == type && message.name == name)
    {
      return message;
    }
  }
}

void
BRPCalibrationSession::Command(const std::string & phase)
{
  const std::string id = NextId();
  auto              command = igtl::StringMessage::New();
  command->SetDeviceName(("CMD_" + id).c_str());
  command->SetString(phase.c_str());
  Send(command, "STRING CMD_" + id + " " + phase);
  const Received    ack = Await("STRING", "ACK_" + id, "CMD_" + id + " " + phase);
  const std::string text =
    ack.content.size() >= 4
      ? std::string(ack.content.begin() + 4,
                    ack.content.begin() + 4 +
                      std::min<std::size_t>(GetBigEndian(ack.content.data() + 2, 2), ack.content.size() - 4))
      : std::string();
  if (text != phase)
  {
    FailSend(m_Server + " acknowledged CMD_" + id + " " + phase + " with \"" + text +
             "\": the robot did not enter the phase; the calibration was not sent");
  }
}

void
BRPCalibrationSession::Calibrate(const Matrix<double, 4, 4> & m)
{
  this->StartUp();
  this->SendCalibration(m);
}

void
BRPCalibrationSession::StartUp()
{
  Command("START_UP");
  Command("CALIBRATION");
}

void
BRPCalibrationSession::SendCalibration(const Matrix<double, 4, 4> & m)
{
  const std::string        id = NextId();
  igtl::TimeStamp::Pointer now = igtl::TimeStamp::New();
  Send(TransformMessage(m, "CLB_" + id, now), "TRANSFORM CLB_" + id);
  const Received echo = Await("TRANSFORM", "ACK_" + id, "TRANSFORM CLB_" + id);
  for (unsigned int k = 0; k < 12; ++k)
  {
    const std::uint32_t bits = echo.content.size() >= 48 ? std::uint32_t(GetBigEndian(&echo.content[4 * k], 4)) : 0;
    float               value;
    std::memcpy(&value, &bits, sizeof value);
    const double sent = float(m(k % 3, k / 3)); // the content is column by column, translation last
    if (echo.content.size() < 48 || !(std::abs(value - sent) <= 1e-6 * (1 + std::abs(sent))))
    {
      FailSend(m_Server + " echoed a calibration other than the one sent (ACK_" + id +
               "): do not use the robot's calibration; send again");
    }
  }
  const Received status = Await("STATUS", "CALIBRATION", "TRANSFORM CLB_" + id);
  const int      code = status.content.size() >= 30 ? int(GetBigEndian(status.content.data(), 2)) : 0;
  if (code != 1)
  {
    const std::string name = status.content.size() >= 30 ? FixedText(&status.content[10], 20) : std::string();
    const std::string text =
      status.content.size() > 30 ? FixedText(&status.content[30], status.content.size() - 30) : std::string();
    throw OpenIGTLinkRobotRefusal(__FILE__,
                                  __LINE__,
                                  m_Server + " refused the calibration: STATUS CALIBRATION code " +
                                    std::to_string(code) + " " + name + ": " + text,
                                  ITK_LOCATION);
  }
}

} // namespace itk
