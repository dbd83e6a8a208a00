/*=========================================================================
 *  CurveFiducialRegistration — ITK layer.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef itkBRPCalibrationSession_h
#define itkBRPCalibrationSession_h

#include "itkMatrix.h"

#include "igtlMessageBase.h"

#include <string>

namespace itk
{
namespace igtlwire
{
struct Received;
}

/** \class BRPCalibrationSession
 * \brief The BRP prostate robot's calibration session on a connected socket: START_UP and
 * CALIBRATION commands, each acknowledged; the TRANSFORM CLB_<id>, its echo compared; the
 * robot's STATUS CALIBRATION verdict (OpenIGTLinkTransformSender describes the protocol).
 * Throws OpenIGTLinkSendError, or OpenIGTLinkRobotRefusal for a code other than 1.
 * \ingroup CurveFiducialRegistration
 */
class BRPCalibrationSession
{
public:
  BRPCalibrationSession(int fd, const std::string & server, int headerVersion, int milliseconds);

  /** Send `imageFromFrame` (image side in RAS) as the robot's calibration: StartUp(), then
   * SendCalibration(). */
  void
  Calibrate(const Matrix<double, 4, 4> & imageFromFrame);

  /** START_UP, then CALIBRATION, each acknowledged: the robot awaits a calibration. */
  void
  StartUp();

  /** TRANSFORM CLB_<id> in the CALIBRATION phase, its echo compared, the robot's verdict. */
  void
  SendCalibration(const Matrix<double, 4, 4> & imageFromFrame);

private:
  std::string
  NextId();
  void
  Send(igtl::MessageBase * message, const std::string & what);
  /** The next message of `type` named `name`; others (the robot's phase reports) are passed over. */
  igtlwire::Received
  Await(const std::string & type, const std::string & name, const std::string & after);
  void
  Command(const std::string & phase);

  int         m_Fd;
  std::string m_Server;
  int         m_HeaderVersion, m_Milliseconds;
  unsigned    m_Id, m_Count = 0;
};

} // namespace itk

#endif
