// SPDX-License-Identifier: MIT
// Golden synthetic fit on closed-loop logs (the usual case): the same truth as fit_golden_test.cpp
// under a PID on the noisy measurement, reference steps of +5, −3 and +8 mm at t = 1 s. The logs
// start cold (p = 0, z = 0) while the truth has a 4 mV valve offset, so the fitted initial state
// must carry p0 ≠ K_air·u_eff(u_0). (The CLI test fit_closed_loop.cmake repeats this with logs
// made by `pneutune-tune simulate --as-log` and the PPC-SMC controller.)

#include <gtest/gtest.h>

#include "golden_check.h"
#include "pneutune/identify/fit.h"
#include "synthetic_logs.h"

namespace pneutune {
namespace {

TEST(FitGolden, ClosedLoopThreeStepsFromTable2) {
  const PlantParams<double> truth = testing::GoldenTruth();
  std::vector<LogData> logs;
  const double steps[3] = {5e-3, -3e-3, 8e-3};
  for (int i = 0; i < 3; ++i) {
    logs.push_back(
        testing::ClosedLoopLog(truth, steps[i], 3.0, 1e-4, 1e-6, 21 + i, "closed-loop-" + std::to_string(i)));
    // The loop makes its step: within 10 % at the end (the PID's integral action is slow against
    // the 21 mV of Coulomb friction, so the stage sticks up to ~0.6 mm short and hunts).
    EXPECT_NEAR(logs.back().y.back(), steps[i], 0.1 * std::abs(steps[i]));
  }
  const FitResult r = Fit(logs, PlantParams<double>{}, FitOptions{});
  testing::CheckGoldenFit(r, truth);
}

}  // namespace
}  // namespace pneutune
