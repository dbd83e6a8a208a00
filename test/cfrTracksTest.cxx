/*=========================================================================
 *  Tracks: candidates linked across neighbouring slices.
 *=========================================================================*/
#include "cfrTracks.h"
#include "cfrTestUtilities.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

namespace cfr
{
namespace
{
constexpr double Pi = 3.14159265358979323846;

TEST(Tracks, LinkEachFiducialThroughAStackAndLeaveStraysOut)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::mt19937_64       rng(41);
  for (int trial = 0; trial < 5; ++trial)
  {
    const testing::SlicePose            pose = testing::RandomFullCut(pattern, rng, 30 * Pi / 180, 30, 45);
    std::vector<std::vector<int>>       truth;
    const std::vector<SliceObservation> slices = testing::Observe(
      pattern, pose.deviceFromImage, testing::SliceStack(pose.plane, 30, 2.0), 0.1, rng, 2, 35, 3, &truth);
    TrackOptions options;
    options.tolerance = 1.5 + 3 * std::sqrt(6.0) * 0.1;
    const std::vector<Track> tracks = LinkTracks(slices, options);
    // Every fiducial's points join one long track, and a track holds one fiducial only.
    std::map<int, int> longest; // fiducial -> the longest track's length
    int                straysTracked = 0, strays = 0;
    for (const Track & t : tracks)
    {
      ASSERT_GE(t.points.size(), 3u);
      std::set<int> fiducials;
      for (const PointRef & p : t.points)
      {
        fiducials.insert(truth[p.slice][p.point]);
      }
      if (fiducials.size() == 1 && *fiducials.begin() >= 0)
      {
        longest[*fiducials.begin()] = std::max(longest[*fiducials.begin()], static_cast<int>(t.points.size()));
      }
    }
    const std::vector<std::vector<int>> member = TrackMembership(slices, tracks);
    for (std::size_t k = 0; k < slices.size(); ++k)
    {
      for (std::size_t p = 0; p < slices[k].points.size(); ++p)
      {
        strays += truth[k][p] < 0;
        straysTracked += truth[k][p] < 0 && member[k][p] >= 0;
      }
    }
    ASSERT_EQ(longest.size(), pattern.size()) << "trial " << trial;
    for (const auto & [fiducial, length] : longest)
    {
      EXPECT_GE(length, 20) << "trial " << trial << ", fiducial " << fiducial;
    }
    EXPECT_LE(straysTracked, strays / 10) << "trial " << trial << ": strays join no smooth track";
  }
}

TEST(Tracks, ObliqueSlicesHaveNoNeighbours)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  RigidTransform        pose;
  pose.b = Vector3(0, 0, 40);
  std::vector<SliceObservation> slices;
  for (int k = 0; k < 4; ++k)
  {
    slices.push_back(SimulateSlice(
      pattern, pose, ImagePlane::FromNormal(Vector3(0, 0, 2.0 * k), Vector3(0.1 * k, 0, 1).normalized()), false));
  }
  EXPECT_TRUE(LinkTracks(slices).empty());
}

TEST(Tracks, AMissedDetectionIsBridged)
{
  // A straight rod through 9 slices, its blob missing in the middle one: one track of 8.
  std::vector<SliceObservation> slices(9);
  for (int k = 0; k < 9; ++k)
  {
    slices[k].plane.origin = Vector3(0, 0, 1.5 * k);
    if (k != 4)
    {
      ObservedPoint p;
      p.position = Vector3(2 + 0.8 * k, -1 + 0.3 * k, 1.5 * k);
      slices[k].points.push_back(p);
    }
  }
  const std::vector<Track> tracks = LinkTracks(slices);
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracks[0].points.size(), 8u);
  EXPECT_LT(tracks[0].roughness, 1e-9);
}

} // namespace
} // namespace cfr
