/*=========================================================================
 *  CurveFiducialRegistration — numerical core.
 *  Licensed under the Apache License, Version 2.0.
 *=========================================================================*/
#ifndef cfrTracks_h
#define cfrTracks_h

#include "cfrGeometry.h"

namespace cfr
{
/** \class PointRef
 * \brief One observed point of a slice set: its slice and its index in that slice's points.
 * \ingroup CurveFiducialRegistration
 */
struct PointRef
{
  int slice = 0;
  int point = 0;
};

/** \class Track
 * \brief The path of one object through a stack of parallel slices: points of neighbouring
 * slices that continue each other smoothly (a fiducial's line or helix arc, with breaks where a
 * slice misses it). Blobs that join no track are unlikely fiducials.
 * \ingroup CurveFiducialRegistration
 */
struct Track
{
  std::vector<PointRef> points;          ///< by height along the stack's normal, at least 3
  double                roughness = 0.0; ///< rms of the second differences of the in-plane positions (mm)
};

/** \class TrackOptions
 * \brief How far a track may bend and step between slices.
 * \ingroup CurveFiducialRegistration
 */
struct TrackOptions
{
  double tolerance = 1.5; ///< mm: how far a point may miss the straight continuation of the two before it
  double maxSlope = 6.0;  ///< in-plane step per unit of height: 6 follows a fiducial up to 80° from the normal
  int    maxGap = 1;      ///< slices a track may skip (a missed detection)
};

/** The tracks of a slice set: every chain of ≥ 3 points in successive slices (skipping at most
 * `maxGap` slices that hold points) in which each point lies within `tolerance` of the straight
 * continuation of the two before it. Triplets are linked best first, each point joining at most
 * one track. Empty unless the slices with points are parallel (normals within 1e-3 rad): a set
 * of oblique single slices has no neighbours. Cost: linear in the slices, quadratic in the
 * points of a slice (a grid lookup finds each continuation). */
std::vector<Track>
LinkTracks(const std::vector<SliceObservation> & slices, const TrackOptions & options = {});

/** Per slice and point: the index of the track holding it, or -1. */
std::vector<std::vector<int>>
TrackMembership(const std::vector<SliceObservation> & slices, const std::vector<Track> & tracks);

} // namespace cfr

#endif
