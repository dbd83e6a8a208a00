/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRegistrationFailures_h
#define cfrRegistrationFailures_h

#include "cfrCommandLine.h"
#include "cfrFiducialPattern.h"
#include "cfrPoseSolver.h"
#include "itkFiducialCandidateSet.h"
#include "itkMacro.h"

#include <string>
#include <vector>

namespace cfr
{
namespace cli
{
/** \class RegistrationAsked
 * \brief What the registration tool's failure messages name: the input, the pattern (and the
 * file it came from), and
 * whether a region of interest and a time limit were given.
 * \ingroup CurveFiducialRegistration */
struct RegistrationAsked
{
  std::string     input;
  FiducialPattern pattern;
  std::string     patternSource; ///< as given: a built-in name or the pattern file
  bool            hasRegion = false;
  double          timeLimit = 0;     ///< seconds; 0: none
  bool            fromImage = false; ///< the candidates were detected in an image (not a points file)
};

/** An image whose slices hold fewer candidates than this shows no frame: a slab that cuts the
 * frame shows its crossings in every slice, and no placement of a pattern is told from chance
 * with fewer points (RegistrationFailure). */
constexpr std::size_t FewestFrameCandidates = 4;

/** A registration that ended without a pose (CurveFiducialRegistrationException), as its exit
 * code and advice: no fiducials or no frame (4: the solver found none, or an image holds fewer
 * than FewestFrameCandidates), the pattern does not fit (5), the search spent (8). */
ToolError
RegistrationFailure(const RegistrationAsked & asked, const itk::FiducialCandidateSet * candidates,
                    const PoseResult & result);

/** An input that cannot be read or is refused (3); a DICOM directory of several series
 * (itk::DicomSeriesChoiceNeeded) gets the option that chooses one. */
ToolError
InputFailure(const std::string & input, const itk::ExceptionObject & e);

/** A pose the filter output but the tool will not write: ambiguous (6; the report and the QC
 * picture, which show every pose, are written first by the caller) or not converged (5). */
void
RefuseDoubtfulPose(const RegistrationAsked & asked, const std::vector<SliceObservation> & slices,
                   const PoseResult & result);

/** The pattern as the user gave it: "--pattern paper", or "--pattern frame.json (pattern "name")". */
std::string
PatternAsGiven(const RegistrationAsked & asked);

} // namespace cli
} // namespace cfr

#endif
