/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkOpenIGTLinkWire.h"

#include "itkOpenIGTLinkTransformSender.h"

#include "igtl_util.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <poll.h>
#include <sstream>
#include <sys/socket.h>
#include <thread>

namespace itk
{
namespace igtlwire
{
void
FailSend(const std::string & message)
{
  throw OpenIGTLinkSendError(__FILE__, __LINE__, message, ITK_LOCATION);
}

constexpr std::size_t   HeaderSize = 58;         // IGTL_HEADER_SIZE
constexpr std::size_t   ExtendedHeaderSize = 12; // header version 2
constexpr std::uint16_t UsAscii = 3;             // IANA MIBenum of US-ASCII

static void
PutBigEndian(Bytes & out, std::uint64_t value, int bytes)
{
  for (int i = bytes - 1; i >= 0; --i)
  {
    out.push_back((unsigned char)(value >> (8 * i)));
  }
}

std::uint64_t
GetBigEndian(const unsigned char * in, int bytes)
{
  std::uint64_t value = 0;
  for (int i = 0; i < bytes; ++i)
  {
    value = (value << 8) | in[i];
  }
  return value;
}

Bytes
Frame(igtl::MessageBase * message, int headerVersion, const MetaData & meta, std::uint32_t id)
{
  message->Pack();
  const auto * packed = static_cast<const unsigned char *>(message->GetPackPointer());
  const Bytes  header(packed, packed + HeaderSize);
  if (headerVersion == 1)
  {
    return Bytes(packed, packed + message->GetPackSize());
  }
  const auto * content = static_cast<const unsigned char *>(message->GetPackBodyPointer());
  Bytes        metaHeader, metaValues;
  PutBigEndian(metaHeader, meta.size(), 2);
  for (const auto & kv : meta)
  {
    PutBigEndian(metaHeader, kv.first.size(), 2);
    PutBigEndian(metaHeader, UsAscii, 2);
    PutBigEndian(metaHeader, kv.second.size(), 4);
    metaValues.insert(metaValues.end(), kv.first.begin(), kv.first.end());
    metaValues.insert(metaValues.end(), kv.second.begin(), kv.second.end());
  }
  Bytes body;
  PutBigEndian(body, ExtendedHeaderSize, 2);
  PutBigEndian(body, metaHeader.size(), 2);
  PutBigEndian(body, metaValues.size(), 4);
  PutBigEndian(body, id, 4);
  body.insert(body.end(), content, content + message->GetPackBodySize());
  body.insert(body.end(), metaHeader.begin(), metaHeader.end());
  body.insert(body.end(), metaValues.begin(), metaValues.end());
  Bytes out(header.begin(), header.begin() + 42); // version, type, name, time stamp
  out[0] = 0;
  out[1] = 2;
  PutBigEndian(out, body.size(), 8);
  PutBigEndian(out, crc64(body.data(), body.size(), 0), 8);
  out.insert(out.end(), body.begin(), body.end());
  return out;
}

std::string
Seconds(int milliseconds)
{
  std::ostringstream text;
  text << milliseconds / 1000.0 << " s";
  return text.str();
}

int
MillisecondsUntil(std::chrono::steady_clock::time_point deadline)
{
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
  return int(std::max<long long>(0, left.count()));
}

/** Empty when all bytes went out within `milliseconds`, else why not. */
static std::string
SendAll(int fd, const Bytes & bytes, int milliseconds)
{
  const auto  deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(milliseconds);
  std::size_t sent = 0;
  while (sent < bytes.size())
  {
    pollfd p = { fd, POLLOUT, 0 };
    if (poll(&p, 1, MillisecondsUntil(deadline)) <= 0)
    {
      return "stalled (not taken within " + Seconds(milliseconds) + ")";
    }
    const ssize_t n = send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno != EINTR && errno != EAGAIN)
    {
      return std::strerror(errno);
    }
    sent += n > 0 ? std::size_t(n) : 0;
  }
  return std::string();
}

/** Empty when `n` bytes came before `deadline`, else why not. */
static std::string
ReceiveAll(int fd, unsigned char * out, std::size_t n, std::chrono::steady_clock::time_point deadline)
{
  std::size_t got = 0;
  while (got < n)
  {
    pollfd p = { fd, POLLIN, 0 };
    if (poll(&p, 1, MillisecondsUntil(deadline)) <= 0)
    {
      return "timeout";
    }
    const ssize_t r = recv(fd, out + got, n - got, 0);
    if (r == 0)
    {
      return "the connection was closed";
    }
    if (r < 0 && errno != EINTR && errno != EAGAIN)
    {
      return std::strerror(errno);
    }
    got += r > 0 ? std::size_t(r) : 0;
  }
  return std::string();
}

void
SendFramed(int fd, const Bytes & bytes, int milliseconds, const std::string & what, const std::string & server)
{
  const std::string why = SendAll(fd, bytes, milliseconds);
  if (!why.empty())
  {
    FailSend("sending the " + what + " message to " + server + " failed: " + why +
             "; check the robot's controller (nothing more was sent)");
  }
}


std::string
FixedText(const unsigned char * in, std::size_t size)
{
  std::size_t n = 0;
  while (n < size && in[n] != 0)
  {
    ++n;
  }
  return std::string(reinterpret_cast<const char *>(in), n);
}

std::string
ReceiveMessage(int fd, std::chrono::steady_clock::time_point deadline, Received & message)
{
  unsigned char     header[HeaderSize];
  const std::string why = ReceiveAll(fd, header, HeaderSize, deadline);
  if (!why.empty())
  {
    return why;
  }
  const std::uint64_t version = GetBigEndian(header, 2);
  const std::uint64_t size = GetBigEndian(header + 42, 8);
  if (version < 1 || version > 2 || size > (1u << 24))
  {
    return "not an OpenIGTLink message (header version " + std::to_string(version) + ")";
  }
  Bytes             body(size);
  const std::string bodyWhy = ReceiveAll(fd, body.data(), size, deadline);
  if (!bodyWhy.empty())
  {
    return bodyWhy;
  }
  if (crc64(body.data(), size, 0) != GetBigEndian(header + 50, 8))
  {
    return "a message with a wrong CRC";
  }
  message.type = FixedText(header + 2, 12);
  message.name = FixedText(header + 14, 20);
  std::size_t begin = 0, end = size;
  if (version == 2 && size >= ExtendedHeaderSize)
  {
    begin = GetBigEndian(body.data(), 2);
    const std::uint64_t tail = GetBigEndian(body.data() + 2, 2) + GetBigEndian(body.data() + 4, 4);
    end = begin + tail <= size ? size - tail : begin;
  }
  message.content.assign(body.begin() + std::min(begin, end), body.begin() + end);
  return std::string();
}

igtl::TransformMessage::Pointer
TransformMessage(const Matrix<double, 4, 4> & m, const std::string & deviceName, igtl::TimeStamp::Pointer & now)
{
  igtl::TransformMessage::Pointer transform = igtl::TransformMessage::New();
  transform->SetDeviceName(deviceName.c_str());
  transform->SetTimeStamp(now);
  igtl::Matrix4x4 values;
  for (unsigned int r = 0; r < 4; ++r)
  {
    for (unsigned int c = 0; c < 4; ++c)
    {
      values[r][c] = float(m(r, c));
    }
  }
  transform->SetMatrix(values);
  return transform;
}

void
ConfirmTaken(int fd, int milliseconds, const std::string & server)
{
  shutdown(fd, SHUT_WR);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(std::min(milliseconds, 2000));
  int        error = 0;
  while (true)
  {
    pollfd p = { fd, POLLIN, 0 };
    if (poll(&p, 1, MillisecondsUntil(deadline)) <= 0)
    {
      break; // open still: the peer holds the bytes
    }
    unsigned char discard[512];
    const ssize_t n = recv(fd, discard, sizeof discard, 0);
    if (n < 0 && errno != EINTR && errno != EAGAIN)
    {
      error = errno;
      break;
    }
    if (n == 0)
    {
      // A reset that follows the peer's close arrives within a round trip.
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      break;
    }
  }
  socklen_t length = sizeof error;
  if (error == 0)
  {
    getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length);
  }
  if (error != 0)
  {
    FailSend(server + " closed or reset the connection before taking the messages (" + std::strerror(error) +
             "): the robot has not received the registration; check the robot's controller and send again");
  }
}

} // namespace igtlwire
} // namespace itk
