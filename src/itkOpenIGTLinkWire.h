/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkOpenIGTLinkWire_h
#define itkOpenIGTLinkWire_h

#include "itkMatrix.h"

#include "igtlMessageBase.h"
#include "igtlTimeStamp.h"
#include "igtlTransformMessage.h"

#include <chrono>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace itk
{
/** OpenIGTLink on the wire for OpenIGTLinkTransformSender and BRPCalibrationSession: messages
 * framed in header version 1 or 2, sent and read within deadlines on a connected socket. Every
 * failure throws OpenIGTLinkSendError. */
namespace igtlwire
{
using Bytes = std::vector<unsigned char>;
using MetaData = std::vector<std::pair<std::string, std::string>>;
using Clock = std::chrono::steady_clock;

[[noreturn]] void
FailSend(const std::string & message);

std::uint64_t
GetBigEndian(const unsigned char * in, int bytes);

/** A zero-padded text field as a string. */
std::string
FixedText(const unsigned char * in, std::size_t size);

/** The message as it goes on the wire: the library's version-1 packing, or its content in the
 * version-2 frame (extended header, content, metadata header, metadata). */
Bytes
Frame(igtl::MessageBase * message, int headerVersion, const MetaData & meta, std::uint32_t id);

/** "0.3 s", "5 s": a duration for a message. */
std::string
Seconds(int milliseconds);

/** Milliseconds left before `deadline`, at least 0. */
int
MillisecondsUntil(Clock::time_point deadline);

/** `bytes` sent whole within `milliseconds`, else OpenIGTLinkSendError naming `what` and `server`. */
void
SendFramed(int fd, const Bytes & bytes, int milliseconds, const std::string & what, const std::string & server);

/** One message read: its type, device name and content (a version-2 message's metadata left). */
struct Received
{
  std::string type, name;
  Bytes       content;
};

/** Empty when a whole message with a good CRC came before `deadline`, "timeout", or why not. */
std::string
ReceiveMessage(int fd, Clock::time_point deadline, Received & message);

/** The TRANSFORM message of the 4x4 matrix (its values as OpenIGTLink's floats). */
igtl::TransformMessage::Pointer
TransformMessage(const Matrix<double, 4, 4> & m, const std::string & deviceName, igtl::TimeStamp::Pointer & now);

/** After the last message: the sending side shut, the peer's end of stream awaited (at most
 * `milliseconds`, 2 s at most). A reset, or a close before the bytes were taken (answered by the
 * peer's system with a reset), fails. */
void
ConfirmTaken(int fd, int milliseconds, const std::string & server);

} // namespace igtlwire
} // namespace itk

#endif
