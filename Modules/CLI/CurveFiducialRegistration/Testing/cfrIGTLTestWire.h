/*=========================================================================
 *  OpenIGTLink on the wire for the test servers, written from the protocol's specification
 *  (openigtlink.org, header versions 1 and 2) rather than with the library the tool sends
 *  with: a 58-byte big-endian header (version, type[12], device name[20], time stamp, body
 *  size, CRC-64 ECMA-182 of the body); in version 2 the body is an extended header (its size,
 *  the metadata header's size, the metadata's size, a message id), the content, the metadata
 *  header (count, then key size, value encoding, value size per entry) and the keys and values.
 *=========================================================================*/
#ifndef cfrIGTLTestWire_h
#define cfrIGTLTestWire_h

#include <arpa/inet.h>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <netinet/in.h>
#include <poll.h>
#include <string>
#include <sys/socket.h>
#include <unistd.h>
#include <utility>
#include <vector>

namespace cfrtest
{
using Bytes = std::vector<unsigned char>;

inline std::uint64_t
Crc64(const unsigned char * data, std::size_t size)
{
  const std::uint64_t polynomial = 0x42F0E1EBA9EA3693ULL; // ECMA-182, not reflected, initial 0
  std::uint64_t       crc = 0;
  for (std::size_t i = 0; i < size; ++i)
  {
    crc ^= std::uint64_t(data[i]) << 56;
    for (int bit = 0; bit < 8; ++bit)
    {
      crc = (crc & (1ULL << 63)) ? (crc << 1) ^ polynomial : crc << 1;
    }
  }
  return crc;
}

inline std::uint64_t
Get(const unsigned char * in, int bytes)
{
  std::uint64_t value = 0;
  for (int i = 0; i < bytes; ++i)
  {
    value = (value << 8) | in[i];
  }
  return value;
}

inline void
Put(Bytes & out, std::uint64_t value, int bytes)
{
  for (int i = bytes - 1; i >= 0; --i)
  {
    out.push_back((unsigned char)(value >> (8 * i)));
  }
}

inline void
PutText(Bytes & out, const std::string & text, std::size_t size)
{
  for (std::size_t i = 0; i < size; ++i)
  {
    out.push_back(i < text.size() ? (unsigned char)text[i] : 0);
  }
}

inline std::string
Text(const unsigned char * in, std::size_t size)
{
  std::size_t n = 0;
  while (n < size && in[n])
  {
    ++n;
  }
  return std::string(reinterpret_cast<const char *>(in), n);
}

struct Message
{
  int                                              version = 0;
  std::string                                      type, name;
  Bytes                                            content;
  std::vector<std::pair<std::string, std::string>> meta;
  bool                                             crcOK = false;
};

/** false when the stream ended or `seconds` passed. */
inline bool
ReadAll(int fd, unsigned char * out, std::size_t n, int seconds)
{
  std::size_t got = 0;
  while (got < n)
  {
    pollfd p = { fd, POLLIN, 0 };
    if (poll(&p, 1, seconds * 1000) <= 0)
    {
      return false;
    }
    const ssize_t r = recv(fd, out + got, n - got, 0);
    if (r <= 0)
    {
      return false;
    }
    got += std::size_t(r);
  }
  return true;
}

/** One message of either header version; false when the stream ended, or on a malformed frame. */
inline bool
ReadMessage(int fd, Message & m, int seconds)
{
  unsigned char h[58];
  if (!ReadAll(fd, h, 58, seconds))
  {
    return false;
  }
  m.version = int(Get(h, 2));
  m.type = Text(h + 2, 12);
  m.name = Text(h + 14, 20);
  const std::uint64_t size = Get(h + 42, 8);
  if (size > (1u << 24))
  {
    return false;
  }
  Bytes body(size);
  if (!ReadAll(fd, body.data(), size, seconds))
  {
    return false;
  }
  m.crcOK = Crc64(body.data(), size) == Get(h + 50, 8);
  m.meta.clear();
  if (m.version != 2)
  {
    m.content = body;
    return m.version == 1;
  }
  if (size < 12 || Get(body.data(), 2) != 12)
  {
    return false;
  }
  const std::size_t metaHeader = Get(body.data() + 2, 2), metaSize = Get(body.data() + 4, 4);
  if (12 + metaHeader + metaSize > size || metaHeader < 2)
  {
    return false;
  }
  const std::size_t contentEnd = size - metaHeader - metaSize;
  m.content.assign(body.begin() + 12, body.begin() + contentEnd);
  const unsigned char * entry = body.data() + contentEnd;
  const std::size_t     count = Get(entry, 2);
  if (metaHeader != 2 + 8 * count)
  {
    return false;
  }
  std::size_t at = contentEnd + metaHeader;
  for (std::size_t i = 0; i < count; ++i)
  {
    const unsigned char * e = entry + 2 + 8 * i;
    const std::size_t     keySize = Get(e, 2), valueSize = Get(e + 4, 4);
    if (at + keySize + valueSize > size)
    {
      return false;
    }
    m.meta.emplace_back(std::string(body.begin() + at, body.begin() + at + keySize),
                        std::string(body.begin() + at + keySize, body.begin() + at + keySize + valueSize));
    at += keySize + valueSize;
  }
  return true;
}

/** A version-1 message of `type` and `name` with `content`. */
inline bool
WriteMessage(int fd, const std::string & type, const std::string & name, const Bytes & content)
{
  Bytes out;
  Put(out, 1, 2);
  PutText(out, type, 12);
  PutText(out, name, 20);
  Put(out, 0, 8);
  Put(out, content.size(), 8);
  Put(out, Crc64(content.data(), content.size()), 8);
  out.insert(out.end(), content.begin(), content.end());
  return send(fd, out.data(), out.size(), MSG_NOSIGNAL) == ssize_t(out.size());
}

/** A TRANSFORM's 12 floats as a 3x4 matrix, row by row (the content is column by column). */
inline std::vector<double>
TransformRows(const Bytes & content)
{
  std::vector<double> rows(12, 0.0);
  for (int k = 0; k < 12 && content.size() >= 48; ++k)
  {
    const std::uint32_t bits = std::uint32_t(Get(&content[4 * k], 4));
    float               value;
    std::memcpy(&value, &bits, sizeof value);
    rows[4 * (k % 3) + k / 3] = value;
  }
  return rows;
}

/** A listening socket on an ephemeral port of 127.0.0.1, its port written to `portFile` whole. */
inline int
Listen(const std::string & portFile, int port = 0)
{
  const int   fd = socket(AF_INET, SOCK_STREAM, 0);
  const int   on = 1;
  sockaddr_in a{};
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on); // a port a test chose may have just been freed
  a.sin_family = AF_INET;
  a.sin_port = htons(std::uint16_t(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof a;
  if (fd < 0 || bind(fd, reinterpret_cast<sockaddr *>(&a), sizeof a) != 0 || listen(fd, 4) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr *>(&a), &length) != 0)
  {
    return -1;
  }
  const std::string temporary = portFile + ".tmp";
  std::ofstream(temporary) << ntohs(a.sin_port) << "\n";
  std::rename(temporary.c_str(), portFile.c_str()); // the test waits for the whole file
  return fd;
}

/** A client within `seconds`, else -1. */
inline int
Accept(int listener, int seconds)
{
  pollfd p = { listener, POLLIN, 0 };
  return poll(&p, 1, seconds * 1000) > 0 ? accept(listener, nullptr, nullptr) : -1;
}

} // namespace cfrtest

#endif
