/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "itkDicomGdcmProbe.h"

#include "gdcmImageHelper.h"
#include "gdcmImageReader.h"
#include "gdcmTrace.h"

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <sstream>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#  include <fcntl.h>
#  include <poll.h>
#  include <sys/socket.h>
#  include <sys/wait.h>
#  include <unistd.h>
#  define CFR_CAN_FORK 1
#endif

namespace itk
{
namespace
{
// The Pixel Data element (7FE0,0010) as it starts in little- and big-endian files.
const char PixelDataTag[] = { '\xE0', '\x7F', '\x10', '\x00' };
const char PixelDataTagBigEndian[] = { '\x7F', '\xE0', '\x00', '\x10' };

// The header with its Pixel Data element emptied: GDCM then interprets every attribute it reads
// for an image (overlays, curves, LUTs, icon, geometry) without the pixels being read twice.
std::string
WithEmptyPixelData(const std::string & header, bool explicitVR, bool bigEndian)
{
  const std::size_t elementHeader = explicitVR ? 12 : 8;
  const char *      tag = bigEndian ? PixelDataTagBigEndian : PixelDataTag;
  if (header.size() < elementHeader || header.compare(header.size() - elementHeader, 4, tag, 4) != 0)
  {
    return header; // no pixel data: GDCM says so itself
  }
  std::string bytes = header.substr(0, header.size() - elementHeader);
  bytes.append(tag, 4);
  if (explicitVR)
  {
    bytes.append("OW");
    bytes.append(2, '\0');
  }
  bytes.append(4, '\0'); // a zero length reads alike in either byte order
  return bytes;
}

// What the worker answers for each request: a code and, for Decoded, the bytes decoded.
enum Answer : char
{
  Survived = 1,
  Undecodable = 2,
  Decoded = 3,
  Unreadable = 4
};
constexpr std::size_t AnswerBytes = 1 + sizeof(std::uint64_t);

// A request: its length, whether to decode, then the bytes.
struct Request
{
  std::string bytes;
  bool        decode = false;
};

#ifdef CFR_CAN_FORK
// The line of what the child printed that says why it ended: an assertion, else the last line.
std::string
Reason(const std::string & said)
{
  std::istringstream lines(said);
  std::string        line, last;
  while (std::getline(lines, line))
  {
    if (line.find("Assertion") != std::string::npos || line.find("ERROR:") != std::string::npos)
    {
      last = line;
      break;
    }
    if (!line.empty())
    {
      last = line;
    }
  }
  // "program: ./Source/.../gdcmOverlay.cxx:245: void gdcm::...: Assertion `0' failed."
  const std::size_t at = last.find(".cxx:");
  const std::size_t source = at == std::string::npos ? std::string::npos : last.rfind('/', at);
  if (source != std::string::npos)
  {
    last = last.substr(source + 1);
  }
  return last.size() > 300 ? last.substr(0, 300) + "…" : last;
}

bool
ReadAll(int from, char * to, std::size_t n)
{
  while (n > 0)
  {
    const ssize_t got = ::read(from, to, n);
    if (got < 0 && errno == EINTR)
    {
      continue;
    }
    if (got <= 0)
    {
      return false;
    }
    to += got;
    n -= static_cast<std::size_t>(got);
  }
  return true;
}

bool
SendAll(int to, const char * from, std::size_t n)
{
  while (n > 0)
  {
    const ssize_t sent = ::send(to, from, n, MSG_NOSIGNAL); // a dead worker is an answer, not a SIGPIPE
    if (sent < 0 && errno == EINTR)
    {
      continue;
    }
    if (sent <= 0)
    {
      return false;
    }
    from += sent;
    n -= static_cast<std::size_t>(sent);
  }
  return true;
}

/** A child process that reads headers with GDCM, one after the other, for as long as it lives:
 * one fork per process (and one more after each header GDCM died on), not one per slice. */
class GdcmWorker
{
public:
  static GdcmWorker &
  Instance()
  {
    static GdcmWorker worker;
    return worker;
  }
  ~GdcmWorker() { Stop(); }

  // For each request, empty when GDCM read it (and decoded it to its size), else what ended the
  // worker or why the pixels did not decode; empty too when none can start.
  std::vector<std::string>
  Read(const std::vector<Request> & requests, const std::vector<std::uint64_t> & pixelBytes, double seconds)
  {
    const std::lock_guard<std::mutex> lock(m_Mutex);
    std::vector<std::string>          said(requests.size());
    for (std::size_t answered = 0; answered < requests.size(); ++answered)
    {
      if (m_Child < 0 && !Start())
      {
        break;
      }
      m_Said.clear();
      const Wait wait = Exchange(requests, pixelBytes, answered, said, seconds);
      if (wait == Wait::Answered)
      {
        break;
      }
      const char * what = requests[answered].decode ? "decoding its pixel data" : "reading its header";
      said[answered] = wait == Wait::TimedOut ? Hung(what, seconds) : Death(what); // the request not answered
    }
    return said;
  }

private:
  enum class Wait
  {
    Answered,
    Died,
    TimedOut
  };

