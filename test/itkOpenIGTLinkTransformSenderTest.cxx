/*=========================================================================
 *  Tests of the OpenIGTLink sender, against a server of the same library on 127.0.0.1, and
 *  against peers that close, reset or never answer.
 *=========================================================================*/
#include "itkOpenIGTLinkTransformSender.h"

#include "itkAffineTransform.h"
#include "itkVersorRigid3DTransform.h"

#include "igtlMessageHeader.h"
#include "igtlServerSocket.h"
#include "igtlStatusMessage.h"
#include "igtlTransformMessage.h"

#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <fcntl.h>
#include <chrono>
#include <functional>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

namespace
{
using Sender = itk::OpenIGTLinkTransformSender;

/** What a robot's controller received: the messages of one connection, CRC-checked. */
struct Received
{
  std::vector<std::string> types;
  std::string              transformDevice, statusDevice, statusName, statusText;
  int                      statusCode = -1;
  igtl::Matrix4x4          matrix;
  bool                     crcOk = true;
  std::string              error;
};

/** A server of OpenIGTLink's own library on an ephemeral port, serving one connection in a thread. */
class RobotServer
{
public:
  RobotServer()
  {
    m_Server = igtl::ServerSocket::New();
    if (m_Server->CreateServer(0) != 0)
    {
      throw std::runtime_error("cannot create a server socket");
    }
    m_Port = m_Server->GetServerPort();
    m_Thread = std::thread([this]() { Serve(); });
  }
  ~RobotServer()
  {
    if (m_Thread.joinable())
    {
      m_Thread.join();
    }
  }
  int
  Port() const
  {
    return m_Port;
  }
  const Received &
  Wait()
  {
    m_Thread.join();
    return m_Received;
  }

private:
  void
  Serve()
  {
    igtl::ClientSocket::Pointer client = m_Server->WaitForConnection(20000);
    if (!client)
    {
      m_Received.error = "no connection";
      return;
    }
    while (true)
    {
      igtl::MessageHeader::Pointer header = igtl::MessageHeader::New();
      header->InitPack();
      if (client->Receive(header->GetPackPointer(), header->GetPackSize()) != header->GetPackSize())
      {
        return; // the sender closed the connection
      }
      header->Unpack();
      const std::string type = header->GetDeviceType();
      m_Received.types.push_back(type);
      igtl::MessageBase::Pointer body;
      if (type == "TRANSFORM")
      {
        body = igtl::TransformMessage::New();
      }
      else if (type == "STATUS")
      {
        body = igtl::StatusMessage::New();
      }
      else
      {
        m_Received.error = "unexpected message " + type;
        client->Skip(header->GetBodySizeToRead());
        continue;
      }
      body->SetMessageHeader(header);
      body->AllocatePack();
      client->Receive(body->GetPackBodyPointer(), body->GetPackBodySize());
      m_Received.crcOk = m_Received.crcOk && (body->Unpack(1) & igtl::MessageHeader::UNPACK_BODY);
      if (auto * t = dynamic_cast<igtl::TransformMessage *>(body.GetPointer()))
      {
        m_Received.transformDevice = t->GetDeviceName();
        t->GetMatrix(m_Received.matrix);
      }
      if (auto * s = dynamic_cast<igtl::StatusMessage *>(body.GetPointer()))
      {
        m_Received.statusDevice = s->GetDeviceName();
        m_Received.statusCode = s->GetCode();
        m_Received.statusName = s->GetErrorName();
        m_Received.statusText = s->GetStatusString();
      }
    }
  }

