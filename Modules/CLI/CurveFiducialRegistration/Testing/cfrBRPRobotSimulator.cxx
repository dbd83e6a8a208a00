/*=========================================================================
 *  The BRP prostate robot's calibration phase for the tests, written from its protocol: a
 *  server on an ephemeral port of 127.0.0.1 that serves one client at a time.
 *
 *    cfrBRPRobotSimulator PORTFILE LOGFILE SECONDS [accept|silent] [MAXOFFSET] [PORT]
 *
 *  Each connection starts in no phase. STRING CMD_<id> with a phase's name: START_UP from any
 *  phase, CALIBRATION from START_UP (else the phase is kept and STATUS <phase> code 10 says
 *  why); answered with STRING ACK_<id> (the text echoed) and STATUS <phase> code 1. In the
 *  CALIBRATION phase a TRANSFORM CLB_<suffix> is echoed as TRANSFORM ACK_<suffix>, then
 *  validated (finite, its rotation orthonormal to 1e-4 with determinant 1, its translation
 *  within MAXOFFSET mm, default 1000): STATUS CALIBRATION code 1 (accepted) or 10 (rejected,
 *  with why). Any other TRANSFORM is discarded. On disconnect the calibration is reset. A second
 *  client while one is served is closed at once. silent: reads everything, answers nothing.
 *  Serves clients until SECONDS pass without one. LOGFILE gets one line per event (CONNECT,
 *  PHASE <name>, REFUSED <phase>, CALIBRATED <12 values>, REJECTED <why>, DISCARDED <name>,
 *  SECOND-CLIENT-CLOSED, RESET). SIGUSR1 drops the client being served, as a robot that
 *  restarts does (DROPPED, then RESET); the next client is served as before. PORT (default 0:
 *  an ephemeral one, written to PORTFILE) is the port to listen on.
 *=========================================================================*/
#include "cfrIGTLTestWire.h"

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace
{
using cfrtest::Bytes;

volatile std::sig_atomic_t dropClient = 0;

extern "C" void
OnDropSignal(int)
{
  dropClient = 1;
}

Bytes
StringContent(const std::string & text)
{
  Bytes out;
  cfrtest::Put(out, 3, 2); // US-ASCII
  cfrtest::Put(out, text.size(), 2);
  out.insert(out.end(), text.begin(), text.end());
  return out;
}

Bytes
StatusContent(int code, const std::string & name, const std::string & text)
{
  Bytes out;
  cfrtest::Put(out, code, 2);
  cfrtest::Put(out, 0, 8);
  cfrtest::PutText(out, name, 20);
  out.insert(out.end(), text.begin(), text.end());
  out.push_back(0);
  return out;
}

/** Empty when the calibration matrix (3x4, row by row) is a rigid motion within reach. */
std::string
Invalid(const std::vector<double> & m, double maxOffset)
{
  for (double v : m)
  {
    if (!std::isfinite(v))
    {
      return "the calibration matrix is not finite";
    }
  }
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      double dot = 0;
      for (int k = 0; k < 3; ++k)
      {
        dot += m[4 * k + i] * m[4 * k + j];
      }
      if (std::abs(dot - (i == j ? 1 : 0)) > 1e-4)
      {
        return "the calibration's rotation is not orthonormal";
      }
    }
  }
  const double det =
    m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) + m[2] * (m[4] * m[9] - m[5] * m[8]);
  if (det < 0)
  {
    return "the calibration's rotation is a reflection";
  }
  const double offset = std::sqrt(m[3] * m[3] + m[7] * m[7] + m[11] * m[11]);
  if (offset > maxOffset)
  {
    std::ostringstream why;
    why << "the Z-frame is " << offset << " mm from the robot's origin, beyond its " << maxOffset << " mm";
    return why.str();
  }
  return std::string();
}

/** The robot's state for one connection. */
struct Connection
{
  int             fd;
  std::string     phase; // empty: no phase yet
  std::ofstream & log;
  double          maxOffset;
};