  GdcmWorker() = default;

  bool
  Start()
  {
    int channel[2], errors[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, channel) != 0)
    {
      return false;
    }
    if (::pipe2(errors, O_CLOEXEC) != 0)
    {
      ::close(channel[0]);
      ::close(channel[1]);
      return false;
    }
    std::fflush(nullptr);
    const pid_t child = ::fork();
    if (child == 0)
    {
      ::close(channel[0]);
      ::close(errors[0]);
      Serve(channel[1], errors[1]);
    }
    ::close(channel[1]);
    ::close(errors[1]);
    if (child < 0)
    {
      ::close(channel[0]);
      ::close(errors[0]);
      return false;
    }
    m_Child = child;
    m_Channel = channel[0];
    m_Errors = errors[0];
    return true;
  }

  // The worker's exit status; the worker is gone after it.
  int
  Stop()
  {
    int status = 0;
    if (m_Child > 0)
    {
      ::close(m_Channel);
      ::kill(m_Child, SIGKILL); // harmless if it has died already: it is a zombie until waited for
      while (::waitpid(m_Child, &status, 0) < 0 && errno == EINTR)
      {}
      Drain();
      ::close(m_Errors);
    }
    m_Child = m_Channel = m_Errors = -1;
    return status;
  }

  // What the worker wrote to its stderr so far (kept for the message of its death).
  void
  Drain()
  {
    char buffer[4096];
    for (;;)
    {
      pollfd p = { m_Errors, POLLIN, 0 };
      if (::poll(&p, 1, 0) <= 0)
      {
        return;
      }
      const ssize_t n = ::read(m_Errors, buffer, sizeof buffer);
      if (n <= 0)
      {
        return;
      }
      if (m_Said.size() < 65536)
      {
        m_Said.append(buffer, static_cast<std::size_t>(n));
      }
    }
  }

  // What an answer says of request i; empty when GDCM read (and decoded) it.
  static std::string
  Meaning(const char * answer, std::uint64_t expected)
  {
    std::uint64_t decoded = 0;
    std::memcpy(&decoded, answer + 1, sizeof decoded);
    switch (answer[0])
    {
      case Undecodable:
        return "GDCM cannot decode its pixel data (a damaged or unsupported codestream)";
      case Decoded:
        return decoded == expected ? std::string()
                                   : "its pixel data decode to " + std::to_string(decoded) + " bytes, not the " +
                                       std::to_string(expected) + " of Rows × Columns × Bits Allocated / 8";
      case Unreadable:
        return "GDCM cannot read it";
      default:
        return std::string();
    }
  }

  // Sends requests[answered...] back to back while reading the worker's answers, until every
  // request is answered, the worker dies (end of the channel) or answers none for `seconds`;
  // `answered` counts the answers, `said` gets what each means.
  Wait
  Exchange(const std::vector<Request> & requests, const std::vector<std::uint64_t> & pixelBytes, std::size_t & answered,
           std::vector<std::string> & said, double seconds)
  {
    using Clock = std::chrono::steady_clock;
    const auto  patience = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    std::string out, in;
    for (std::size_t i = answered; i < requests.size(); ++i)
    {
      const std::uint64_t n = requests[i].bytes.size();
      out.append(reinterpret_cast<const char *>(&n), sizeof n).append(1, requests[i].decode ? 1 : 0);
      out.append(requests[i].bytes);
    }
    std::size_t sent = 0;
    auto        end = Clock::now() + patience;
    while (answered < requests.size())
    {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count();
      if (left <= 0)
      {
        return Wait::TimedOut;
      }
      const short want = sent < out.size() ? POLLIN | POLLOUT : POLLIN;
      pollfd      p[2] = { { m_Channel, want, 0 }, { m_Errors, POLLIN, 0 } };
      if (::poll(p, 2, static_cast<int>(left)) < 0)
      {
        if (errno == EINTR)
        {
          continue;
        }
        return Wait::Died;
      }
      if (p[1].revents & POLLIN)
      {
        Drain(); // read as it comes: a full pipe would stall the worker
      }
      if (p[0].revents & (POLLIN | POLLHUP | POLLERR))
      {
        char          answers[4096];
        const ssize_t got = ::read(m_Channel, answers, sizeof answers);
        if (got < 0 && (errno == EINTR || errno == EAGAIN))
        {
          continue;
        }
        if (got <= 0)
        {
          return Wait::Died;
        }
        in.append(answers, static_cast<std::size_t>(got));
        std::size_t used = 0;
        for (; in.size() - used >= AnswerBytes; used += AnswerBytes, ++answered)
        {
          said[answered] = Meaning(in.data() + used, pixelBytes[answered]);
        }
        in.erase(0, used);
        end = Clock::now() + patience; // the patience is per request
        continue;
      }
      if (p[0].revents & POLLOUT)
      {
        const ssize_t n = ::send(m_Channel, out.data() + sent, out.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n > 0)
        {
          sent += static_cast<std::size_t>(n);
        }
        else if (n < 0 && errno != EINTR && errno != EAGAIN)
        {
          return Wait::Died;
        }
      }
    }
    return Wait::Answered;
  }