  igtl::ServerSocket::Pointer m_Server;
  int                         m_Port = 0;
  std::thread                 m_Thread;
  Received                    m_Received;
};

/** A listening socket on 127.0.0.1 that nobody accepts from, to see whether anyone connected. */
class SilentListener
{
public:
  explicit SilentListener(int backlog)
  {
    m_Fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t length = sizeof a;
    if (bind(m_Fd, reinterpret_cast<sockaddr *>(&a), sizeof a) != 0 || listen(m_Fd, backlog) != 0 ||
        getsockname(m_Fd, reinterpret_cast<sockaddr *>(&a), &length) != 0)
    {
      throw std::runtime_error("cannot listen on 127.0.0.1");
    }
    m_Port = ntohs(a.sin_port);
  }
  ~SilentListener()
  {
    for (int fd : m_Clients)
    {
      close(fd);
    }
    close(m_Fd);
  }
  int
  Port() const
  {
    return m_Port;
  }
  /** In a thread: the next client, within 5 s, read to its end of stream and never answered
   * ("drain"); or every client until Stop() (the sender retries a connection reset before its first
   * byte, and a retry left in the accept queue would hold the bytes), closed at once ("close") or
   * reset at once ("reset"). */
  std::thread
  Peer(const std::string & mode)
  {
    return std::thread([this, mode]() {
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      bool       served = false;
      while (!(served && mode == "drain") && !m_Stop && std::chrono::steady_clock::now() < deadline)
      {
        pollfd p = { m_Fd, POLLIN, 0 };
        if (poll(&p, 1, 50) <= 0)
        {
          continue;
        }
        const int fd = accept(m_Fd, nullptr, nullptr);
        served = true;
        if (mode == "reset")
        {
          const linger now = { 1, 0 };
          setsockopt(fd, SOL_SOCKET, SO_LINGER, &now, sizeof now);
        }
        char buffer[256];
        while (mode == "drain" && recv(fd, buffer, sizeof buffer, 0) > 0)
        {}
        close(fd);
      }
    });
  }
  /** Ends a Peer's service. */
  void
  Stop()
  {
    m_Stop = true;
  }
  /** Fill the accept queue (Linux then drops further handshakes: a host that does not answer). */
  void
  Fill()
  {
    const int   fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(m_Port);
    if (connect(fd, reinterpret_cast<sockaddr *>(&a), sizeof a) != 0)
    {
      throw std::runtime_error("cannot fill the queue");
    }
    m_Clients.push_back(fd);
  }
  bool
  SomeoneConnected() const
  {
    const int flags = fcntl(m_Fd, F_GETFL, 0);
    fcntl(m_Fd, F_SETFL, flags | O_NONBLOCK);
    const int fd = accept(m_Fd, nullptr, nullptr);
    fcntl(m_Fd, F_SETFL, flags);
    if (fd >= 0)
    {
      close(fd);
      return true;
    }
    return false;
  }

private:
  int               m_Fd = -1;
  int               m_Port = 0;
  std::vector<int>  m_Clients;
  std::atomic<bool> m_Stop{ false };
};

itk::VersorRigid3DTransform<double>::Pointer
ImageFromRobot()
{
  auto                                            t = itk::VersorRigid3DTransform<double>::New();
  itk::VersorRigid3DTransform<double>::VersorType v;
  itk::VersorRigid3DTransform<double>::AxisType   axis;
  axis[0] = 0.3;
  axis[1] = -0.5;
  axis[2] = 0.8;
  v.Set(axis, 0.7);
  t->SetRotation(v);
  itk::VersorRigid3DTransform<double>::OutputVectorType translation;
  translation[0] = 12.5;
  translation[1] = -40.25;
  translation[2] = 101.0;
  t->SetTranslation(translation);
  return t;
}

Sender::Pointer
SenderTo(int port)
{
  Sender::Pointer sender = Sender::New();
  sender->SetHostname("127.0.0.1");
  sender->SetPort(port);
  sender->SetConnectTimeout(2);
  sender->SetRetryDelay(0);
  return sender;
}

TEST(OpenIGTLinkSender, TheRobotReceivesImageFromRobotInRASThenTheVerdict)
{
  RobotServer server;
  auto        imageFromRobot = ImageFromRobot();
  auto        sender = SenderTo(server.Port());
  sender->SetTransform(imageFromRobot);
  sender->SetStatus(true, "Converged", "rms 0.12 mm, 96 points in 30 slices");
  ASSERT_NO_THROW(sender->Send());
  const Received & got = server.Wait();
  ASSERT_EQ(got.error, "");
  ASSERT_EQ(got.types, (std::vector<std::string>{ "TRANSFORM", "STATUS" }));
  EXPECT_TRUE(got.crcOk);
  EXPECT_EQ(got.transformDevice, "image_from_robot");
  EXPECT_EQ(got.statusDevice, "image_from_robot");
  EXPECT_EQ(got.statusCode, igtl::StatusMessage::STATUS_OK);
  EXPECT_EQ(got.statusName, "Converged");
  EXPECT_EQ(got.statusText, "rms 0.12 mm, 96 points in 30 slices");
  // The matrix maps robot points to the image's RAS: x_RAS = diag(-1,-1,1) image_from_robot(x).
  for (const std::array<double, 3> & coordinates :
       { std::array<double, 3>{ 0, 0, 0 }, { 30, -20, 55 }, { -7, 3, -90 } })
  {
    const itk::Point<double, 3> robot(coordinates.data());
    const itk::Point<double, 3> image = imageFromRobot->TransformPoint(robot);
    for (int r = 0; r < 3; ++r)
    {
      double ras = got.matrix[r][3];
      for (int c = 0; c < 3; ++c)
      {
        ras += got.matrix[r][c] * robot[c];
      }
      EXPECT_NEAR(ras, (r < 2 ? -1 : 1) * image[r], 2e-5 * (1 + std::abs(image[r]))) << "row " << r; // 32-bit floats
    }
  }
  EXPECT_EQ(got.matrix[3][0], 0);
  EXPECT_EQ(got.matrix[3][3], 1);
  // And it is the matrix the sender says it sends.
  const Sender::MatrixType m = Sender::MessageMatrix(imageFromRobot);
  for (int r = 0; r < 4; ++r)
  {
    for (int c = 0; c < 4; ++c)
    {
      EXPECT_NEAR(got.matrix[r][c], m(r, c), 1e-5 * (1 + std::abs(m(r, c))));
    }
  }
}

TEST(OpenIGTLinkSender, TheDeviceNameAndAFailedVerdictGoAsGiven)
{
  RobotServer server;
  auto        sender = SenderTo(server.Port());
  sender->SetServer("127.0.0.1:" + std::to_string(server.Port()));
  sender->SetTransform(ImageFromRobot());
  sender->SetDeviceName("ZFrameToRobot");
  sender->SetStatus(false, "Ambiguous", "two poses fit");
  ASSERT_NO_THROW(sender->Send());
  const Received & got = server.Wait();
  EXPECT_EQ(got.transformDevice, "ZFrameToRobot");
  EXPECT_EQ(got.statusDevice, "ZFrameToRobot");
  EXPECT_EQ(got.statusCode, igtl::StatusMessage::STATUS_UNKNOWN_ERROR);
  EXPECT_EQ(got.statusName, "Ambiguous");
}

TEST(OpenIGTLinkSender, ARefusedConnectionIsAConnectionErrorNamingTheServer)
{
  int port = 0;
  {
    SilentListener closed(1); // take a free port, then free it: nobody listens there
    port = closed.Port();
  }
  auto sender = SenderTo(port);
  sender->SetTransform(ImageFromRobot());
  try
  {
    sender->Send();
    FAIL() << "sent to a closed port";
  }
  catch (const itk::OpenIGTLinkConnectionError & e)
  {
    const std::string what = e.GetDescription();
    EXPECT_NE(what.find("127.0.0.1:" + std::to_string(port)), std::string::npos) << what;
    EXPECT_NE(what.find("refused"), std::string::npos) << what;
    EXPECT_NE(what.find("tried twice"), std::string::npos) << what;
  }
}

TEST(OpenIGTLinkSender, AServerThatNeverAnswersTimesOut)
{
  SilentListener full(0);
  full.Fill(); // further handshakes are dropped, as by a host that is down
  auto sender = SenderTo(full.Port());
  sender->SetConnectTimeout(0.2);
  sender->SetTransform(ImageFromRobot());
  try
  {
    sender->Send();
    FAIL() << "connected to a server that does not answer";
  }
  catch (const itk::OpenIGTLinkConnectionError & e)
  {
    EXPECT_NE(std::string(e.GetDescription()).find("no answer within 0.2 s"), std::string::npos) << e.GetDescription();
  }
}

TEST(OpenIGTLinkSender, NothingIsSentForInputThatCannotBeSentRight)
{
  SilentListener listener(4);
  const auto     refused = [&](const std::function<void(Sender *)> & setUp, const std::string & message) {
    auto sender = SenderTo(listener.Port());
    sender->SetTransform(ImageFromRobot());
    setUp(sender);
    try
    {
      sender->Send();
      ADD_FAILURE() << "sent: " << message;
    }
    catch (const itk::OpenIGTLinkConnectionError &)
    {
      ADD_FAILURE() << "tried to connect: " << message;
    }
    catch (const itk::ExceptionObject & e)
    {
      EXPECT_NE(std::string(e.GetDescription()).find(message), std::string::npos) << e.GetDescription();
    }
    EXPECT_FALSE(listener.SomeoneConnected()) << message;
  };
  refused([](Sender * s) { s->SetTransform(nullptr); }, "no transform");
  refused(
    [](Sender * s) {
      auto scaled = itk::AffineTransform<double, 3>::New();
      scaled->Scale(1.01);
      s->SetTransform(scaled);
    },
    "not rigid");
  refused(
    [](Sender * s) {
      auto broken = ImageFromRobot();
      auto t = broken->GetTranslation();
      t[1] = std::nan("");
      broken->SetTranslation(t);
      s->SetTransform(broken);
    },
    "not finite");
  refused([](Sender * s) { s->SetDeviceName("a_device_name_of_21_ch"); }, "cannot be an OpenIGTLink name");
  refused([](Sender * s) { s->SetDeviceName(""); }, "cannot be an OpenIGTLink name");
  refused([](Sender * s) { s->SetDeviceName("tab\there"); }, "cannot be an OpenIGTLink name");
  refused([](Sender * s) { s->SetStatus(true, "a status name far too long", ""); }, "cannot be an OpenIGTLink name");
  refused([](Sender * s) { s->SetConnectTimeout(0); }, "positive timeout");
  refused([](Sender * s) { s->SetHeaderVersion(3); }, "give 1 or 2");
  refused([](Sender * s) { s->SetReplyTimeout(0); }, "reply timeout");
}

TEST(OpenIGTLinkSender, APeerThatClosesBeforeTakingTheMessagesIsASendError)
{
  for (int run = 0; run < 3; ++run)
  {
    SilentListener listener(4);
    std::thread    peer = listener.Peer("close");
    auto           sender = SenderTo(listener.Port());
    sender->SetTransform(ImageFromRobot());
    EXPECT_THROW(sender->Send(), itk::OpenIGTLinkSendError) << "run " << run;
    listener.Stop();
    peer.join();
  }
}

TEST(OpenIGTLinkSender, APeerThatResetsAtOnceIsNeverADelivery)
{
  for (int run = 0; run < 3; ++run)
  {
    SilentListener listener(4);
    std::thread    peer = listener.Peer("reset");
    auto           sender = SenderTo(listener.Port());
    sender->SetTransform(ImageFromRobot());
    // Reset before the first byte: unreachable; after it: not taken.
    EXPECT_THROW(sender->Send(), itk::ExceptionObject) << "run " << run;
    listener.Stop();
    peer.join();
  }
}

TEST(OpenIGTLinkSender, ARobotThatNeverAcknowledgesFailsWithinTheReplyTimeout)
{
  SilentListener listener(4);
  std::thread    peer = listener.Peer("drain");
  auto           sender = SenderTo(listener.Port());
  sender->SetTransform(ImageFromRobot());
  sender->SetProtocol(Sender::ProtocolEnum::BRP);
  sender->SetReplyTimeout(0.3);
  const auto start = std::chrono::steady_clock::now();
  try
  {
    sender->Send();
    ADD_FAILURE() << "a calibration without the robot's acknowledgement";
  }
  catch (const itk::OpenIGTLinkRobotRefusal & e)
  {
    ADD_FAILURE() << "not a refusal: " << e.GetDescription();
  }
  catch (const itk::OpenIGTLinkSendError & e)
  {
    EXPECT_NE(std::string(e.GetDescription()).find("sent no STRING ACK_"), std::string::npos) << e.GetDescription();
    EXPECT_NE(std::string(e.GetDescription()).find("START_UP"), std::string::npos) << e.GetDescription();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 3.0);
  peer.join();
}

TEST(OpenIGTLinkSender, HostsAreResolvedBeforeAnyWork)
{
  EXPECT_EQ(Sender::ResolveProblem("127.0.0.1", 18944), "");
  EXPECT_EQ(Sender::ResolveProblem("localhost", 18944), "");
  EXPECT_NE(Sender::ResolveProblem("no-such-robot.invalid", 18944).find("unknown host"), std::string::npos);
  EXPECT_NE(Sender::ResolveProblem("127.0.0.1", 0), "");
  EXPECT_NE(Sender::ResolveProblem("", 18944), "");
}

TEST(OpenIGTLinkSender, ServerTextIsHostColonPort)
{
  auto sender = Sender::New();
  sender->SetServer("robot.local:18944");
  EXPECT_EQ(sender->GetHostname(), std::string("robot.local"));
  EXPECT_EQ(sender->GetPort(), 18944);
  sender->SetServer("[::1]:2000");
  EXPECT_EQ(sender->GetHostname(), std::string("::1"));
  EXPECT_EQ(sender->GetPort(), 2000);
  for (const char * bad : { "robot", "robot:", ":18944", "robot:0", "robot:65536", "robot:12x", "robot:-5", "" })
  {
    EXPECT_THROW(sender->SetServer(bad), itk::ExceptionObject) << bad;
  }
}

} // namespace
