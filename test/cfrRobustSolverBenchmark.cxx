/*=========================================================================
 *  Benchmarks of the robust solver against the paper's algorithms on the same data.
 *  Single slices: noise-free random poses of the paper's frame (tilt <= 45 deg); volumes:
 *  60 parallel slices 1.2 mm apart with 0.1 mm centroid noise. The paper's algorithms get
 *  the labels (they need them) and their MidLengthHorn start; the robust solver gets none.
 *=========================================================================*/
#include "cfrRobustSolver.h"
#include "cfrTestUtilities.h"

#include <benchmark/benchmark.h>

namespace
{
using namespace cfr;

constexpr double Pi = 3.14159265358979323846;

struct Case
{
  std::vector<SliceObservation> unlabelled, labelled;
};

std::vector<Case>
MakeCases(int slicesPerCase, double sigma)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  std::mt19937_64       rng(42);
  std::vector<Case>     cases;
  for (int c = 0; c < 16; ++c)
  {
    const testing::SlicePose pose =
      testing::RandomFullCut(pattern, rng, 45 * Pi / 180, slicesPerCase > 1 ? 30 : 0, slicesPerCase > 1 ? 45 : 75);
    const std::vector<ImagePlane> planes =
      slicesPerCase > 1 ? testing::SliceStack(pose.plane, slicesPerCase, 1.2) : std::vector<ImagePlane>{ pose.plane };
    std::vector<std::vector<int>> truth;
    Case                          k;
    k.unlabelled = testing::Observe(pattern, pose.deviceFromImage, planes, sigma, rng, 0, 35, 3, &truth);
    k.labelled = k.unlabelled;
    for (std::size_t s = 0; s < truth.size(); ++s)
    {
      for (std::size_t p = 0; p < truth[s].size(); ++p)
      {
        k.labelled[s].points[p].label = truth[s][p];
      }
    }
    cases.push_back(std::move(k));
  }
  return cases;
}

const std::vector<Case> &
SingleSlices()
{
  static const std::vector<Case> cases = MakeCases(1, 0.0);
  return cases;
}

const std::vector<Case> &
Volumes()
{
  static const std::vector<Case> cases = MakeCases(60, 0.1);
  return cases;
}

void
Run(benchmark::State & state, const std::vector<Case> & cases, Algorithm algorithm, bool labelled)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  SolverOptions         options;
  options.algorithm = algorithm;
  options.start = StartingPoint::MidLengthHorn;
  std::size_t i = 0, converged = 0;
  for (auto _ : state)
  {
    const Case &     c = cases[i++ % cases.size()];
    const PoseResult r = SolvePose(pattern, labelled ? c.labelled : c.unlabelled, options);
    converged += r.status == PoseStatus::Converged;
    benchmark::DoNotOptimize(r.deviceFromImage.b);
  }
  state.counters["converged"] = benchmark::Counter(static_cast<double>(converged) / std::max<std::size_t>(1, i));
}

void
BM_Robust_SingleSlice_Unlabelled(benchmark::State & state)
{
  Run(state, SingleSlices(), Algorithm::Robust, false);
}
void
BM_PaperDistance_SingleSlice_Labelled(benchmark::State & state)
{
  Run(state, SingleSlices(), Algorithm::PaperDistance, true);
}
void
BM_PaperJoint_SingleSlice_Labelled(benchmark::State & state)
{
  Run(state, SingleSlices(), Algorithm::PaperJoint, true);
}
void
BM_Robust_60Slices_Unlabelled(benchmark::State & state)
{
  Run(state, Volumes(), Algorithm::Robust, false);
}
void
BM_PaperDistance_60Slices_Labelled(benchmark::State & state)
{
  Run(state, Volumes(), Algorithm::PaperDistance, true);
}
void
BM_PaperJoint_60Slices_Labelled(benchmark::State & state)
{
  Run(state, Volumes(), Algorithm::PaperJoint, true);
}

// Solve time against the number of slices and blobs per slice (the goal: linear in slices,
// at most quadratic in blobs per slice): a stack of parallel slices 1 mm apart, tilted up to 30°,
// centred on the middle of the 75 mm frame (beyond 75 slices, those past its ends hold strays only), 0.1 mm
// noise, stray blobs added until each slice holds `blobs` (uniform within 60 mm of the axis,
// 3 mm apart). Counters: the hypotheses the search tried, 1 if the pose is right.
void
BM_Robust_SlicesBlobs(benchmark::State & state)
{
  const int                           n = static_cast<int>(state.range(0)), blobs = static_cast<int>(state.range(1));
  const FiducialPattern               pattern = FiducialPattern::Paper();
  std::mt19937_64                     rng(1000 + 7 * n + blobs);
  testing::SlicePose                  pose;
  const std::vector<SliceObservation> slices = testing::CrowdedStack(pattern, n, blobs, rng, pose);
  PoseResult                          r;
  for (auto _ : state)
  {
    r = SolvePose(pattern, slices);
    benchmark::DoNotOptimize(r.rmsResidual);
  }
  const auto [e1, e2] = testing::PoseErrors(pose.deviceFromImage, r.deviceFromImage);
  state.counters["hypotheses"] = static_cast<double>(r.search.hypotheses);
  state.counters["right"] = r.status == PoseStatus::Converged && e1 < 1e-2 && e2 < 0.5;
}

BENCHMARK(BM_Robust_SlicesBlobs)
  ->ArgsProduct({ { 10, 25, 50, 100, 200, 400 }, { 5, 16, 32, 64 } })
  ->Unit(benchmark::kMillisecond)
  ->Iterations(1);
BENCHMARK(BM_PaperJoint_SingleSlice_Labelled)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PaperDistance_SingleSlice_Labelled)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Robust_SingleSlice_Unlabelled)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PaperJoint_60Slices_Labelled)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PaperDistance_60Slices_Labelled)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Robust_60Slices_Unlabelled)->Unit(benchmark::kMicrosecond);
} // namespace