  std::string
  Hung(const char * what, double seconds)
  {
    Stop();
    return std::string("GDCM did not finish ") + what + " in " + std::to_string(static_cast<int>(seconds)) + " s";
  }

  std::string
  Death(const char * what)
  {
    const int         status = Stop();
    const std::string why = Reason(m_Said);
    const std::string how = WIFSIGNALED(status)
                              ? "signal " + std::to_string(WTERMSIG(status)) + ", " + ::strsignal(WTERMSIG(status))
                              : "exit status " + std::to_string(WEXITSTATUS(status));
    return std::string("GDCM dies ") + what + " (" + how + (why.empty() ? "" : ": " + why) + ")";
  }

  // The worker's loop: a header in, GDCM's image reader over it, a byte out.
  [[noreturn]] static void
  Serve(int channel, int errors)
  {
    // The default action for every signal a fault raises, so that the parent's handlers
    // (libFuzzer's, the sanitizers', the temporary-file cleanup) do not run for the worker's death.
    for (int s : { SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGINT, SIGTERM, SIGPIPE })
    {
      std::signal(s, SIG_DFL);
    }
    ::dup2(errors, STDERR_FILENO);
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    gdcm::Trace::DebugOff();
    // As both readers after it set them (ours and ITK's GDCMImageIO): GDCM reads those attributes too.
    gdcm::ImageHelper::SetForceRescaleInterceptSlope(true);
    gdcm::ImageHelper::SetForcePixelSpacing(true);
    for (;;)
    {
      std::uint64_t n = 0;
      char          decode = 0;
      if (!ReadAll(channel, reinterpret_cast<char *>(&n), sizeof n) || !ReadAll(channel, &decode, 1))
      {
        ::_exit(0); // the parent has gone or stopped us
      }
      std::string bytes(n, '\0');
      if (!ReadAll(channel, &bytes[0], n))
      {
        ::_exit(0);
      }
      char answer[AnswerBytes] = { Survived };
      {
        std::istringstream stream(bytes);
        bytes = std::string(); // GDCM's stream holds its copy
        ReadOne(stream, decode != 0, answer);
      }
      if (!SendAll(channel, answer, sizeof answer))
      {
        ::_exit(0);
      }
    }
  }

  // GDCM's image reader over one request; with `decode` its pixels decoded as the pixel read will.
  static void
  ReadOne(std::istream & stream, bool decode, char * answer)
  {
    gdcm::ImageReader reader;
    reader.SetStream(stream);
    bool read = false;
    try
    {
      read = reader.Read();
    }
    catch (...)
    {
      // an exception is GDCM refusing the header, which the reads after the probe report themselves
    }
    if (!decode)
    {
      return;
    }
    if (!read)
    {
      answer[0] = Unreadable;
      return;
    }
    const gdcm::Image & image = reader.GetImage();
    const std::uint64_t length = image.GetBufferLength();
    std::vector<char>   pixels;
    try
    {
      pixels.resize(length);
      if (!image.GetBuffer(pixels.data()))
      {
        answer[0] = Undecodable;
      }
    }
    catch (...)
    {
      answer[0] = Undecodable;
    }
    if (answer[0] == Survived)
    {
      answer[0] = Decoded; // the parent compares the size with the header's
      std::memcpy(answer + 1, &length, sizeof length);
    }
  }

  std::mutex  m_Mutex;
  pid_t       m_Child = -1;
  int         m_Channel = -1;
  int         m_Errors = -1;
  std::string m_Said;
};
#endif
} // namespace

std::vector<std::string>
ProbeHeadersWithGdcm(const std::vector<GdcmProbeHeader> & headers, double seconds)
{
#ifdef CFR_CAN_FORK
  std::vector<Request>       requests;
  std::vector<std::uint64_t> pixelBytes;
  for (const GdcmProbeHeader & h : headers)
  {
    requests.push_back({ h.decode ? h.header : WithEmptyPixelData(h.header, h.explicitVR, h.bigEndian), h.decode });
    pixelBytes.push_back(h.pixelBytes);
  }
  return GdcmWorker::Instance().Read(requests, pixelBytes, seconds);
#else
  (void)seconds;
  return std::vector<std::string>(headers.size());
#endif
}

} // namespace itk
