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
/** Connected, but a message could not be sent whole (the connection broke or stalled). */
itkDeclareExceptionMacro(OpenIGTLinkSendError, ExceptionObject, "OpenIGTLink send failed");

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

  /** image_from_robot (LPS image side), rigid. */
  itkSetConstObjectMacro(Transform, TransformType);
  itkGetConstObjectMacro(Transform, TransformType);

  /** The verdict the STATUS message carries: OK (code 1) or not (code 2, "unknown error"), a
   * short name (at most 20 characters, e.g. "Converged") and a message. */
  void
  SetStatus(bool ok, const std::string & name, const std::string & message);

  /** Connect, send TRANSFORM then STATUS, close. */
  void
  Send();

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
  TransformType::ConstPointer m_Transform;
  bool                        m_StatusOK = true;
  std::string                 m_StatusName = "OK";
  std::string                 m_StatusMessage;
};

} // namespace itk

#endif
