/*=========================================================================
 *  The main of CurveFiducialBenchmarks: Google Benchmark's console output, then every
 *  benchmark's time as a ratio to the baseline (the benchmark whose name holds "Baseline"),
 *  measured in the same process so that the machine's speed cancels out.
 *=========================================================================*/
#include <benchmark/benchmark.h>

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace
{
class RatioReporter : public benchmark::ConsoleReporter
{
public:
  void
  ReportRuns(const std::vector<Run> & runs) override
  {
    ConsoleReporter::ReportRuns(runs);
    for (const Run & run : runs)
    {
      if (run.run_type == Run::RT_Iteration && !run.error_occurred)
      {
        // In seconds, so benchmarks reported in different units compare.
        m_Times.emplace_back(run.benchmark_name(),
                             run.GetAdjustedRealTime() / benchmark::GetTimeUnitMultiplier(run.time_unit));
      }
    }
  }

  void
  PrintRatios() const
  {
    double      baseline = 0.0;
    std::string baselineName;
    for (const auto & [name, time] : m_Times)
    {
      if (name.find("Baseline") != std::string::npos)
      {
        baseline = time;
        baselineName = name;
        break;
      }
    }
    if (!(baseline > 0))
    {
      return;
    }
    std::printf("\nTime as a multiple of %s (same process):\n", baselineName.c_str());
    for (const auto & [name, time] : m_Times)
    {
      std::printf("  %-60s %10.2f x\n", name.c_str(), time / baseline);
    }
  }

private:
  std::vector<std::pair<std::string, double>> m_Times;
};
} // namespace

int
main(int argc, char ** argv)
{
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv))
  {
    return 1;
  }
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintRatios();
  benchmark::Shutdown();
  return 0;
}
