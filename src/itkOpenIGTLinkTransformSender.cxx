/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkOpenIGTLinkTransformSender.h"

#include "itkBRPCalibrationSession.h"
#include "itkOpenIGTLinkWire.h"

#include "igtlClientSocket.h"
#include "igtlStatusMessage.h"
#include "igtlTimeStamp.h"
#include "igtlTransformMessage.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fcntl.h>
#include <sstream>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>
#include <utility>
#include <vector>

namespace itk
{
using namespace igtlwire;
namespace
{
constexpr std::size_t DeviceNameLimit = 20; // IGTL_HEADER_NAME_SIZE

/** OpenIGTLink's client socket, connected within a timeout (the library's own connect waits
 * as long as the system does, minutes for a host that drops packets). */
class TimedClientSocket : public igtl::ClientSocket
{
public:
  using Self = TimedClientSocket;
  using Superclass = igtl::ClientSocket;
  using Pointer = igtl::SmartPointer<Self>;
  using ConstPointer = igtl::SmartPointer<const Self>;
  igtlTypeMacro(TimedClientSocket, igtl::ClientSocket);
  igtlNewMacro(TimedClientSocket);

  /** Empty on success, else why not. */
  std::string
  ConnectWithin(const std::string & host, int port, int milliseconds)
  {
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    addrinfo * found = nullptr;
    const int  lookup = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
    if (lookup != 0)
    {
      return std::string("unknown host (") + gai_strerror(lookup) + ")";
    }
    std::string why = "no address";
    for (addrinfo * a = found; a; a = a->ai_next)
    {
      why = TryAddress(a, milliseconds);
      if (why.empty())
      {
        break;
      }
    }
    freeaddrinfo(found);
    return why;
  }

  int
  Descriptor() const
  {
    return this->m_SocketDescriptor;
  }

protected:
  TimedClientSocket() = default;
  ~TimedClientSocket() override = default;

private:
  std::string
  TryAddress(const addrinfo * a, int milliseconds)
  {
    const int fd = socket(a->ai_family, a->ai_socktype, a->ai_protocol);
    if (fd < 0)
    {
      return std::strerror(errno);
    }
    const int flags = fcntl(fd, F_GETFL, 0);
    fcntl(fd, F_SETFL, flags | O_NONBLOCK);
    int error = 0;
    if (connect(fd, a->ai_addr, a->ai_addrlen) != 0)
    {
      error = errno;
      if (error == EINPROGRESS)
      {
        // Wait for the handshake, at most the timeout; then its outcome is in SO_ERROR.
        pollfd    p = { fd, POLLOUT, 0 };
        const int ready = poll(&p, 1, milliseconds);
        if (ready == 0)
        {
          close(fd);
          std::ostringstream message;
          message << "no answer within " << milliseconds / 1000.0 << " s";
          return message.str();
        }
        socklen_t length = sizeof error;
        if (ready < 0 || getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length) != 0)
        {
          error = errno;
        }
      }
    }
    if (error != 0)
    {
      close(fd);
      return std::strerror(error);
    }
    fcntl(fd, F_SETFL, flags);
    const int on = 1;
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &on, sizeof on); // two small messages, at once
    this->m_SocketDescriptor = fd;
    return std::string();
  }
};

std::string
Describe(const std::string & host, int port)
{
  return "the OpenIGTLink server " + host + ":" + std::to_string(port);
}

// A message for the user as it is (itkExceptionMacro would prefix the class and address).
[[noreturn]] void
Fail(const std::string & message)
{
  throw ExceptionObject(__FILE__, __LINE__, message, ITK_LOCATION);
}

/** The message's matrix must be finite and its linear part a rotation (a rigid motion). */
void
CheckRigidMotion(const OpenIGTLinkTransformSender::MatrixType & m, const std::string & server)
{
  vnl_matrix<double> rotation(3, 3);
  for (unsigned int r = 0; r < 3; ++r)
  {
    for (unsigned int c = 0; c < 4; ++c)
    {
      if (!std::isfinite(m(r, c)))
      {
        Fail("the transform for " + server + " is not finite");
      }
      if (c < 3)
      {
        rotation(r, c) = m(r, c);
      }
    }
  }
  const double deviation =
    (rotation.transpose() * rotation - vnl_matrix<double>(3, 3).set_identity()).absolute_value_max();
  if (deviation > 1e-6)
  {
    Fail("the transform for " + server + " is not rigid (R^T R is off the identity by " + std::to_string(deviation) +
         ")");
  }
}

