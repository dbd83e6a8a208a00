/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRobotOutputs_h
#define cfrRobotOutputs_h

#include "cfrRegistrationOutput.h"

namespace cfr
{
namespace cli
{
/** The "Robot and archive" group: the registration beyond its files (docs/slicer.md). */
class RobotOutput : public RegistrationOutput
{
public:
  std::pair<std::string, std::string>
  Group() const override;
};

/** \class OpenIGTLinkOutput
 * \brief To the robot's controller over OpenIGTLink (--igtlServer, --igtlDeviceName): sent last,
 * a converged registration only, once the files are written.
 * \ingroup CurveFiducialRegistration */
class OpenIGTLinkOutput : public RobotOutput
{
public:
  void
  AddParameters(ParameterTable & table) const override;
  /** ToolError ExitBadArguments: a server that is not host:port, a device name OpenIGTLink
   * cannot carry. */
  void
  Read(const Arguments & args, const RunInputs & inputs) override;
  bool
  IsRequested() const override
  {
    return !m_Server.empty();
  }
  /** ToolError ExitRobotUnreachable or ExitRobotSendFailed, saying that the files were written. */
  void
  Write(Outcome & outcome, OutputFiles & files) const override;
  std::string
  Noun() const override
  {
    return "the registration to the robot";
  }
  Stage
  WhenMade() const override
  {
    return Stage::AfterTheCommit;
  }
  std::vector<EnumName<ExitCode>>
  Failures() const override
  {
    return { { ExitRobotUnreachable, "robot-unreachable" }, { ExitRobotSendFailed, "robot-send-failed" } };
  }

private:
  std::string m_Server; // host:port; empty: nothing sent
  std::string m_DeviceName = "image_from_robot";
};

/** \class RegistrationObjectOutput
 * \brief The DICOM spatial registration object in the input series' study
 * (--outputRegistrationObject, --robotFrameOfReferenceUID).
 * \ingroup CurveFiducialRegistration */
class RegistrationObjectOutput : public RobotOutput
{
public:
  void
  AddParameters(ParameterTable & table) const override;
  /** ToolError ExitBadArguments: an invalid UID, or a registration object for an input that is
   * not DICOM. */
  void
  Read(const Arguments & args, const RunInputs & inputs) override;
  bool
  IsRequested() const override
  {
    return !m_Path.empty();
  }
  std::vector<File>
  Files() const override;
  /** Refers to the files the image was read from (itk::SliceFiles), when it was, and opens no
   * other file of the directory (the reader's header check has passed these; GDCM asserts on
   * some others). ToolError ExitUnreadableInput for the series' headers, ExitOutputFailed. */
  void
  Write(Outcome & outcome, OutputFiles & files) const override;
  std::string
  Noun() const override
  {
    return "the DICOM registration object";
  }

private:
  std::string m_Path, m_FrameOfReferenceUID; // the UID empty: generated
  std::string m_Input, m_SeriesUID;
};

} // namespace cli
} // namespace cfr

#endif
