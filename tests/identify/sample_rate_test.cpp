// SPDX-License-Identifier: MIT
// Logs sampled at other rates than 10 kHz. The fit replays each log with u held on every sample
// interval [t_k, t_k+1) and sub-steps the plant to SimOptions::max_step inside it, so a 1 kHz log
// whose u really was held for 1 ms (a DSP running its loop at 1 kHz) is fitted as exactly as a
// 10 kHz one. A log downsampled from 10 kHz must carry, per 1 ms row, the MEAN of u over the ten
// original samples (the same impulse into the valve, eq. 13's first-order p-dynamics); picking
// every 10th u aliases whatever u does between the rows.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "golden_check.h"
#include "pneutune/identify/fit.h"
#include "synthetic_logs.h"

namespace pneutune {
namespace {

// The closed-loop logs of fit_golden_closed_loop_test.cpp (+5, −3, +8 mm) at sample period dt.
std::vector<LogData> GoldenLogs(double dt) {
  const PlantParams<double> truth = testing::GoldenTruth();
  std::vector<LogData> logs;
  const double steps[3] = {5e-3, -3e-3, 8e-3};
  for (int i = 0; i < 3; ++i) {
    logs.push_back(
        testing::ClosedLoopLog(truth, steps[i], 3.0, dt, 1e-6, 21 + i, "log-" + std::to_string(i)));
  }
  return logs;
}

// Every k-th row, with u averaged over the k samples of the row's interval: ZOH-consistent.
LogData DownsampleAveraging(const LogData& in, std::size_t k) {
  LogData out;
  out.path = in.path + "-avg";
  for (std::size_t i = 0; i + k <= in.size(); i += k) {
    double u = 0.0;
    for (std::size_t j = i; j < i + k; ++j) u += in.u[j];
    out.t.push_back(in.t[i]);
    out.u.push_back(u / static_cast<double>(k));
    out.y.push_back(in.y[i]);
  }
  out.median_dt = in.median_dt * static_cast<double>(k);
  return out;
}

TEST(FitSampleRate, OneKilohertzLogWithUHeldPerSample) {
  // The controller ran at 1 kHz: u is held for each 1 ms sample, the fit sub-steps 10× inside.
  const std::vector<LogData> logs = GoldenLogs(1e-3);
  ASSERT_EQ(logs.front().size(), 3001u);
  const FitResult r = Fit(logs, PlantParams<double>{}, FitOptions{});
  // The acceptance of the 10 kHz golden fit, unchanged (σ̂'s own spread is 1/sqrt(2N) = 0.75 %
  // for N = 9003, inside the 2 % band).
  testing::CheckGoldenFit(r, testing::GoldenTruth());
}

TEST(FitSampleRate, TenKilohertzLogDownsampledByAveragingU) {
  // The 10 kHz logs brought to 1 kHz as docs/identification.md says: u averaged over each 1 ms interval.
  std::vector<LogData> logs;
  for (const LogData& l : GoldenLogs(1e-4)) logs.push_back(DownsampleAveraging(l, 10));
  ASSERT_EQ(logs.front().size(), 3000u);
  const FitResult r = Fit(logs, PlantParams<double>{}, FitOptions{});
  testing::CheckGoldenFit(r, testing::GoldenTruth());
}

}  // namespace
}  // namespace pneutune
