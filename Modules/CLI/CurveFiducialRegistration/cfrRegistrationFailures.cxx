/*=========================================================================
 *  CurveFiducialRegistration — command-line tool support.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#include "cfrRegistrationFailures.h"

#include "itkDicomSeriesChoiceNeeded.h"

#include <algorithm>
#include <sstream>

namespace cfr
{
namespace cli
{
namespace
{
std::string
Seconds(double seconds)
{
  std::ostringstream out;
  out << seconds << " s";
  return out.str();
}

// What to do when the search ended unfinished: more time only when the time limit ended it.
std::string
BudgetAdvice(double timeLimit, const SearchSummary & search)
{
  const std::string roi = "restrict --roi to the frame, and check that the frame is in the slices given";
  if (timeLimit > 0 && search.end == SearchEnd::TimeLimit)
  {
    return "; allow more time with --timeLimit (now " + Seconds(timeLimit) + "), or " + roi;
  }
  return "; " + roi;
}

std::string
RegionHint(const RegistrationAsked & asked)
{
  return "; check that the frame is in the image, the pattern (" + PatternAsGiven(asked) + ", tube " +
         std::to_string(asked.pattern.GetTubeDiameter()) + " mm) and the region (--roi)";
}
} // namespace

std::string
PatternAsGiven(const RegistrationAsked & asked)
{
  const std::vector<std::string> builtIn = FiducialPattern::BuiltInNames();
  const std::string &            source = asked.patternSource.empty() ? asked.pattern.GetName() : asked.patternSource;
  if (std::find(builtIn.begin(), builtIn.end(), source) != builtIn.end())
  {
    return "--pattern " + source;
  }
  return "--pattern " + source + " (pattern \"" + asked.pattern.GetName() + "\")";
}

ToolError
RegistrationFailure(const RegistrationAsked & asked, const itk::FiducialCandidateSet * candidates,
                    const PoseResult & result)
{
  const std::string & input = asked.input;
  const std::size_t   found = candidates->GetNumberOfCandidates();
  if (found == 0)
  {
    return ToolError(ExitNoFiducials,
                     input + ": no fiducial cross-sections found" +
                       std::string(asked.hasRegion ? " inside the region of interest" : "") + RegionHint(asked));
  }
  const std::string counts =
    " (" + std::to_string(found) + " candidates in " + std::to_string(candidates->GetSlices().size()) + " slices)";
  if (asked.fromImage && found < FewestFrameCandidates)
  {
    return ToolError(ExitNoFiducials,
                     input + ": no frame found: only " + std::to_string(found) + " candidate cross-section(s) in " +
                       std::to_string(candidates->GetSlices().size()) +
                       " slices, where a slab through the frame "
                       "shows its crossings in every slice (at least " +
                       std::to_string(FewestFrameCandidates) + " are needed to tell a pose from chance)" +
                       RegionHint(asked));
  }
  switch (result.status)
  {
    case PoseStatus::NoFrame:
      return ToolError(ExitNoFiducials,
                       input + ": " + result.message + counts +
                         "; check that the frame is in the slices given (and inside --roi) and that " +
                         PatternAsGiven(asked) + " is the frame imaged");
    case PoseStatus::PatternMismatch:
      return ToolError(ExitRegistrationFailed,
                       input + ": " + result.message + counts + " Check " + PatternAsGiven(asked) +
                         ", and --noise if given");
    case PoseStatus::BudgetSpent:
      return ToolError(ExitSearchSpent,
                       input + ": " + result.message + counts + BudgetAdvice(asked.timeLimit, result.search));
    default:
      return ToolError(ExitRegistrationFailed,
                       input + ": the registration " + ToString(result.status) + ": " + result.message + counts +
                         "; check " + PatternAsGiven(asked) + ", --roi and that the whole frame is imaged");
  }
}

ToolError
InputFailure(const std::string & input, const itk::ExceptionObject & e)
{
  const bool choose = dynamic_cast<const itk::DicomSeriesChoiceNeeded *>(&e) != nullptr;
  return ToolError(ExitUnreadableInput,
                   "--input " + input + ": " + e.GetDescription() + (choose ? "(give it with --seriesUID)" : ""));
}

void
RefuseDoubtfulPose(const RegistrationAsked & asked, const std::vector<SliceObservation> & slices,
                   const PoseResult & result)
{
  const std::string & input = asked.input;
  if (result.status == PoseStatus::Ambiguous)
  {
    throw ToolError(
      ExitRegistrationAmbiguous,
      input + ": the registration is ambiguous: " + result.message + " (" +
        std::to_string(result.alternatives.size() + 1) +
        " poses fit about equally well; the report lists them, no transform is written); if the frame (" +
        PatternAsGiven(asked) +
        ") is symmetric, say which way its +z axis faces with --frameAxis (e.g. superior), and for more turns than "
        "a half (brw) which way a fiducial faces with --frameFacing (e.g. localizer3-diagonal=anterior); else "
        "image more of the frame or restrict --roi");
  }
  if (!result.Succeeded())
  {
    std::size_t found = 0;
    for (const SliceObservation & s : slices)
    {
      found += s.points.size();
    }
    throw ToolError(ExitRegistrationFailed,
                    input + ": the registration " + ToString(result.status) + ": " + result.message + " (" +
                      std::to_string(found) + " candidates in " + std::to_string(slices.size()) + " slices); check " +
                      PatternAsGiven(asked) + ", --roi and that the whole frame is imaged");
  }
}

} // namespace cli
} // namespace cfr
