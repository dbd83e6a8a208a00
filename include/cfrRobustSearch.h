/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrRobustSearch_h
#define cfrRobustSearch_h

#include "cfrRobustExplanation.h"

namespace cfr
{
namespace robust
{
/** \class SearchData
 * \brief What every step of a robust solve reads: the data, the options, the gate and the
 * tracks through the slices, fixed once prepared (PrepareSearch).
 * \ingroup CurveFiducialRegistration
 */
struct SearchData
{
  const FiducialPattern &               pattern;
  const std::vector<SliceObservation> & slices;
  const SolverOptions &                 options;
  double                                gate = 0.0; ///< SolverOptions::outlierDistance, or max(tube, 6σ)
  std::vector<Track>                    tracks;
  std::vector<std::vector<int>>         member; ///< per slice and point: its track, or -1
};

/** \class SearchCounts
 * \brief What the hypothesis search ran: its seed slices and whether it searched across slices.
 * \ingroup CurveFiducialRegistration
 */
struct SearchCounts
{
  int  seeds = 0;
  int  cleanSeeds = 0; ///< seeds whose every point joins a track
  bool across = false; ///< triangles across slices were searched
};

/** The gate and the tracks (LinkTracks, with a tolerance for a helix's bend and the noise). */
SearchData
PrepareSearch(const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
              const SolverOptions & options);

/** Step 1a: up to three seed slices, each searched on its own (SearchSlice), their strongest
 * hypotheses explained over all slices and added to `explanations`. With several slices a
 * seed's search may be quick, the other slices judge its hypotheses; once two seeds have run,
 * an explanation that covers every slice ends the search. */
void
ExplainFromSlices(const SearchData & s, SearchBudget & budget, SearchCounts & counts,
                  std::vector<Explanation> & explanations);

/** Step 1b, for sparse data (no seed slice, or none explained the set): triangles whose corners
 * lie in different slices (SearchAcrossSlices), from the tracks' ends and middles, then the
 * points that join no track; the strongest hypotheses added to `explanations`. */
void
ExplainAcrossSlices(const SearchData & s, SearchBudget & budget, SearchCounts & counts,
                    std::vector<Explanation> & explanations);

/** Two seeds led to the same pose, and it finds (nearly) every crossing it predicts where a
 * blob must show. Short of that, another slice or a sparse set's points across slices may tell
 * a better story. */
bool
Confirmed(const SearchData & s, const Explanation & e);

/** Slices with points. */
int
StackedSlices(const std::vector<SliceObservation> & slices);

} // namespace robust
} // namespace cfr

#endif
