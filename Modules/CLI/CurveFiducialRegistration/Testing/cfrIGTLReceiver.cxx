/*=========================================================================
 *  A robot's controller for the tests: an OpenIGTLink server on an ephemeral port of
 *  127.0.0.1 that takes one connection and writes what it received, read with the
 *  specification's framing (cfrIGTLTestWire.h), not the sender's library.
 *
 *    cfrIGTLReceiver PORTFILE OUTFILE [SECONDS [take|close|reset]]
 *
 *  Writes the port to PORTFILE once listening, waits at most SECONDS (default 60) for a
 *  connection. take (the default): writes one line per message to OUTFILE until the client's
 *  end of stream, then closes:
 *    TRANSFORM <device> <m00> <m01> <m02> <m03> <m10> ... <m23>
 *    STATUS <device> <code> <name>|<text>
 *    META <type> <key>=<value> ...          (after a header-version-2 message)
 *    BADCRC <type> | OTHER <type>
 *  close: closes the connection at once, reading nothing; reset: resets it at once.
 *  Exit 0 when a connection came, 1 otherwise.
 *=========================================================================*/
#include "cfrIGTLTestWire.h"

#include <cstdlib>
#include <iomanip>
#include <iostream>

namespace
{
void
WriteLine(std::ostream & out, const cfrtest::Message & m)
{
  if (!m.crcOK)
  {
    out << "BADCRC " << m.type << "\n";
    return;
  }
  if (m.type == "TRANSFORM" && m.content.size() == 48)
  {
    out << "TRANSFORM " << m.name;
    for (double v : cfrtest::TransformRows(m.content))
    {
      out << " " << v;
    }
    out << "\n";
  }
  else if (m.type == "STATUS" && m.content.size() >= 31)
  {
    // code (2), subcode (8), error name (20), status string (null-terminated)
    out << "STATUS " << m.name << " " << cfrtest::Get(m.content.data(), 2) << " " << cfrtest::Text(&m.content[10], 20)
        << "|" << cfrtest::Text(&m.content[30], m.content.size() - 30) << "\n";
  }
  else
  {
    out << "OTHER " << m.type << "\n";
  }
  if (m.version == 2)
  {
    out << "META " << m.type;
    for (const auto & kv : m.meta)
    {
      out << " " << kv.first << "=" << kv.second;
    }
    out << "\n";
  }
}
} // namespace

int
main(int argc, char * argv[])
{
  if (argc < 3)
  {
    std::cerr << "usage: cfrIGTLReceiver PORTFILE OUTFILE [SECONDS [take|close|reset]]\n";
    return 2;
  }
  const int         seconds = argc > 3 ? std::atoi(argv[3]) : 60;
  const std::string mode = argc > 4 ? argv[4] : "take";
  const int         listener = cfrtest::Listen(argv[1]);
  if (listener < 0)
  {
    std::cerr << "cfrIGTLReceiver: cannot listen\n";
    return 2;
  }
  const int client = cfrtest::Accept(listener, seconds);
  if (client < 0)
  {
    return 1;
  }
  std::ofstream out(argv[2]);
  if (mode == "reset")
  {
    const linger now = { 1, 0 }; // close with a reset
    setsockopt(client, SOL_SOCKET, SO_LINGER, &now, sizeof now);
  }
  if (mode == "close" || mode == "reset")
  {
    close(client);
    return 0;
  }
  out << std::setprecision(9);
  cfrtest::Message m;
  while (cfrtest::ReadMessage(client, m, 10))
  {
    WriteLine(out, m);
  }
  close(client);
  return 0;
}
