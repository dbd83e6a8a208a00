/*=========================================================================
 *  Reproduces section 4 of the seed paper: both algorithms on the paper's frame, image planes
 *  perpendicular to the axis at z = 1…7 cm and rotated about z by 90°, 180°, 270°. Prints
 *  ε1 = ‖R_the − R_sim‖_F and ε2 = ‖b_the − b_sim‖ (mm) beside the paper's Table 2.
 *=========================================================================*/
#include "cfrPaperAlgorithms.h"

#include <cstdio>
#include <map>

int
main()
{
  using namespace cfr;
  const FiducialPattern pattern = FiducialPattern::Paper();
  // Table 2 of the paper (algorithm 2, translations; ε in the paper's units, reported ×1e−6).
  const std::map<std::string, std::pair<double, double>> table2{ { "z=1cm", { 0.18e-6, 0.18e-6 } },
                                                                 { "z=2cm", { 0.14e-6, 0.80e-6 } },
                                                                 { "z=4cm", { 0.14e-6, 0.80e-6 } },
                                                                 { "z=6cm", { 0.14e-6, 0.17e-6 } },
                                                                 { "z=7cm", { 0.12e-6, 0.91e-6 } } };
  struct Run
  {
    Algorithm     algorithm;
    StartingPoint start;
    const char *  label;
  };
  const Run runs[] = {
    { Algorithm::PaperDistance, StartingPoint::MidLength, "algorithm 1 (start: mid-length)" },
    { Algorithm::PaperJoint, StartingPoint::MidLengthHorn, "algorithm 2 (start: mid-length + Horn)" }
  };
  int failures = 0;
  std::printf("Seed paper, section 4: frame r = 25 mm, L = 75 mm, one line and four helices (Table 1)\n\n");
  std::printf("%-8s | %-36s | %-36s | %s\n", "case", runs[0].label, runs[1].label, "paper's Table 2 (alg. 2)");
  std::printf("%-8s | %-11s %-11s %-12s | %-11s %-11s %-12s | %-11s %-11s\n",
              "",
              "eps1",
              "eps2 (mm)",
              "iterations",
              "eps1",
              "eps2 (mm)",
              "iterations",
              "eps1",
              "eps2");
  for (const PaperCase & c : PaperSection4Cases())
  {
    const std::vector<SliceObservation> slices{ SimulateSlice(pattern, c.deviceFromImage, ImagePlane()) };
    std::printf("%-8s |", c.name.c_str());
    for (const Run & run : runs)
    {
      SolverOptions options;
      options.algorithm = run.algorithm;
      options.start = run.start;
      const PoseResult r = SolvePose(pattern, slices, options);
      const double     e1 = (r.deviceFromImage.R - c.deviceFromImage.R).norm();
      const double     e2 = (r.deviceFromImage.b - c.deviceFromImage.b).norm();
      failures += !(r.Succeeded() && e1 <= 1e-6 && e2 <= 1e-6);
      std::printf(" %-11.2e %-11.2e %-4d %-7s |", e1, e2, r.iterations, r.Succeeded() ? "" : ToString(r.status));
    }
    const auto paper = table2.find(c.name);
    if (paper != table2.end())
    {
      std::printf(" %-11.2e %-11.2e", paper->second.first, paper->second.second);
    }
    else
    {
      std::printf(" %-11s %-11s", "-", "-");
    }
    std::printf("\n");
  }
  std::printf("\n%s\n",
              failures ? "Some cases missed the 1e-6 bound."
                       : "Every case within 1e-6 (eps1 has no unit, eps2 is in mm).");
  return failures ? 1 : 0;
}
