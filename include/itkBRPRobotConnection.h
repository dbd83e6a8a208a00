/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkBRPRobotConnection_h
#define itkBRPRobotConnection_h

#include "itkMacro.h"
#include "itkMatrix.h"

#include <memory>
#include <string>

namespace itk
{
class BRPCalibrationSession;

/** \class BRPRobotConnection
 * \brief A calibration session with the BRP prostate robot that its caller keeps open: the
 * robot resets its calibration when its client disconnects, so a program that lives longer than
 * one registration (a DICOM node) holds the connection and sends each calibration on it.
 *
 * Open() connects (ConnectTimeout per attempt, no retry: the caller decides when to try again;
 * OpenIGTLinkConnectionError) and runs START_UP and CALIBRATION; Calibrate() sends one
 * TRANSFORM CLB_<id> on the open connection, compares its echo and reads the robot's verdict
 * (OpenIGTLinkRobotRefusal with the robot's code and message, the connection kept;
 * OpenIGTLinkSendError, the connection closed). Check() tells a broken connection (the robot
 * restarted, reset or ended the stream) without blocking. The messages are those of
 * OpenIGTLinkTransformSender's BRP protocol, which runs the same session once.
 * \ingroup CurveFiducialRegistration
 */
class BRPRobotConnection
{
public:
  ITK_DISALLOW_COPY_AND_MOVE(BRPRobotConnection);
  using MatrixType = Matrix<double, 4, 4>;

  /** `host`, `port` of the robot; header version 1 or 2; seconds per reply and per connect. */
  BRPRobotConnection(const std::string & host, int port, int headerVersion, double replyTimeout, double connectTimeout);
  ~BRPRobotConnection();

  /** Connect, then START_UP and CALIBRATION. Closes first if open. */
  void
  Open();

  /** `imageFromFrame` (image side in RAS) as the robot's calibration, on the open connection. */
  void
  Calibrate(const MatrixType & imageFromFrame);

  /** Empty while the connection is open and the robot has not ended it; else why it ended
   * (the connection is then closed). The robot's own reports meanwhile are passed over. */
  std::string
  Check();

  void
  Close();

  bool
  IsOpen() const
  {
    return m_Fd >= 0;
  }

  /** "the OpenIGTLink server host:port", as every message names it. */
  const std::string &
  GetServer() const
  {
    return m_Server;
  }

private:
  std::string                            m_Host, m_Server;
  int                                    m_Port, m_HeaderVersion, m_ReplyMilliseconds, m_ConnectMilliseconds;
  int                                    m_Fd = -1;
  std::unique_ptr<BRPCalibrationSession> m_Session;
};

} // namespace itk

#endif
