/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrPacsOutput.h"

#include "cfrRegistrationTool.h"

#include "dcmtk/config/osconfig.h"
#include "dcmtk/dcmdata/dcuid.h"
#include "dcmtk/dcmnet/scu.h"

#include <sstream>

namespace cfr
{
namespace cli
{
namespace
{
/** \class PacsOutput
 * \brief The registration object to a PACS by C-STORE.
 * \ingroup CurveFiducialRegistration */
class PacsOutput : public RegistrationOutput
{
public:
  explicit PacsOutput(const std::string & callingAETitle)
    : m_CallingAE(callingAETitle)
  {
    m_Role.group = "Archive";
    m_Role.groupDescription = "Send the DICOM registration object to a PACS.";
    m_Role.noun = "the registration object to the PACS";
    m_Role.stage = Stage::AfterTheCommit;
  }
  void
  AddParameters(ParameterTable & t) const override
  {
    t.Add({ "pacs",
            "pacs",
            0,
            ParameterType::String,
            "",
            "PACS",
            "AE@host:port of a PACS: the DICOM registration object is sent to it by C-STORE once written (a converged "
            "registration only); 5 s connection timeout." });
  }
  void
  Read(const Arguments & args, const RunInputs &) override;
  bool
  IsRequested() const override
  {
    return !m_PeerAE.empty();
  }
  void
  Write(Outcome &, OutputFiles &) const override;

private:
  std::string m_CallingAE, m_PeerAE, m_Host, m_Object;
  int         m_Port = 0;
};

void
PacsOutput::Read(const Arguments & args, const RunInputs &)
{
  const std::string text = args.GetString("pacs");
  if (text.empty())
  {
    return;
  }
  const auto at = text.find('@');
  const auto colon = text.rfind(':');
  int        port = 0;
  try
  {
    port = colon == std::string::npos ? 0 : std::stoi(text.substr(colon + 1));
  }
  catch (const std::exception &)
  {}
  if (at == std::string::npos || at == 0 || at > 16 || colon == std::string::npos || colon < at + 2 || port < 1 ||
      port > 65535)
  {
    throw ToolError(ExitBadArguments, "--pacs \"" + text + "\": give AE@host:port, e.g. PACS@192.168.0.20:104");
  }
  m_Object = args.GetString("outputRegistrationObject");
  if (m_Object.empty())
  {
    throw ToolError(ExitBadArguments, "--pacs sends the registration object: give --outputRegistrationObject too");
  }
  m_PeerAE = text.substr(0, at);
  m_Host = text.substr(at + 1, colon - at - 1);
  m_Port = port;
}

void
PacsOutput::Write(Outcome &, OutputFiles &) const
{
  const std::string where = "--pacs " + m_PeerAE + "@" + m_Host + ":" + std::to_string(m_Port);
  const auto        failed = [&](const std::string & why) {
    return ToolError(ExitOutputFailed, where + ": " + why + "; the files are written, " + m_Object + " among them");
  };
  DcmSCU scu;
  scu.setAETitle(m_CallingAE.c_str());
  scu.setPeerAETitle(m_PeerAE.c_str());
  scu.setPeerHostName(m_Host.c_str());
  scu.setPeerPort(static_cast<Uint16>(m_Port));
  scu.setConnectionTimeout(5);
  scu.setACSETimeout(5);
  scu.setDIMSEBlockingMode(DIMSE_NONBLOCKING);
  scu.setDIMSETimeout(10);
  OFList<OFString> syntaxes;
  syntaxes.push_back(UID_LittleEndianExplicitTransferSyntax);
  syntaxes.push_back(UID_LittleEndianImplicitTransferSyntax);
  scu.addPresentationContext(UID_SpatialRegistrationStorage, syntaxes);
  OFCondition status = scu.initNetwork();
  if (status.good())
  {
    status = scu.negotiateAssociation();
  }
  if (status.bad())
  {
    throw failed(std::string("cannot associate (") + status.text() + ")");
  }
  const T_ASC_PresentationContextID context = scu.findAnyPresentationContextID(UID_SpatialRegistrationStorage, "");
  Uint16                            answer = 0;
  status =
    context == 0 ? OFCondition(EC_IllegalCall) : scu.sendSTORERequest(context, m_Object.c_str(), nullptr, answer);
  scu.releaseAssociation();
  if (context == 0)
  {
    throw failed("the PACS does not accept Spatial Registration Storage");
  }
  if (status.bad() || answer != STATUS_Success)
  {
    std::ostringstream why;
    why << "the C-STORE failed (" << status.text() << ", status 0x" << std::hex << answer << ")";
    throw failed(why.str());
  }
}
} // namespace

std::unique_ptr<RegistrationOutput>
MakePacsOutput(const std::string & callingAETitle)
{
  return std::make_unique<PacsOutput>(callingAETitle);
}

RegistrationOutputs
NodeRegistrationOutputs(const std::string & callingAETitle)
{
  RegistrationOutputs outputs = StandardRegistrationOutputs();
  outputs.Add(MakePacsOutput(callingAETitle));
  return outputs;
}

} // namespace cli
} // namespace cfr