/** A socket connected to host:port, a second attempt after `retryDelay` seconds if the first fails. */
TimedClientSocket::Pointer
ConnectTwice(const std::string & host, int port, int milliseconds, double retryDelay, const std::string & server)
{
  TimedClientSocket::Pointer socket = TimedClientSocket::New();
  std::string                why = socket->ConnectWithin(host, port, milliseconds);
  if (!why.empty())
  {
    std::this_thread::sleep_for(std::chrono::duration<double>(retryDelay));
    const std::string again = socket->ConnectWithin(host, port, milliseconds);
    why = again.empty() || again == why ? again : why + ", then " + again;
  }
  if (!why.empty())
  {
    throw OpenIGTLinkConnectionError(
      __FILE__,
      __LINE__,
      "cannot reach " + server + ": " + why +
        " (tried twice); check that the robot's controller is listening there and that no "
        "firewall is in the way",
      ITK_LOCATION);
  }
  return socket;
}
} // namespace

void
OpenIGTLinkTransformSender::SetServer(const std::string & hostColonPort)
{
  const auto  colon = hostColonPort.rfind(':');
  std::string host = colon == std::string::npos ? std::string() : hostColonPort.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']')
  {
    host = host.substr(1, host.size() - 2);
  }
  const std::string portText = colon == std::string::npos ? std::string() : hostColonPort.substr(colon + 1);
  char *            end = nullptr;
  const long        port = portText.empty() ? 0 : std::strtol(portText.c_str(), &end, 10);
  if (host.empty() || portText.empty() || *end != '\0' || port < 1 || port > 65535)
  {
    Fail(std::string("\"") + hostColonPort + "\" is not host:port (e.g. 192.168.0.10:18944, port 1-65535)");
  }
  this->SetHostname(host);
  this->SetPort(int(port));
}

void
OpenIGTLinkTransformSender::SetStatus(bool ok, const std::string & name, const std::string & message)
{
  m_StatusOK = ok;
  m_StatusName = name;
  m_StatusMessage = message;
  this->Modified();
}

bool
OpenIGTLinkTransformSender::IsValidName(const std::string & name)
{
  bool printable = !name.empty() && name.size() <= DeviceNameLimit;
  for (char c : name)
  {
    printable = printable && c >= 0x20 && c < 0x7f;
  }
  return printable;
}

OpenIGTLinkTransformSender::MatrixType
OpenIGTLinkTransformSender::MessageMatrix(const TransformType * imageFromRobot)
{
  MatrixType m;
  m.SetIdentity();
  const auto & linear = imageFromRobot->GetMatrix();
  const auto & offset = imageFromRobot->GetOffset();
  for (unsigned int r = 0; r < 3; ++r)
  {
    const double ras = r < 2 ? -1.0 : 1.0; // LPS to RAS on the image side only
    for (unsigned int c = 0; c < 3; ++c)
    {
      m(r, c) = ras * linear(r, c);
    }
    m(r, 3) = ras * offset[r];
  }
  return m;
}

