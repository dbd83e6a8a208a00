/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobotOutputs.h"

#include "itkCurveFiducialImageFile.h"
#include "itkCurveFiducialInputKind.h"
#include "itkDicomHeaderCheck.h"
#include "itkCurveFiducialTransformFile.h"
#include "itkDicomSeriesReference.h"
#include "itkOpenIGTLinkTransformSender.h"
#include "itkSpatialRegistrationObjectWriter.h"

#include <sstream>

namespace cfr
{
namespace cli
{
namespace
{
// The "Robot and archive" group's role.
RegistrationOutput::Role
RobotRole(const std::string & noun)
{
  RegistrationOutput::Role role;
  role.group = "Robot and archive";
  role.groupDescription = "Send the registration to the robot's controller; keep it as a DICOM object.";
  role.noun = noun;
  return role;
}

/** \class OpenIGTLinkOutput
 * \brief image_from_robot and the verdict to the robot's controller over OpenIGTLink.
 * \ingroup CurveFiducialRegistration */
class OpenIGTLinkOutput : public RegistrationOutput
{
public:
  OpenIGTLinkOutput()
  {
    m_Role = RobotRole("the registration to the robot");
    m_Role.stage = Stage::AfterTheCommit;
    m_Role.failures = { { ExitRobotUnreachable, "robot-unreachable" }, { ExitRobotSendFailed, "robot-send-failed" } };
  }
  void
  AddParameters(ParameterTable & table) const override;
  void
  Read(const Arguments & args, const RunInputs & inputs) override;
  bool
  IsRequested() const override
  {
    return !m_Server.empty();
  }
  void
  Write(Outcome & outcome, OutputFiles & files) const override;

private:
  std::string m_Server; // host:port; empty: nothing sent
  std::string m_DeviceName;
  std::string m_Protocol; // plain or brp
  int         m_HeaderVersion = 1;
  double      m_Timeout = 5;
};

/** \class RegistrationObjectOutput
 * \brief The DICOM spatial registration object, robot_from_image in the input series' study.
 * \ingroup CurveFiducialRegistration */
class RegistrationObjectOutput : public RegistrationOutput
{
public:
  RegistrationObjectOutput() { m_Role = RobotRole("the DICOM registration object"); }
  void
  AddParameters(ParameterTable & table) const override;
  void
  Read(const Arguments & args, const RunInputs & inputs) override;
  bool
  IsRequested() const override
  {
    return !m_Path.empty();
  }
  std::vector<File>
  Files() const override
  {
    return IsRequested() ? std::vector<File>{ { "--outputRegistrationObject", m_Path, { ".dcm" } } }
                         : std::vector<File>{};
  }
  void
  Write(Outcome & outcome, OutputFiles & files) const override;

private:
  /** The registered series' headers: of the slices read, else of the input named. */
  itk::DicomSeriesReference
  ReadSeries(const std::vector<std::string> & sliceFiles) const;
  /** A robot frame equal to the image's would make an object that registers a frame to itself. */
  void
  CheckRobotFrameIsNotTheImages() const;

