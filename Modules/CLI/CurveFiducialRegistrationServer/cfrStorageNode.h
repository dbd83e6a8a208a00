/*=========================================================================
 *  CurveFiducialRegistration — the DICOM registration node.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrStorageNode_h
#define cfrStorageNode_h

#include "cfrSeriesTracker.h"

#include "dcmtk/config/osconfig.h"
#include "dcmtk/dcmnet/dstorscp.h"

#include <atomic>
#include <set>
#include <string>

namespace cfr
{
namespace cli
{
/** \class StorageNode
 * \brief The node's Storage SCP (DCMTK's DcmStorageSCP): refuses calling AE titles it does not
 * know, hands each instance to the SeriesTracker (a failed write answered with a failed C-STORE
 * status, 0xA700), logs each association, and stops listening once `stop` is set.
 * \ingroup CurveFiducialRegistration */
class StorageNode : public DcmStorageSCP
{
public:
  StorageNode(const ServerSettings & settings, SeriesTracker & tracker, ServerLog & log,
              const std::atomic<bool> & stop);

protected:
  OFBool
  checkCalledAETitleAccepted(const OFString & calledAE) override;
  OFBool
  checkCallingAETitleAccepted(const OFString & callingAE) override;
  Uint16
  checkAndProcessSTORERequest(const T_DIMSE_C_StoreRQ & request, DcmFileFormat & fileformat) override;
  void
  notifyReleaseRequest() override;
  void
  notifyAbortRequest() override;
  void
  notifyDIMSEError(const OFCondition & condition) override;
  void
  notifyAssociationTermination() override;
  OFBool
  stopAfterCurrentAssociation() override;
  OFBool
  stopAfterConnectionTimeout() override;

private:
  const ServerSettings &    m_Settings;
  SeriesTracker &           m_Tracker;
  ServerLog &               m_Log;
  const std::atomic<bool> & m_Stop;
  // The current association, for its log line.
  std::string           m_Ending = "ended", m_FirstFailure;
  bool                  m_Refused = false;
  int                   m_Stored = 0, m_Failed = 0;
  std::set<std::string> m_SeriesSeen;
};

} // namespace cli
} // namespace cfr

#endif
