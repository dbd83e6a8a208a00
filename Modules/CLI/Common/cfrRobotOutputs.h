/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRobotOutputs_h
#define cfrRobotOutputs_h

#include "cfrCommandLine.h"

#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** \class RobotOutputs
 * \brief The registration beyond its files: to the robot's controller over OpenIGTLink, and
 * to the hospital's archive as a DICOM spatial registration object (docs/slicer.md).
 * \ingroup CurveFiducialRegistration
 */
struct RobotOutputs
{
  std::string igtlServer; ///< host:port; empty: nothing sent
  std::string igtlDeviceName = "image_from_robot";
  std::string registrationObject;       ///< .dcm path; empty: none written
  std::string robotFrameOfReferenceUID; ///< empty: generated
};

/** The "Robot and archive" group of CurveFiducialRegistration's table. */
void
AddRobotOutputParameters(ParameterTable & table);

/** The parameters read and checked before any long work (ToolError ExitBadArguments: a
 * server that is not host:port, a device name OpenIGTLink cannot carry, an invalid UID, a
 * registration object for an input that is not DICOM, or an unwritable path). */
RobotOutputs
RobotOutputsFromArguments(const Arguments & args, const std::string & input, const std::string & pointsFile);

/** Writes the registration object to `path` (a temporary name; the caller commits it) for the
 * DICOM `input` (a directory, with `seriesUID` when it holds several series, or one file),
 * image_from_robot as the tool writes it; returns the robot's Frame of Reference UID used.
 * `sliceFiles`, when given, are the files the image was read from (itk::SliceFiles): the object
 * references those instances, and no other file of the directory is opened (the reader's header
 * check has passed these; GDCM asserts on some others).
 * Throws ToolError (ExitUnreadableInput for the series' headers, ExitOutputFailed). */
std::string
WriteRegistrationObject(const RobotOutputs & outputs, const std::string & input, const std::string & seriesUID,
                        const RigidTransform & imageFromRobot, const std::string & path,
                        const std::vector<std::string> & sliceFiles = {});

/** Sends image_from_robot and the verdict `status` to the robot (a converged registration
 * only: the caller never gets here otherwise). ToolError ExitRobotUnreachable or
 * ExitRobotSendFailed, saying that the files were written. */
void
SendToRobot(const RobotOutputs & outputs, const RigidTransform & imageFromRobot, const std::string & status);

} // namespace cli
} // namespace cfr

#endif