  std::string m_Path, m_FrameOfReferenceUID; // the UID empty: generated
  std::string m_Input, m_SeriesUID;
};

void
OpenIGTLinkOutput::AddParameters(ParameterTable & t) const
{
  t.Add({ "igtlServer",
          "igtlServer",
          0,
          ParameterType::String,
          "",
          "Robot's OpenIGTLink server",
          "host:port of the robot's controller (e.g. 192.168.0.10:18944), resolved before any work. A converged "
          "registration only is sent, as --igtlProtocol says; 5 s connection timeout, one retry." });
  Parameter p = { "igtlDeviceName",
                  "igtlDeviceName",
                  0,
                  ParameterType::String,
                  "",
                  "OpenIGTLink device name",
                  "The messages' device name (at most 20 characters; the plain protocol's)." };
  p.defaultValue = "image_from_robot";
  t.Add(p);
  p = { "igtlProtocol",
        "igtlProtocol",
        0,
        ParameterType::StringEnumeration,
        "",
        "OpenIGTLink protocol",
        "plain: a TRANSFORM message (image_from_robot, the image side in RAS as 3D Slicer's OpenIGTLinkIF uses), "
        "then a STATUS message; delivered once the robot's end closes without a reset. brp: the BRP prostate "
        "robot's calibration session: STRING CMD_<id> START_UP and CALIBRATION, each acknowledged, then TRANSFORM "
        "CLB_<id> (image_from_frame: the robot frame is the Z-frame's), its echo compared, and STATUS CALIBRATION "
        "code 1 (accepted) or the robot's refusal (exit 72). The robot serves one client at a time and resets "
        "its calibration when the connection closes, which this tool does when it ends: brp suits a robot run "
        "without 3D Slicer, or a bench check." };
  p.defaultValue = "plain";
  p.elements = { "plain", "brp" };
  t.Add(p);
  p = { "igtlHeaderVersion",
        "igtlHeaderVersion",
        0,
        ParameterType::StringEnumeration,
        "",
        "OpenIGTLink header version",
        "1, or 2: the version-2 header with the metadata MRMLNodeName and TransformStatus, as 3D Slicer's "
        "OpenIGTLinkIF sends them." };
  p.defaultValue = "1";
  p.elements = { "1", "2" };
  t.Add(p);
  p = { "igtlTimeout",
        "igtlTimeout",
        0,
        ParameterType::Float,
        "",
        "OpenIGTLink reply timeout",
        "Seconds each of the robot's replies is awaited (brp), and the end of the robot's stream (plain, 2 s at "
        "most)." };
  p.defaultValue = "5";
  p.hasMinimum = p.hasMaximum = true;
  p.minimum = 0.1;
  p.maximum = 120;
  p.step = 0.1;
  t.Add(p);
}

void
OpenIGTLinkOutput::Read(const Arguments & args, const RunInputs & inputs)
{
  m_Server = args.GetString("igtlServer");
  m_DeviceName = args.GetString("igtlDeviceName");
  m_Protocol = args.GetString("igtlProtocol");
  m_HeaderVersion = args.GetString("igtlHeaderVersion") == "2" ? 2 : 1; // the parser takes only 1 or 2
  m_Timeout = args.GetDouble("igtlTimeout");
  if (!m_Server.empty())
  {
    auto sender = itk::OpenIGTLinkTransformSender::New();
    try
    {
      sender->SetServer(m_Server);
    }
    catch (const itk::ExceptionObject & e)
    {
      throw ToolError(ExitBadArguments, std::string("--igtlServer ") + e.GetDescription());
    }
    // A typo in the host is caught here, not after the registration has run.
    const std::string problem =
      itk::OpenIGTLinkTransformSender::ResolveProblem(sender->GetHostname(), sender->GetPort());
    if (!problem.empty())
    {
      throw ToolError(ExitBadArguments,
                      "--igtlServer " + m_Server + ": " + problem + "; give the robot's host name or address");
    }
  }
  if (m_Protocol == "brp" && !m_Server.empty() && !inputs.robotFromDeviceFile.empty())
  {
    throw ToolError(ExitBadArguments,
                    "--igtlProtocol brp sends the BRP robot image_from_frame (its kinematics hold the frame's "
                    "pose): leave out --robotFromDevice");
  }
  if (!itk::OpenIGTLinkTransformSender::IsValidName(m_DeviceName))
  {
    throw ToolError(ExitBadArguments,
                    "--igtlDeviceName \"" + m_DeviceName +
                      "\": OpenIGTLink carries 1 to 20 printable ASCII characters");
  }
}

void
OpenIGTLinkOutput::Write(Outcome & outcome, OutputFiles &) const
{
  const FitCounts    counts = CountFit(outcome.slices, outcome.result);
  std::ostringstream status;
  status << "converged: rms " << outcome.result.rmsResidual << " mm, " << counts.pointsUsed << " of "
         << counts.pointsFound << " points in " << counts.slicesUsed << " slices";
  auto sender = itk::OpenIGTLinkTransformSender::New();
  sender->SetServer(m_Server);
  sender->SetDeviceName(m_DeviceName);
  sender->SetTransform(itk::MakeRigidTransform(outcome.imageFromRobot));
  sender->SetStatus(true, "Converged", status.str());
  sender->SetHeaderVersion(m_HeaderVersion);
  sender->SetReplyTimeout(m_Timeout);
  sender->SetProtocol(m_Protocol == "brp" ? itk::OpenIGTLinkTransformSender::ProtocolEnum::BRP
                                          : itk::OpenIGTLinkTransformSender::ProtocolEnum::Plain);
  const std::string written = " (the outputs asked for are written; ";
  try
  {
    sender->Send();
  }
  catch (const itk::OpenIGTLinkConnectionError & e)
  {
    throw ToolError(ExitRobotUnreachable,
                    "--igtlServer: " + std::string(e.GetDescription()) + written + "nothing was sent to the robot)");
  }
  catch (const itk::OpenIGTLinkRobotRefusal & e)
  {
    throw ToolError(ExitRobotSendFailed,
                    "--igtlServer: " + std::string(e.GetDescription()) + written +
                      "the robot holds no calibration from this run)");
  }
  catch (const itk::OpenIGTLinkSendError & e)
  {
    throw ToolError(ExitRobotSendFailed,
                    "--igtlServer: " + std::string(e.GetDescription()) + written +
                      "the robot may have received part of it: do not use it before it is sent again whole)");
  }
  outcome.context.outputs.emplace_back("igtl_server", m_Server);
  outcome.context.outputs.emplace_back("igtl_protocol", m_Protocol);
}

void
RegistrationObjectOutput::AddParameters(ParameterTable & t) const
{
  Parameter p = { "outputRegistrationObject",
                  "outputRegistrationObject",
                  0,
                  ParameterType::File,
                  "output",
                  "DICOM registration object",
                  "A DICOM Spatial Registration object (.dcm) in the input series' study: it references the series "
                  "and holds robot_from_image, from the series' frame of reference to the robot's. Needs a DICOM "
                  "input." };
  p.fileExtensions = ".dcm";
  t.Add(p);
  t.Add({ "robotFrameOfReferenceUID",
          "robotFrameOfReferenceUID",
          0,
          ParameterType::String,
          "",
          "Robot Frame of Reference UID",
          "The robot's Frame of Reference UID in the registration object (not the input series' own); without it a new "
          "one is generated (and reported)." });
}

void
RegistrationObjectOutput::Read(const Arguments & args, const RunInputs & inputs)
{
  m_Path = args.GetString("outputRegistrationObject");
  m_FrameOfReferenceUID = args.GetString("robotFrameOfReferenceUID");
  m_Input = inputs.input;
  m_SeriesUID = inputs.seriesUID;
  if (!m_FrameOfReferenceUID.empty())
  {
    if (m_Path.empty())
    {
      throw ToolError(ExitBadArguments,
                      "--robotFrameOfReferenceUID goes into the registration object: give --outputRegistrationObject");
    }
    if (!itk::SpatialRegistrationObjectWriter::IsValidUID(m_FrameOfReferenceUID))
    {
      throw ToolError(ExitBadArguments,
                      "--robotFrameOfReferenceUID \"" + m_FrameOfReferenceUID +
                        "\" is not a DICOM UID (digits and dots, at most 64 characters)");
    }
  }
  if (!m_Path.empty() &&
      (!inputs.points.empty() || (!m_Input.empty() && !itk::IsDicomInput(itk::CurveFiducialInputKindOf(m_Input)))))
  {
    throw ToolError(ExitBadArguments,
                    "--outputRegistrationObject refers to the registered DICOM series: give a DICOM "
                    "directory or file as --input (not a volume file or a points file)");
  }
  CheckRobotFrameIsNotTheImages();
}

void
RegistrationObjectOutput::CheckRobotFrameIsNotTheImages() const
{
  if (m_FrameOfReferenceUID.empty() || m_Input.empty())
  {
    return;
  }
  const bool isDirectory = itk::CurveFiducialInputKindOf(m_Input) == itk::CurveFiducialInputKindEnum::DicomDirectory;
  if (!isDirectory)
  {
    // The header check first, as the input's read does: gdcm::Scanner asserts on some broken files.
    const itk::DicomSliceHeader header = itk::ReadDicomSliceHeader(m_Input);
    if (!header.isImage || header.LeftOut())
    {
      return;
    }
  }
  std::string imageFrame;
  try
  {
    imageFrame = ReadSeries(std::vector<std::string>()).frameOfReferenceUID;
  }
  catch (const itk::ExceptionObject &)
  {
    return; // the input's own read reports what is wrong with its files, and how
  }
  if (imageFrame == m_FrameOfReferenceUID)
  {
    throw ToolError(ExitBadArguments,
                    "--robotFrameOfReferenceUID " + m_FrameOfReferenceUID +
                      " is the input series' own Frame of Reference UID: give the robot's (or none, for a new one)");
  }
}

itk::DicomSeriesReference
RegistrationObjectOutput::ReadSeries(const std::vector<std::string> & sliceFiles) const
{
  if (!sliceFiles.empty())
  {
    return itk::ReadDicomSeriesReference(sliceFiles);
  }
  if (itk::CurveFiducialInputKindOf(m_Input) == itk::CurveFiducialInputKindEnum::DicomDirectory)
  {
    return itk::ReadDicomSeriesReference(m_Input, m_SeriesUID);
  }
  return itk::ReadDicomSeriesReference(std::vector<std::string>{ m_Input });
}

void
RegistrationObjectOutput::Write(Outcome & outcome, OutputFiles & files) const
{
  const std::vector<std::string> sliceFiles =
    outcome.image ? itk::SliceFiles(outcome.image) : std::vector<std::string>();
  itk::DicomSeriesReference series;
  try
  {
    series = ReadSeries(sliceFiles);
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ToolError(ExitUnreadableInput,
                    "--outputRegistrationObject: the series' headers: " + std::string(e.GetDescription()));
  }
  auto writer = itk::SpatialRegistrationObjectWriter::New();
  writer->SetFileName(files.Temporary(m_Path));
  writer->SetTransform(itk::MakeRigidTransform(outcome.imageFromRobot));
  writer->SetSeries(series);
  writer->SetRobotFrameOfReferenceUID(m_FrameOfReferenceUID);
  writer->SetSoftwareVersions(CFR_VERSION);
  try
  {
    writer->Write();
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ToolError(ExitOutputFailed, "--outputRegistrationObject " + m_Path + ": " + e.GetDescription());
  }
  outcome.context.outputs.emplace_back("registration_object", m_Path);
  outcome.context.outputs.emplace_back("robot_frame_of_reference_uid", writer->GetRobotFrameOfReferenceUID());
}

} // namespace

std::unique_ptr<RegistrationOutput>
MakeOpenIGTLinkOutput()
{
  return std::make_unique<OpenIGTLinkOutput>();
}

std::unique_ptr<RegistrationOutput>
MakeRegistrationObjectOutput()
{
  return std::make_unique<RegistrationObjectOutput>();
}

} // namespace cli
} // namespace cfr
