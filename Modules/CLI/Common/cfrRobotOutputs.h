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
/** The "Robot and archive" group: the registration beyond its files (docs/slicer.md). To the
 * robot's controller over OpenIGTLink (--igtlServer, --igtlDeviceName, --igtlProtocol plain|brp,
 * --igtlHeaderVersion, --igtlTimeout): the host resolved when the arguments are read (exit 2);
 * sent last, a converged registration only, once the files are written; ToolError
 * ExitRobotUnreachable or ExitRobotSendFailed (not taken, no reply, refused by the robot),
 * saying that the files were written. */
std::unique_ptr<RegistrationOutput>
MakeOpenIGTLinkOutput();

/** The DICOM spatial registration object in the input series' study (--outputRegistrationObject,
 * --robotFrameOfReferenceUID). It refers to the files the image was read from (itk::SliceFiles),
 * and opens no other file of the directory (the reader's header check has passed these; GDCM
 * asserts on some others). ToolError ExitUnreadableInput for the series' headers. */
std::unique_ptr<RegistrationOutput>
MakeRegistrationObjectOutput();

} // namespace cli
} // namespace cfr

#endif
