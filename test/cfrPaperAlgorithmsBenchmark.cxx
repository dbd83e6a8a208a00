/*=========================================================================
 *  The seed paper's algorithms on the paper's cases (section 4), against Horn's closed form.
 *=========================================================================*/
#include "cfrAbsoluteOrientation.h"
#include "cfrPaperAlgorithms.h"
#include "cfrTestUtilities.h"

#include <benchmark/benchmark.h>

namespace
{
using namespace cfr;

RigidTransform
PaperCase(int k)
{
  return PaperSection4Cases()[k].deviceFromImage;
}

void
BM_Baseline_Horn5Points(benchmark::State & state)
{
  const FiducialPattern  pattern = FiducialPattern::Paper();
  const RigidTransform   truth = PaperCase(3);
  const SliceObservation slice = testing::SimulateSlice(pattern, truth, ImagePlane());
  std::vector<Vector3>   from, to;
  for (const ObservedPoint & p : slice.points)
  {
    from.push_back(p.position);
    to.push_back(truth(p.position));
  }
  for (auto _ : state)
  {
    benchmark::DoNotOptimize(AbsoluteOrientation(from, to));
  }
}
BENCHMARK(BM_Baseline_Horn5Points);

/** SolvePose once per iteration of the benchmark; its iteration count as a counter. */
void
SolveRepeatedly(benchmark::State & state, const FiducialPattern & pattern, const std::vector<SliceObservation> & slices,
                const SolverOptions & options)
{
  int iterations = 0;
  for (auto _ : state)
  {
    const PoseResult r = SolvePose(pattern, slices, options);
    iterations = r.iterations;
    if (r.status != PoseStatus::Converged)
    {
      state.SkipWithError("did not converge");
      break;
    }
  }
  state.counters["iterations"] = iterations;
}

void
BM_Paper(benchmark::State & state, Algorithm algorithm, StartingPoint start)
{
  const FiducialPattern               pattern = FiducialPattern::Paper();
  const std::vector<SliceObservation> slices{ testing::SimulateSlice(
    pattern, PaperCase(static_cast<int>(state.range(0))), ImagePlane()) };
  SolverOptions                       options;
  options.algorithm = algorithm;
  options.start = start;
  SolveRepeatedly(state, pattern, slices, options);
}
BENCHMARK_CAPTURE(BM_Paper, Algorithm1_MidLength, Algorithm::PaperDistance, StartingPoint::MidLength)->DenseRange(0, 9);
BENCHMARK_CAPTURE(BM_Paper, Algorithm2_MidLengthHorn, Algorithm::PaperJoint, StartingPoint::MidLengthHorn)
  ->DenseRange(0, 9);

// Algorithm 2 against the number of slices (1 mm apart, every fiducial crossed): its cost
// per iteration should grow linearly with the points, as the normal equations are per block.
void
BM_PaperJointSlices(benchmark::State & state)
{
  const FiducialPattern pattern = FiducialPattern::Paper();
  RigidTransform        truth;
  truth.R = RotationFromVector(Vector3(0.1, -0.2, 2.0));
  truth.b = Vector3(1, 2, 10);
  std::vector<SliceObservation> slices;
  for (int k = 0; k < state.range(0); ++k)
  {
    ImagePlane plane;
    plane.origin = Vector3(0, 0, 1.0 * k);
    slices.push_back(testing::SimulateSlice(pattern, truth, plane));
  }
  SolverOptions options;
  options.algorithm = Algorithm::PaperJoint;
  options.start = StartingPoint::MidLengthHorn;
  SolveRepeatedly(state, pattern, slices, options);
  state.counters["points"] = double(5 * state.range(0));
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_PaperJointSlices)
  ->Arg(1)
  ->Arg(2)
  ->Arg(5)
  ->Arg(10)
  ->Arg(20)
  ->Arg(40)
  ->Arg(60)
  ->Unit(benchmark::kMillisecond)
  ->Complexity();

} // namespace
