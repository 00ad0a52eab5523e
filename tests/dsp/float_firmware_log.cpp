// SPDX-License-Identifier: MIT
// A stage log of a real float firmware, for tests/cli/check_deploy_float.cmake: the exported
// default PPC-SMC controller (Table 2 model copy, tests/CMakeLists.txt case "ppc") compiled with
// -DPNEUTUNE_SINGLE_PRECISION=1 closes the loop on the C++ plant simulator of the Table 2 plant,
// as `simulate --as-log` does (the stage at rest at r(0), the controller reset there, 1 um RMS
// LVDT noise of seed 1 drawn per sample, 0.1 ms, step at 1 s, 3 s), and the log is written in the
// format `fit` and `check-deploy` read: t, r, u, y (the measured y), every value with round-trip
// digits, so the logged u is exactly the float the firmware returned.
//
// pneutune_dsp_float_log OUT.csv STEP_M

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "c_cases.h"
#include "pneutune/io/csv_writer.h"
#include "pneutune/io/params_json.h"
#include "pneutune/sim/experiment.h"
#include "pneutune/sim/gaussian_noise.h"
#include "pneutune/sim/simulator.h"

int main(int argc, char** argv) {
  using namespace pneutune;
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s OUT.csv STEP_M\n", argv[0]);
    return 2;
  }
  try {
    const PlantParams<double> plant =
        ReadPlantFile(std::string(PNEUTUNE_SOURCE_DIR) + "/data/plants/paper-table2.json").params;
    Experiment exp;  // the defaults the untuned gains were exported for: 0.1 ms, step at 1 s
    exp.step = std::strtod(argv[2], nullptr);
    const Simulator<double> sim{Plant<double>(plant)};
    const Reference ref(exp);
    GaussianNoise gauss(exp.seed);
    PlantState<double> x;
    x.y = ref.Initial();
    dsp_test::CController c = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_f);
    c.Reset(x.y);
    StepCoefficients<double> cache;
    CsvWriter csv(argv[1], {"t", "r", "u", "y"});
    std::size_t cursor = 0;
    const std::size_t n = exp.Samples();
    for (std::size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) * exp.dt;
      const ReferenceValue rv = ref.At(t, cursor);
      const double y_meas = x.y + exp.lvdt_noise_rms * gauss.Next();
      const double u = c.Step(t, rv.r, rv.rd, rv.rdd, y_meas);  // a float, widened exactly
      csv.Row({t, rv.r, u, y_meas});
      if (k + 1 < n && !sim.Advance(x, u, exp.dt, cache)) {
        std::fprintf(stderr, "the plant diverged at t = %g s\n", t);
        return 1;
      }
    }
    csv.Commit();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
