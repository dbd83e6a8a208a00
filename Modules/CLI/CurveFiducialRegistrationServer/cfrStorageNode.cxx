/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrStorageNode.h"

#include "dcmtk/dcmdata/dcdeftag.h"
#include "dcmtk/dcmdata/dcfilefo.h"
#include "dcmtk/dcmdata/dcuid.h"

#include <algorithm>
#include <stdexcept>

namespace cfr
{
namespace cli
{
namespace
{
// What the node accepts: uncompressed, and the compressions GDCM decodes when it reads the series.
OFList<OFString>
TransferSyntaxes()
{
  OFList<OFString> syntaxes;
  for (const char * uid : { UID_LittleEndianExplicitTransferSyntax,
                            UID_LittleEndianImplicitTransferSyntax,
                            UID_BigEndianExplicitTransferSyntax,
                            UID_JPEGProcess14SV1TransferSyntax,
                            UID_JPEGProcess1TransferSyntax,
                            UID_JPEG2000LosslessOnlyTransferSyntax,
                            UID_JPEG2000TransferSyntax,
                            UID_RLELosslessTransferSyntax,
                            UID_JPEGLSLosslessTransferSyntax })
  {
    syntaxes.push_back(uid);
  }
  return syntaxes;
}

// The number of instances the series declares: Number of Series Related Instances, or else
// Images in Acquisition; 0 when neither is there.
int
DeclaredInstances(DcmDataset & dataset)
{
  for (const DcmTagKey & tag : { DCM_NumberOfSeriesRelatedInstances, DCM_ImagesInAcquisition })
  {
    OFString text;
    if (dataset.findAndGetOFString(tag, text).good() && !text.empty())
    {
      try
      {
        const int n = std::stoi(text.c_str());
        if (n > 0)
        {
          return n;
        }
      }
      catch (const std::exception &)
      {} // a damaged count is no declaration: the quiet time ends the series
    }
  }
  return 0;
}
} // namespace

StorageNode::StorageNode(const ServerSettings & settings, SeriesTracker & tracker, ServerLog & log,
                         const std::atomic<bool> & stop)
  : m_Settings(settings)
  , m_Tracker(tracker)
  , m_Log(log)
  , m_Stop(stop)
{
  setAETitle(settings.aeTitle.c_str());
  setPort(static_cast<Uint16>(settings.port));
  setRespondWithCalledAETitle(OFFalse);
  setHostLookupEnabled(OFFalse);
  // A second's timeout on the listening socket lets the node notice a stop request.
  setConnectionBlockingMode(DUL_NOBLOCK);
  setConnectionTimeout(1);
  setDIMSEBlockingMode(DIMSE_NONBLOCKING);
  setDIMSETimeout(30); // a scanner silent for half a minute mid-association has gone
  setACSETimeout(30);
  const OFList<OFString> syntaxes = TransferSyntaxes();
  // The image storage classes beside the Verification DcmStorageSCP adds (an SCP profile holds
  // at most 128 abstract syntaxes: not every storage class).
  for (int i = 0; i < numberOfDcmImageSOPClassUIDs; ++i)
  {
    addPresentationContext(dcmImageSOPClassUIDs[i], syntaxes);
  }
}

OFBool
StorageNode::checkCalledAETitleAccepted(const OFString & calledAE)
{
  const bool accepted = calledAE == m_Settings.aeTitle.c_str();
  if (!accepted)
  {
    m_Refused = true;
    m_Log.Write("association from " + std::string(getPeerIP().c_str()) + " outcome=refused (called AE title \"" +
                calledAE.c_str() + "\", this node is \"" + m_Settings.aeTitle + "\")");
  }
  return accepted;
}

OFBool
StorageNode::checkCallingAETitleAccepted(const OFString & callingAE)
{
  const auto & known = m_Settings.callingAETitles;
  const bool   accepted = known.empty() || std::find(known.begin(), known.end(), callingAE.c_str()) != known.end();
  if (!accepted && !m_Refused)
  {
    m_Refused = true;
    m_Log.Write("association from " + std::string(callingAE.c_str()) + " (" + getPeerIP().c_str() +
                ") outcome=refused (calling AE title not among --callingAE)");
  }
  return accepted;
}


Uint16
StorageNode::checkAndProcessSTORERequest(const T_DIMSE_C_StoreRQ & request, DcmFileFormat & fileformat)
{
  DcmDataset * dataset = fileformat.getDataset();
  OFString     seriesUID;
  if (!dataset || dataset->findAndGetOFString(DCM_SeriesInstanceUID, seriesUID).bad() || seriesUID.empty())
  {
    ++m_Failed;
    m_FirstFailure =
      m_FirstFailure.empty() ? "an instance without Series Instance UID, answered 0xC000" : m_FirstFailure;
    return STATUS_STORE_Error_CannotUnderstand;
  }
  const std::string sopInstanceUID = request.AffectedSOPInstanceUID;
  const auto        write = [&](const std::string & path) {
    const OFCondition saved = fileformat.saveFile(path.c_str(), EXS_Unknown);
    if (saved.bad())
    {
      throw std::runtime_error("cannot write " + path + ": " + saved.text());
    }
  };
  try
  {
    m_Tracker.Store(seriesUID.c_str(), sopInstanceUID, DeclaredInstances(*dataset), getPeerAETitle().c_str(), write);
  }
  catch (const std::exception & e)
  {
    ++m_Failed;
    m_FirstFailure = m_FirstFailure.empty() ? std::string(e.what()) + ", answered 0xA700" : m_FirstFailure;
    return STATUS_STORE_Refused_OutOfResources;
  }
  ++m_Stored;
  m_SeriesSeen.insert(seriesUID.c_str());
  return STATUS_Success;
}

void
StorageNode::notifyReleaseRequest()
{
  m_Ending = "released";
  DcmStorageSCP::notifyReleaseRequest();
}

void
StorageNode::notifyAbortRequest()
{
  m_Ending = "aborted by the peer";
  DcmStorageSCP::notifyAbortRequest();
}

void
StorageNode::notifyDIMSEError(const OFCondition & condition)
{
  if (m_Ending == "ended")
  {
    m_Ending = std::string("broken (") + condition.text() + ")";
  }
  DcmStorageSCP::notifyDIMSEError(condition);
}

void
StorageNode::notifyAssociationTermination()
{
  DcmStorageSCP::notifyAssociationTermination();
  if (m_Refused)
  {
    m_Refused = false; // its line is written
    return;
  }
  std::string series;
  for (const std::string & uid : m_SeriesSeen)
  {
    series += (series.empty() ? "" : ",") + uid;
  }
  std::string line = "association from " + std::string(getPeerAETitle().c_str()) + " (" + getPeerIP().c_str() +
                     ") instances=" + std::to_string(m_Stored) + " series=" + (series.empty() ? "none" : series) +
                     " outcome=" + m_Ending;
  if (m_Failed > 0)
  {
    line += " failed=" + std::to_string(m_Failed) + " (first: " + m_FirstFailure + ")";
  }
  m_Log.Write(line + " folder=" + m_Settings.outputDirectory);
  m_Ending = "ended";
  m_FirstFailure.clear();
  m_Stored = m_Failed = 0;
  m_SeriesSeen.clear();
}

OFBool
StorageNode::stopAfterCurrentAssociation()
{
  return m_Stop.load();
}

OFBool
StorageNode::stopAfterConnectionTimeout()
{
  return m_Stop.load();
}

} // namespace cli
} // namespace cfr
