/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkBRPRobotConnection.h"

#include "itkBRPCalibrationSession.h"
#include "itkOpenIGTLinkTransformSender.h"
#include "itkOpenIGTLinkWire.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

namespace itk
{
namespace
{
/** A socket connected to `a` within `milliseconds`, or -1 and why not. */
int
ConnectTo(const addrinfo * a, int milliseconds, std::string & why)
{
  const int fd = socket(a->ai_family, a->ai_socktype, a->ai_protocol);
  if (fd < 0)
  {
    why = std::strerror(errno);
    return -1;
  }
  const int flags = fcntl(fd, F_GETFL, 0);
  fcntl(fd, F_SETFL, flags | O_NONBLOCK); // the system's own connect may wait minutes
  int error = connect(fd, a->ai_addr, a->ai_addrlen) == 0 ? 0 : errno;
  if (error == EINPROGRESS)
  {
    pollfd    p = { fd, POLLOUT, 0 };
    const int ready = poll(&p, 1, milliseconds);
    socklen_t length = sizeof error;
    if (ready == 0)
    {
      error = ETIMEDOUT;
    }
    else if (ready < 0 || getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length) != 0)
    {
      error = errno;
    }
  }
  if (error != 0)
  {
    why = error == ETIMEDOUT ? "no answer within " + igtlwire::Seconds(milliseconds) : std::strerror(error);
    close(fd);
    return -1;
  }
  fcntl(fd, F_SETFL, flags);
  const int on = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on); // small messages, at once
  return fd;
}
} // namespace

BRPRobotConnection::BRPRobotConnection(const std::string & host, int port, int headerVersion, double replyTimeout,
                                       double connectTimeout)
  : m_Host(host)
  , m_Server("the OpenIGTLink server " + host + ":" + std::to_string(port))
  , m_Port(port)
  , m_HeaderVersion(headerVersion)
  , m_ReplyMilliseconds(int(std::ceil(replyTimeout * 1000)))
  , m_ConnectMilliseconds(int(std::ceil(connectTimeout * 1000)))
{}

BRPRobotConnection::~BRPRobotConnection()
{
  this->Close();
}

void
BRPRobotConnection::Open()
{
  this->Close();
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo *  found = nullptr;
  const int   lookup = getaddrinfo(m_Host.c_str(), std::to_string(m_Port).c_str(), &hints, &found);
  std::string why = lookup != 0 ? std::string("unknown host (") + gai_strerror(lookup) + ")" : "no address";
  for (addrinfo * a = lookup == 0 ? found : nullptr; a && m_Fd < 0; a = a->ai_next)
  {
    m_Fd = ConnectTo(a, m_ConnectMilliseconds, why);
  }
  if (found)
  {
    freeaddrinfo(found);
  }
  if (m_Fd < 0)
  {
    throw OpenIGTLinkConnectionError(__FILE__, __LINE__, "cannot reach " + m_Server + ": " + why, ITK_LOCATION);
  }
  m_Session = std::make_unique<BRPCalibrationSession>(m_Fd, m_Server, m_HeaderVersion, m_ReplyMilliseconds);
  try
  {
    m_Session->StartUp();
  }
  catch (...)
  {
    this->Close();
    throw;
  }
}

void
BRPRobotConnection::Calibrate(const MatrixType & imageFromFrame)
{
  if (!this->IsOpen())
  {
    igtlwire::FailSend("no open session with " + m_Server + ": the calibration was not sent");
  }
  try
  {
    m_Session->SendCalibration(imageFromFrame);
  }
  catch (const OpenIGTLinkRobotRefusal &)
  {
    throw; // the robot answered: the session goes on
  }
  catch (...)
  {
    this->Close();
    throw;
  }
}

std::string
BRPRobotConnection::Check()
{
  for (int messages = 0; this->IsOpen() && messages < 64; ++messages)
  {
    pollfd p = { m_Fd, POLLIN, 0 };
    if (poll(&p, 1, 0) <= 0)
    {
      return std::string();
    }
    igtlwire::Received message;
    const std::string  why =
      (p.revents & POLLIN) ? igtlwire::ReceiveMessage(
                               m_Fd, igtlwire::Clock::now() + std::chrono::milliseconds(m_ReplyMilliseconds), message)
                            : std::string("the connection failed");
    if (!why.empty())
    {
      this->Close();
      return why;
    }
  }
  return std::string();
}

void
BRPRobotConnection::Close()
{
  m_Session.reset();
  if (m_Fd >= 0)
  {
    close(m_Fd);
    m_Fd = -1;
  }
}

} // namespace itk
