/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkOpenIGTLinkTransformSender_h
#define itkOpenIGTLinkTransformSender_h

#include "itkMatrixOffsetTransformBase.h"
#include "itkObject.h"
#include "itkObjectFactory.h"

#include <string>

/** The robot's server could not be reached: unknown host, refused, or no answer within the
 * timeout, after the retry. */
itkDeclareExceptionMacro(OpenIGTLinkConnectionError, ExceptionObject, "OpenIGTLink server unreachable");
/** Connected, but a message could not be sent whole (the connection broke or stalled), the peer
 * closed or reset the connection before taking it, or a reply did not come in time. */
itkDeclareExceptionMacro(OpenIGTLinkSendError, ExceptionObject, "OpenIGTLink send failed");
/** The robot answered and refused the calibration (its code and message in the description). */
itkDeclareExceptionMacro(OpenIGTLinkRobotRefusal, OpenIGTLinkSendError, "the robot refused the calibration");

namespace itk
{
/** \class OpenIGTLinkTransformSender
 * \brief Sends a registration to a robot's controller over OpenIGTLink: one TRANSFORM message,
 * then one STATUS message with the verdict, to the server at Hostname:Port.
 *
 * The transform given is **image_from_robot** in ITK's frame, as
 * CurveFiducialRegistrationFilter outputs it (LPS image coordinates: x_image = M x_robot + t).
 * The TRANSFORM message carries the same mapping with the image side in RAS, the convention of
 * 3D Slicer's OpenIGTLinkIF: x_RAS = diag(-1, -1, 1) (M x_robot + t), robot coordinates
 * unchanged (the robot frame has no LPS or RAS). In Slicer the message becomes a transform
 * node (named after DeviceName) whose "to parent" matrix this is: a model of the robot in its
 * own coordinates placed under it appears where the image shows the frame; the controller
 * maps a target picked in Slicer (RAS) to robot coordinates with its inverse. OpenIGTLink
 * carries the matrix in 32-bit floats (about 1e-7 relative).
 *
 * Connecting waits at most ConnectTimeout seconds per attempt and tries once more after
 * RetryDelay seconds; then it throws OpenIGTLinkConnectionError. A message that cannot be sent
 * whole within the same timeout throws OpenIGTLinkSendError. Every message names the server.
 * Nothing is sent before the transform and the device name have been checked.
 *
 * Protocol Plain: TRANSFORM then STATUS, then the sending side is shut and the peer's end of
 * stream awaited (at most ReplyTimeout, 2 s at most): a peer that reset the connection, or
 * closed it before taking the bytes (its system answers them with a reset), throws
 * OpenIGTLinkSendError. A peer that keeps the connection open past that wait is taken to have
 * received them.
 *
 * Protocol BRP: the calibration session of the BRP prostate robot (a server of one client,
 * whose phases change on STRING commands): STRING CMD_<id> "START_UP", its STRING ACK_<id>;
 * CMD_<id> "CALIBRATION", its ACK; TRANSFORM CLB_<id> (image_from_frame, image side in RAS:
 * the frame is the robot's own reference here); its TRANSFORM echo ACK_<id>, compared with what
 * was sent; then STATUS "CALIBRATION": code 1 accepted, anything else throws
 * OpenIGTLinkRobotRefusal with the robot's code and message. Each reply is awaited at most
 * ReplyTimeout seconds (else OpenIGTLinkSendError). The robot resets its calibration when the
 * connection closes.
 *
 * HeaderVersion 2 frames each message as OpenIGTLink's version-2 header does (extended header,
 * content, metadata), with the metadata MRMLNodeName (the device name) and, on a TRANSFORM,
 * TransformStatus "OK", as 3D Slicer's OpenIGTLinkIF sends them.
 * \ingroup CurveFiducialRegistration
 */
class OpenIGTLinkTransformSender : public Object
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(OpenIGTLinkTransformSender);
  using Self = OpenIGTLinkTransformSender;
  using Superclass = Object;
  using Pointer = SmartPointer<Self>;
  using ConstPointer = SmartPointer<const Self>;
  itkNewMacro(Self);
  itkTypeMacro(OpenIGTLinkTransformSender, Object);

  using TransformType = MatrixOffsetTransformBase<double, 3, 3>;
  using MatrixType = Matrix<double, 4, 4>;

  itkSetStringMacro(Hostname);
  itkGetStringMacro(Hostname);
  itkSetMacro(Port, int);
  itkGetConstMacro(Port, int);
  /** "host:port" (or "[v6 address]:port"); throws ExceptionObject naming what is wrong. */
  void
  SetServer(const std::string & hostColonPort);

  /** The TRANSFORM's and the STATUS's device name: at most 20 characters (the protocol's
   * limit), printable ASCII. Default "image_from_robot". */
  itkSetStringMacro(DeviceName);
  itkGetStringMacro(DeviceName);
  itkSetMacro(ConnectTimeout, double); ///< seconds per attempt; default 5
  itkGetConstMacro(ConnectTimeout, double);
  itkSetMacro(RetryDelay, double); ///< seconds before the one retry; default 1
  itkGetConstMacro(RetryDelay, double);
  itkSetMacro(ReplyTimeout, double); ///< seconds each reply is awaited; default 5
  itkGetConstMacro(ReplyTimeout, double);
  itkSetMacro(HeaderVersion, int); ///< 1 or 2; default 1
  itkGetConstMacro(HeaderVersion, int);

  enum class ProtocolEnum
  {
    Plain,
    BRP
  };
  itkSetEnumMacro(Protocol, ProtocolEnum);
  itkGetEnumMacro(Protocol, ProtocolEnum);

  /** image_from_robot (LPS image side), rigid. */
  itkSetConstObjectMacro(Transform, TransformType);
  itkGetConstObjectMacro(Transform, TransformType);

  /** The verdict the STATUS message carries: OK (code 1) or not (code 2, "unknown error"), a
   * short name (at most 20 characters, e.g. "Converged") and a message. */
  void
  SetStatus(bool ok, const std::string & name, const std::string & message);

  /** Connect, run the protocol, close. */
  void
  Send();

  /** Empty when `host` resolves to an address (port checked 1-65535), else why not: a typo is
   * caught before any work. */
  static std::string
  ResolveProblem(const std::string & host, int port);

  /** Whether OpenIGTLink can carry `name` as a device or status name: 1 to 20 printable ASCII
   * characters. */
  static bool
  IsValidName(const std::string & name);

  /** The matrix the TRANSFORM message carries for `imageFromRobot`: its image side in RAS. */
  static MatrixType
  MessageMatrix(const TransformType * imageFromRobot);

protected:
  OpenIGTLinkTransformSender() = default;
  ~OpenIGTLinkTransformSender() override = default;
  void
  PrintSelf(std::ostream & os, Indent indent) const override;

private:
  std::string                 m_Hostname = "localhost";
  int                         m_Port = 18944; // OpenIGTLink's registered port
  std::string                 m_DeviceName = "image_from_robot";
  double                      m_ConnectTimeout = 5.0;
  double                      m_RetryDelay = 1.0;
  double                      m_ReplyTimeout = 5.0;
  int                         m_HeaderVersion = 1;
  ProtocolEnum                m_Protocol = ProtocolEnum::Plain;
  TransformType::ConstPointer m_Transform;
  bool                        m_StatusOK = true;
  std::string                 m_StatusName = "OK";
  std::string                 m_StatusMessage;
};

} // namespace itk

#endif
