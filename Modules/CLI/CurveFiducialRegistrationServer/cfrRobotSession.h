/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRobotSession_h
#define cfrRobotSession_h

#include "cfrSeriesTracker.h"
#include "cfrServerSettings.h"

#include "itkBRPRobotConnection.h"

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

namespace cfr
{
namespace cli
{
/** \class RobotSession
 * \brief The BRP robot's calibration session, held by the node for as long as it runs: the
 * robot forgets its calibration when its client disconnects. A thread of its own connects
 * (START_UP, CALIBRATION), watches the connection, and after a break reconnects (an attempt a
 * second, then every five) and re-sends the last calibration the robot accepted, or the one of
 * a series registered while the robot was unreachable.
 * \ingroup CurveFiducialRegistration */
class RobotSession
{
public:
  using MatrixType = itk::BRPRobotConnection::MatrixType;

  RobotSession(const RobotSessionSettings & settings, ServerLog & log);
  ~RobotSession();
  RobotSession(const RobotSession &) = delete;
  RobotSession &
  operator=(const RobotSession &) = delete;

  /** Connects at once, then keeps the session on its own thread. */
  void
  Start();
  /** Ends the session: the connection closed, the thread joined. */
  void
  Stop();

  /** `imageFromFrame` (image side in RAS) of series `series` to the robot: ExitSuccess and
   * "accepted", or "pending (why)" to be sent on reconnection; ExitRobotSendFailed and the
   * robot's refusal. */
  std::pair<int, std::string>
  Send(const std::string & series, const MatrixType & imageFromFrame);

private:
  void
  Run();
  /** One attempt to connect; on success the calibration owed is sent. */
  void
  Reconnect();
  /** Sends the pending calibration, else the last accepted one; "" when there is none. */
  std::string
  Resend();
  /** Logs the break; `afterSending`: lost again as soon as reconnected, so the back-off goes on. */
  void
  Lost(const std::string & why, bool afterSending);

  using Clock = std::chrono::steady_clock;

  itk::BRPRobotConnection m_Robot;
  ServerLog &             m_Log;
  std::mutex              m_Mutex;
  std::condition_variable m_Wake;
  std::atomic<bool>       m_Stopping{ false };
  std::thread             m_Thread;
  bool                    m_HasLast = false, m_HasPending = false, m_EverOpen = false;
  MatrixType              m_Last, m_Pending;
  std::string             m_PendingSeries;
  int                     m_Failures = 0;
  Clock::time_point       m_NextAttempt;
};

/** The calibration the BRP robot takes for a registration: the report's image_from_robot
 * (image_from_frame: brp gives no robotFromDevice) with its image side in RAS. Throws
 * std::runtime_error naming the report. */
itk::BRPRobotConnection::MatrixType
CalibrationFromReport(const std::string & reportPath);

} // namespace cli
} // namespace cfr

#endif
