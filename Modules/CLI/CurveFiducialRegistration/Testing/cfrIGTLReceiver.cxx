/*=========================================================================
 *  A robot's controller for the tests: an OpenIGTLink server of the same library on an
 *  ephemeral port of 127.0.0.1 that takes one connection and writes what it received.
 *
 *    cfrIGTLReceiver PORTFILE OUTFILE [SECONDS]
 *
 *  Writes the port to PORTFILE once listening, waits at most SECONDS (default 60) for a
 *  connection, then writes one line per message to OUTFILE, CRC-checked:
 *    TRANSFORM <device> <m00> <m01> <m02> <m03> <m10> ... <m23>
 *    STATUS <device> <code> <name>|<text>
 *  Exit 0 when a connection came, 1 otherwise.
 *=========================================================================*/
#include "igtlMessageHeader.h"
#include "igtlServerSocket.h"
#include "igtlStatusMessage.h"
#include "igtlTransformMessage.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <string>

int
main(int argc, char * argv[])
{
  if (argc < 3)
  {
    std::cerr << "usage: cfrIGTLReceiver PORTFILE OUTFILE [SECONDS]\n";
    return 2;
  }
  const unsigned long         seconds = argc > 3 ? std::strtoul(argv[3], nullptr, 10) : 60;
  igtl::ServerSocket::Pointer server = igtl::ServerSocket::New();
  if (server->CreateServer(0) != 0)
  {
    std::cerr << "cfrIGTLReceiver: cannot listen\n";
    return 2;
  }
  {
    const std::string temporary = std::string(argv[1]) + ".tmp";
    std::ofstream(temporary) << server->GetServerPort() << "\n";
    std::rename(temporary.c_str(), argv[1]); // the test waits for the whole file
  }
  igtl::ClientSocket::Pointer client = server->WaitForConnection(seconds * 1000);
  if (!client)
  {
    return 1;
  }
  std::ofstream out(argv[2]);
  out << std::setprecision(9);
  while (true)
  {
    igtl::MessageHeader::Pointer header = igtl::MessageHeader::New();
    header->InitPack();
    if (client->Receive(header->GetPackPointer(), header->GetPackSize()) != header->GetPackSize())
    {
      break;
    }
    header->Unpack();
    const std::string          type = header->GetDeviceType();
    igtl::MessageBase::Pointer message;
    if (type == "TRANSFORM")
    {
      message = igtl::TransformMessage::New();
    }
    else if (type == "STATUS")
    {
      message = igtl::StatusMessage::New();
    }
    else
    {
      out << "OTHER " << type << "\n";
      client->Skip(header->GetBodySizeToRead());
      continue;
    }
    message->SetMessageHeader(header);
    message->AllocatePack();
    client->Receive(message->GetPackBodyPointer(), message->GetPackBodySize());
    if (!(message->Unpack(1) & igtl::MessageHeader::UNPACK_BODY))
    {
      out << "BADCRC " << type << "\n";
      continue;
    }
    if (auto * t = dynamic_cast<igtl::TransformMessage *>(message.GetPointer()))
    {
      igtl::Matrix4x4 m;
      t->GetMatrix(m);
      out << "TRANSFORM " << t->GetDeviceName();
      for (int r = 0; r < 3; ++r)
      {
        for (int c = 0; c < 4; ++c)
        {
          out << " " << m[r][c];
        }
      }
      out << "\n";
    }
    if (auto * s = dynamic_cast<igtl::StatusMessage *>(message.GetPointer()))
    {
      out << "STATUS " << s->GetDeviceName() << " " << s->GetCode() << " " << s->GetErrorName() << "|"
          << s->GetStatusString() << "\n";
    }
  }
  return 0;
}
