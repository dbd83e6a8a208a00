/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRobotOutputs.h"

#include "itkCurveFiducialTransformFile.h"
#include "itkDicomSeriesReference.h"
#include "itkOpenIGTLinkTransformSender.h"
#include "itkSpatialRegistrationObjectWriter.h"

#include <fstream>
#include <sys/stat.h>

namespace cfr
{
namespace cli
{
namespace
{
// A directory (a series) or a file with DICOM's "DICM" after its 128-byte preamble.
bool
IsDicomInput(const std::string & path, bool & isDirectory)
{
  struct stat st;
  isDirectory = stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
  std::ifstream in(path, std::ios::binary);
  char          magic[132] = {};
  return isDirectory || (in.read(magic, sizeof magic) && std::string(magic + 128, 4) == "DICM");
}
} // namespace

void
AddRobotOutputParameters(ParameterTable & t)
{
  t.AddGroup("Robot and archive", "Send the registration to the robot's controller; keep it as a DICOM object.");
  t.Add({ "igtlServer",
          "igtlServer",
          0,
          ParameterType::String,
          "",
          "Robot's OpenIGTLink server",
          "host:port of the robot's controller (e.g. 192.168.0.10:18944). A converged registration is sent to it as an "
          "OpenIGTLink TRANSFORM message (image_from_robot, the image side in RAS as 3D Slicer's OpenIGTLinkIF uses), "
          "then a STATUS message; nothing is sent otherwise. 5 s connection timeout, one retry." });
  Parameter p = { "igtlDeviceName",
                  "igtlDeviceName",
                  0,
                  ParameterType::String,
                  "",
                  "OpenIGTLink device name",
                  "The messages' device name (at most 20 characters)." };
  p.defaultValue = "image_from_robot";
  t.Add(p);
  p = { "outputRegistrationObject",
        "outputRegistrationObject",
        0,
        ParameterType::File,
        "output",
        "DICOM registration object",
        "A DICOM Spatial Registration object (.dcm) in the input series' study: it references the series and holds "
        "robot_from_image, from the series' frame of reference to the robot's. Needs a DICOM input." };
  p.fileExtensions = ".dcm";
  t.Add(p);
  t.Add({ "robotFrameOfReferenceUID",
          "robotFrameOfReferenceUID",
          0,
          ParameterType::String,
          "",
          "Robot Frame of Reference UID",
          "The robot's Frame of Reference UID in the registration object; without it a new one is generated (and "
          "reported)." });
}

RobotOutputs
RobotOutputsFromArguments(const Arguments & args, const std::string & input, const std::string & pointsFile)
{
  RobotOutputs r;
  r.igtlServer = args.GetString("igtlServer");
  r.igtlDeviceName = args.GetString("igtlDeviceName");
  r.registrationObject = args.GetString("outputRegistrationObject");
  r.robotFrameOfReferenceUID = args.GetString("robotFrameOfReferenceUID");
  if (!r.igtlServer.empty())
  {
    try
    {
      itk::OpenIGTLinkTransformSender::New()->SetServer(r.igtlServer);
    }
    catch (const itk::ExceptionObject & e)
    {
      throw ToolError(ExitBadArguments, std::string("--igtlServer ") + e.GetDescription());
    }
  }
  if (!itk::OpenIGTLinkTransformSender::IsValidName(r.igtlDeviceName))
  {
    throw ToolError(ExitBadArguments,
                    "--igtlDeviceName \"" + r.igtlDeviceName +
                      "\": OpenIGTLink carries 1 to 20 printable ASCII characters");
  }
  if (!r.robotFrameOfReferenceUID.empty())
  {
    if (r.registrationObject.empty())
    {
      throw ToolError(ExitBadArguments,
                      "--robotFrameOfReferenceUID goes into the registration object: give --outputRegistrationObject");
    }
    if (!itk::SpatialRegistrationObjectWriter::IsValidUID(r.robotFrameOfReferenceUID))
    {
      throw ToolError(ExitBadArguments,
                      "--robotFrameOfReferenceUID \"" + r.robotFrameOfReferenceUID +
                        "\" is not a DICOM UID (digits and dots, at most 64 characters)");
    }
  }
  bool isDirectory = false;
  if (!r.registrationObject.empty() && (!pointsFile.empty() || (!input.empty() && !IsDicomInput(input, isDirectory))))
  {
    throw ToolError(ExitBadArguments,
                    "--outputRegistrationObject refers to the registered DICOM series: give a DICOM "
                    "directory or file as --input (not a volume file or a points file)");
  }
  return r;
}

std::string
WriteRegistrationObject(const RobotOutputs & outputs, const std::string & input, const std::string & seriesUID,
                        const RigidTransform & imageFromRobot, const std::string & path,
                        const std::vector<std::string> & sliceFiles)
{
  itk::DicomSeriesReference series;
  bool                      isDirectory = false;
  IsDicomInput(input, isDirectory);
  try
  {
    series = !sliceFiles.empty() ? itk::ReadDicomSeriesReference(sliceFiles)
             : isDirectory       ? itk::ReadDicomSeriesReference(input, seriesUID)
                                 : itk::ReadDicomSeriesReference(std::vector<std::string>{ input });
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ToolError(ExitUnreadableInput,
                    "--outputRegistrationObject: the series' headers: " + std::string(e.GetDescription()));
  }
  auto writer = itk::SpatialRegistrationObjectWriter::New();
  writer->SetFileName(path);
  writer->SetTransform(itk::MakeRigidTransform(imageFromRobot));
  writer->SetSeries(series);
  writer->SetRobotFrameOfReferenceUID(outputs.robotFrameOfReferenceUID);
  writer->SetSoftwareVersions(CFR_VERSION);
  try
  {
    writer->Write();
  }
  catch (const itk::ExceptionObject & e)
  {
    throw ToolError(ExitOutputFailed,
                    "--outputRegistrationObject " + outputs.registrationObject + ": " + e.GetDescription());
  }
  return writer->GetRobotFrameOfReferenceUID();
}

void
SendToRobot(const RobotOutputs & outputs, const RigidTransform & imageFromRobot, const std::string & status)
{
  auto sender = itk::OpenIGTLinkTransformSender::New();
  sender->SetServer(outputs.igtlServer);
  sender->SetDeviceName(outputs.igtlDeviceName);
  sender->SetTransform(itk::MakeRigidTransform(imageFromRobot));
  sender->SetStatus(true, "Converged", status);
  try
  {
    sender->Send();
  }
  catch (const itk::OpenIGTLinkConnectionError & e)
  {
    throw ToolError(ExitRobotUnreachable,
                    "--igtlServer: " + std::string(e.GetDescription()) +
                      " (the outputs asked for are written; nothing was sent to the robot)");
  }
  catch (const itk::OpenIGTLinkSendError & e)
  {
    throw ToolError(ExitRobotSendFailed,
                    "--igtlServer: " + std::string(e.GetDescription()) +
                      " (the outputs asked for are written; the robot may have received part of it: "
                      "do not use it before it is sent again whole)");
  }
}

} // namespace cli
} // namespace cfr