void
OnCommand(Connection & c, const cfrtest::Message & m)
{
  const std::string id = m.name.substr(4);
  const std::size_t length = m.content.size() >= 4 ? cfrtest::Get(&m.content[2], 2) : 0;
  const std::string text(m.content.begin() + std::min<std::size_t>(4, m.content.size()),
                         m.content.begin() + std::min<std::size_t>(4 + length, m.content.size()));
  cfrtest::WriteMessage(c.fd, "STRING", "ACK_" + id, StringContent(text));
  const bool allowed = text == "START_UP" || (text == "CALIBRATION" && c.phase == "START_UP");
  if (!allowed)
  {
    c.log << "REFUSED " << text << "\n";
    cfrtest::WriteMessage(c.fd, "STATUS", text, StatusContent(10, "Refused", "not from phase '" + c.phase + "'"));
    return;
  }
  c.phase = text;
  c.log << "PHASE " << text << "\n";
  cfrtest::WriteMessage(c.fd, "STATUS", text, StatusContent(1, "", ""));
}

void
OnTransform(Connection & c, const cfrtest::Message & m)
{
  if (c.phase != "CALIBRATION" || m.name.compare(0, 4, "CLB_") != 0 || m.content.size() != 48)
  {
    c.log << "DISCARDED " << m.name << "\n";
    return;
  }
  cfrtest::WriteMessage(c.fd, "TRANSFORM", "ACK_" + m.name.substr(4), m.content);
  const std::vector<double> matrix = cfrtest::TransformRows(m.content);
  const std::string         why = Invalid(matrix, c.maxOffset);
  if (!why.empty())
  {
    c.log << "REJECTED " << why << "\n";
    cfrtest::WriteMessage(c.fd, "STATUS", "CALIBRATION", StatusContent(10, "Rejected", why));
    return;
  }
  c.log << "CALIBRATED" << std::setprecision(9);
  for (double v : matrix)
  {
    c.log << " " << v;
  }
  c.log << "\n";
  cfrtest::WriteMessage(c.fd, "STATUS", "CALIBRATION", StatusContent(1, "Accepted", "calibration accepted"));
}

/** One client until it disconnects; a second client meanwhile is closed at once. */
void
Serve(int listener, Connection & c, bool silent)
{
  while (true)
  {
    pollfd    p[2] = { { c.fd, POLLIN, 0 }, { listener, POLLIN, 0 } };
    const int ready = poll(p, 2, 30000);
    if (ready <= 0 || dropClient)
    {
      return;
    }
    if (p[1].revents & POLLIN)
    {
      close(accept(listener, nullptr, nullptr));
      c.log << "SECOND-CLIENT-CLOSED\n";
    }
    if (!(p[0].revents & (POLLIN | POLLHUP | POLLERR)))
    {
      continue;
    }
    cfrtest::Message m;
    if (!cfrtest::ReadMessage(c.fd, m, 5))
    {
      return;
    }
    if (silent || !m.crcOK)
    {
      continue;
    }
    if (m.type == "STRING" && m.name.compare(0, 4, "CMD_") == 0)
    {
      OnCommand(c, m);
    }
    else if (m.type == "TRANSFORM")
    {
      OnTransform(c, m);
    }
    c.log.flush(); // a test reads the log while the client is served
  }
}
} // namespace

int
main(int argc, char * argv[])
{
  if (argc < 4)
  {
    std::cerr << "usage: cfrBRPRobotSimulator PORTFILE LOGFILE SECONDS [accept|silent] [MAXOFFSET] [PORT]\n";
    return 2;
  }
  const int     seconds = std::atoi(argv[3]);
  const bool    silent = argc > 4 && std::string(argv[4]) == "silent";
  const double  maxOffset = argc > 5 ? std::atof(argv[5]) : 1000.0;
  const int     listener = cfrtest::Listen(argv[1], argc > 6 ? std::atoi(argv[6]) : 0);
  std::ofstream log(argv[2]);
  if (listener < 0)
  {
    std::cerr << "cfrBRPRobotSimulator: cannot listen\n";
    return 2;
  }
  struct sigaction drop = {};
  drop.sa_handler = OnDropSignal; // no SA_RESTART: the wait on the client ends at once
  sigaction(SIGUSR1, &drop, nullptr);
  while (true)
  {
    int client = cfrtest::Accept(listener, seconds);
    while (client < 0 && dropClient) // a drop asked while no client is served
    {
      dropClient = 0;
      client = cfrtest::Accept(listener, seconds);
    }
    if (client < 0)
    {
      break;
    }
    log << "CONNECT\n" << std::flush;
    Connection c{ client, std::string(), log, maxOffset };
    Serve(listener, c, silent);
    close(client);
    if (dropClient)
    {
      dropClient = 0;
      log << "DROPPED\n";
    }
    log << "RESET\n" << std::flush; // the robot forgets the calibration with the client
  }
  return 0;
}