void
OpenIGTLinkTransformSender::Send()
{
  const std::string server = Describe(m_Hostname, m_Port);
  // Everything checked before a connection is opened: nothing half-sent because of our input.
  if (!m_Transform)
  {
    Fail("no transform to send to " + server);
  }
  const MatrixType m = MessageMatrix(m_Transform);
  CheckRigidMotion(m, server);
  for (const std::string * name : { &m_DeviceName, &m_StatusName })
  {
    if (!IsValidName(*name))
    {
      Fail(std::string("\"") + *name + "\" cannot be an OpenIGTLink name: 1 to " + std::to_string(DeviceNameLimit) +
           " printable ASCII characters");
    }
  }
  if (m_Port < 1 || m_Port > 65535 || m_Hostname.empty() || !(m_ConnectTimeout > 0) || !(m_RetryDelay >= 0))
  {
    Fail("cannot connect to " + server + ": give a host, a port 1-65535, a positive timeout");
  }

  if (m_HeaderVersion != 1 && m_HeaderVersion != 2)
  {
    Fail("OpenIGTLink header version " + std::to_string(m_HeaderVersion) + " for " + server + ": give 1 or 2");
  }
  if (!(m_ReplyTimeout > 0))
  {
    Fail("the reply timeout for " + server + " must be positive");
  }

  const int                  milliseconds = int(std::ceil(m_ConnectTimeout * 1000));
  const int                  replyMilliseconds = int(std::ceil(m_ReplyTimeout * 1000));
  TimedClientSocket::Pointer socket = ConnectTwice(m_Hostname, m_Port, milliseconds, m_RetryDelay, server);
  const int                  fd = socket->Descriptor();
  if (m_Protocol == ProtocolEnum::BRP)
  {
    BRPCalibrationSession session(fd, server, m_HeaderVersion, replyMilliseconds);
    try
    {
      session.Calibrate(m);
    }
    catch (...)
    {
      socket->CloseSocket();
      throw;
    }
    socket->CloseSocket();
    return;
  }
  igtl::TimeStamp::Pointer now = igtl::TimeStamp::New();
  now->GetTime();
  const MetaData transformMeta = { { "MRMLNodeName", m_DeviceName }, { "TransformStatus", "OK" } };
  SendFramed(fd,
             Frame(TransformMessage(m, m_DeviceName, now), m_HeaderVersion, transformMeta, 1),
             milliseconds,
             "TRANSFORM",
             server);

  igtl::StatusMessage::Pointer status = igtl::StatusMessage::New();
  status->SetDeviceName(m_DeviceName.c_str());
  status->SetTimeStamp(now);
  status->SetCode(m_StatusOK ? igtl::StatusMessage::STATUS_OK : igtl::StatusMessage::STATUS_UNKNOWN_ERROR);
  status->SetSubCode(0);
  status->SetErrorName(m_StatusName.c_str());
  status->SetStatusString(m_StatusMessage.c_str());
  SendFramed(
    fd, Frame(status, m_HeaderVersion, { { "MRMLNodeName", m_DeviceName } }, 2), milliseconds, "STATUS", server);
  try
  {
    ConfirmTaken(fd, replyMilliseconds, server);
  }
  catch (...)
  {
    socket->CloseSocket();
    throw;
  }
  socket->CloseSocket();
}

std::string
OpenIGTLinkTransformSender::ResolveProblem(const std::string & host, int port)
{
  if (host.empty() || port < 1 || port > 65535)
  {
    return "give a host and a port 1-65535";
  }
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo * found = nullptr;
  const int  lookup = getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &found);
  if (lookup != 0)
  {
    return "unknown host \"" + host + "\" (" + gai_strerror(lookup) + ")";
  }
  freeaddrinfo(found);
  return std::string();
}

void
OpenIGTLinkTransformSender::PrintSelf(std::ostream & os, Indent indent) const
{
  Superclass::PrintSelf(os, indent);
  os << indent << "Server: " << m_Hostname << ":" << m_Port << "\n"
     << indent << "DeviceName: " << m_DeviceName << "\n"
     << indent << "ConnectTimeout: " << m_ConnectTimeout << " s, RetryDelay: " << m_RetryDelay
     << " s, ReplyTimeout: " << m_ReplyTimeout << " s\n"
     << indent << "Protocol: " << (m_Protocol == ProtocolEnum::BRP ? "BRP" : "plain")
     << ", HeaderVersion: " << m_HeaderVersion << "\n"
     << indent << "Status: " << (m_StatusOK ? "OK" : "not OK") << " " << m_StatusName << ": " << m_StatusMessage << "\n"
     << indent << "Transform (image_from_robot): " << (m_Transform ? "set" : "none") << "\n";
}

} // namespace itk
