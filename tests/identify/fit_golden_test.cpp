// SPDX-License-Identifier: MIT
// Golden synthetic fit (issue acceptance): three 3 s, 10 kHz open-loop logs (steps of +5, −3 and
// +8 mm) of a plant whose default-free parameters lie 20–40 % away from Table 2, 1 µm RMS LVDT
// noise; the fit starts from Table 2. The valve pole (0.104 s) and the mechanical pole
// m/σ2 = 0.066 s of this truth are mirrored about the Table 2 start (0.080 s, 0.086 s), so the
// pole-swap trap is live.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "golden_check.h"
#include "pneutune/identify/fit.h"
#include "synthetic_logs.h"

namespace pneutune {
namespace {

TEST(FitGolden, OpenLoopThreeStepsFromTable2) {
  const PlantParams<double> truth = testing::GoldenTruth();
  std::vector<LogData> logs;
  const double steps[3] = {5e-3, -3e-3, 8e-3};
  for (int i = 0; i < 3; ++i) {
    logs.push_back(
        testing::OpenLoopStepLog(truth, steps[i], 3.0, 1e-4, 1e-6, 11 + i, "open-loop-" + std::to_string(i)));
    // The drive pulse moves the stage by the step (1 % from the bisection; the later probing
    // pulses and the noise add at most a few 0.1 mm).
    EXPECT_NEAR(logs.back().y[15000], steps[i], 0.02 * std::abs(steps[i]));
  }
  const FitResult r = Fit(logs, PlantParams<double>{}, FitOptions{});
  testing::CheckGoldenFit(r, truth);
}

}  // namespace
}  // namespace pneutune
