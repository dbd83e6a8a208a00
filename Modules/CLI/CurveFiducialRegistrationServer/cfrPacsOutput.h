/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrPacsOutput_h
#define cfrPacsOutput_h

#include "cfrRegistrationOutput.h"

#include <memory>
#include <string>

namespace cfr
{
namespace cli
{
/** The DICOM registration object sent to a PACS by C-STORE (--pacs AE@host:port), as an SCU
 * calling itself `callingAETitle`: after the files are committed, a converged registration only.
 * Needs --outputRegistrationObject (exit 2 without it); a PACS that cannot be reached or refuses
 * the object is ToolError ExitOutputFailed, saying that the files were written. */
std::unique_ptr<RegistrationOutput>
MakePacsOutput(const std::string & callingAETitle);

/** The registration tool's outputs and the PACS: what the node hands every series' registration. */
RegistrationOutputs
NodeRegistrationOutputs(const std::string & callingAETitle);

} // namespace cli
} // namespace cfr

#endif
