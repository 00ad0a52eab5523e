// SPDX-License-Identifier: MIT
// Segment start states from the model (issue: a fit started at the true parameters must start
// at the noise floor, not walk away from the truth), the start-at-rest detection, and the
// verdict on a fit that cannot be trusted.

#include <gtest/gtest.h>

#include <cmath>

#include "pneutune/identify/fit.h"
#include "pneutune/identify/log_condition.h"
#include "synthetic_logs.h"

namespace pneutune {
namespace {

std::vector<LogData> GoldenClosedLoopLogs(double noise) {
  std::vector<LogData> logs;
  const double steps[3] = {5e-3, -3e-3, 8e-3};
  for (int i = 0; i < 3; ++i) {
    logs.push_back(testing::ClosedLoopLog(testing::GoldenTruth(), steps[i], 3.0, 1e-4, noise, 21 + i,
                                          "closed-loop-" + std::to_string(i)));
  }
  return logs;
}

std::size_t Samples(const std::vector<LogData>& logs) {
  std::size_t n = 0;
  for (const auto& l : logs) n += l.size();
  return n;
}

// At the true parameters the only misfit is the noise: ½Σ(n/y_scale)² = N/2 with σ = y_scale,
// whose relative spread is sqrt(2/N) = 0.5 % for N = 90,003. The start states add the fitted
// y0/p0 of each log (at most a few samples' worth) and nothing else when they follow the model:
// the first cost must be within 3 % of N/2, and the fit must not move the truth's cost by more
// than the parameters' own degrees of freedom (ΔC ≤ ~½·(8 + states) ≪ 1 %).
TEST(FitStartStates, FirstCostAtTheTruthIsTheNoiseFloor) {
  const std::vector<LogData> logs = GoldenClosedLoopLogs(1e-6);
  FitOptions o;
  o.max_iterations = 5;
  o.pole_swap_restart = false;
  const FitResult r = Fit(logs, testing::GoldenTruth(), o);
  ASSERT_FALSE(r.stages.empty()) << r.message;
  const double floor = 0.5 * static_cast<double>(Samples(logs));
  EXPECT_NEAR(r.stages.front().initial_cost / floor, 1.0, 0.03) << FormatFitReport(r);
  EXPECT_LE(r.cost, r.stages.front().initial_cost * (1.0 + 1e-9)) << FormatFitReport(r);
  EXPECT_NEAR(r.sigma_hat / 1e-6, 1.0, 0.02);
}

// The noise floor is estimated from the log alone: for 1 µm Gaussian noise at 10 kHz the
// median-of-second-differences estimator has a relative standard error of about
// 1.36/sqrt(N) ≈ 0.5 % (N = 30,001); 3 % is six of those.
TEST(LogCondition, NoiseFloorFromTheLogItself) {
  for (double noise : {1e-6, 5e-6}) {
    const LogData log = testing::ClosedLoopLog(testing::GoldenTruth(), 3e-3, 3.0, 1e-4, noise, 7);
    const LogCondition c = AssessLog(log);
    EXPECT_NEAR(c.noise_floor / noise, 1.0, 0.03) << noise;
    EXPECT_TRUE(c.starts_at_rest);
  }
}

LogData Cut(const LogData& log, std::size_t from) {
  LogData c;
  c.path = log.path + " (cut)";
  c.t.assign(log.t.begin() + static_cast<std::ptrdiff_t>(from), log.t.end());
  c.u.assign(log.u.begin() + static_cast<std::ptrdiff_t>(from), log.u.end());
  c.y.assign(log.y.begin() + static_cast<std::ptrdiff_t>(from), log.y.end());
  c.median_dt = log.median_dt;
  return c;
}

// A log cut to start mid-motion (t = 1.05 s, 50 ms after a +5 mm step, the stage moving at
// ~10 mm/s) is detected from its first 5 ms, and the default (auto) start fits its initial
// velocity: the plant comes out right and the verdict is ok, where a forced rest start cannot
// explain the log.
TEST(FitStartStates, LogCutMidMotionIsDetectedAndFitted) {
  std::vector<LogData> logs = GoldenClosedLoopLogs(1e-6);
  logs[0] = Cut(logs[0], 10500);
  const LogCondition c = AssessLog(logs[0]);
  EXPECT_FALSE(c.starts_at_rest) << DescribeStart(c);
  EXPECT_GT(std::abs(c.start_velocity), 1e-3);
  FitOptions o;
  const FitResult r = Fit(logs, PlantParams<double>{}, o);
  ASSERT_TRUE(r.ok) << FormatFitReport(r);
  EXPECT_FALSE(r.logs[0].starts_at_rest);
  EXPECT_TRUE(r.logs[1].starts_at_rest);
  const PlantParams<double> truth = testing::GoldenTruth();
  EXPECT_NEAR(r.params.valve.K_air / truth.valve.K_air, 1.0, 0.02) << FormatFitReport(r);
  EXPECT_NEAR(r.params.friction.sigma2 / truth.friction.sigma2, 1.0, 0.02) << FormatFitReport(r);
  EXPECT_NEAR(r.params.valve.u_bias, truth.valve.u_bias, 2e-3) << FormatFitReport(r);
  EXPECT_EQ(r.verdict, FitVerdict::kOk) << FormatFitReport(r);
}

// The verdict withholds "ok" from a fit that stopped at the iteration limit, and names it.
TEST(FitVerdict, IterationLimitIsNotOk) {
  const std::vector<LogData> logs = GoldenClosedLoopLogs(1e-6);
  FitOptions o;
  o.max_iterations = 2;
  o.pole_swap_restart = false;
  const FitResult r = Fit(logs, PlantParams<double>{}, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.verdict, FitVerdict::kNotTrusted) << FormatFitReport(r);
  bool named = false;
  for (const auto& p : r.problems) named = named || p.find("did not converge") != std::string::npos;
  EXPECT_TRUE(named) << FormatFitReport(r);
  EXPECT_NE(FormatFitReport(r).find("fit: NOT TRUSTED"), std::string::npos);
}

// A model that cannot follow the stage (σ2 held 30 % off the truth) is not explained to the
// noise floor; the verdict says which log and what to try.
TEST(FitVerdict, MisfitAboveTheNoiseFloorIsNotOk) {
  const std::vector<LogData> logs = GoldenClosedLoopLogs(1e-6);
  FitOptions o;
  o.free = {"Fc", "T_air", "K_air", "u_bias"};
  PlantParams<double> init = testing::GoldenTruth();
  init.friction.sigma2 *= 1.3;
  const FitResult r = Fit(logs, init, o);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_EQ(r.verdict, FitVerdict::kNotTrusted) << FormatFitReport(r);
  bool named = false;
  for (const auto& p : r.problems) named = named || p.find("noise floor") != std::string::npos;
  EXPECT_TRUE(named) << FormatFitReport(r);
  EXPECT_FALSE(r.advice.empty());
  EXPECT_FALSE(r.interval_caveats.empty());
}

// The same logs in another order give the same estimate to the last bit (the problem is built in
// an order fixed by the logs' contents), with every per-log result reported in the caller's order.
TEST(FitOrder, PermutedLogsGiveTheSameEstimateBitForBit) {
  std::vector<LogData> logs;
  const double steps[3] = {2e-3, -1e-3, 3e-3};
  for (int i = 0; i < 3; ++i) {
    logs.push_back(testing::ClosedLoopLog(testing::GoldenTruth(), steps[i], 1.5, 1e-4, 1e-6, 40 + i,
                                          "order-" + std::to_string(i)));
  }
  FitOptions o;
  o.free = {"sigma2", "Fc", "K_air", "u_bias"};
  o.design_starts = 4;
  const FitResult a = Fit(logs, PlantParams<double>{}, o);
  const std::vector<LogData> permuted = {logs[2], logs[0], logs[1]};
  const FitResult b = Fit(permuted, PlantParams<double>{}, o);
  ASSERT_TRUE(a.ok && b.ok) << a.message << " / " << b.message;
  ASSERT_EQ(a.estimates.size(), b.estimates.size());
  for (std::size_t i = 0; i < a.estimates.size(); ++i) {
    EXPECT_EQ(a.estimates[i].value, b.estimates[i].value) << a.estimates[i].key;
    EXPECT_EQ(a.estimates[i].std_error, b.estimates[i].std_error) << a.estimates[i].key;
  }
  EXPECT_EQ(a.cost, b.cost);
  ASSERT_EQ(b.logs.size(), 3u);
  EXPECT_EQ(b.logs[0].path, "order-2");
  EXPECT_EQ(b.logs[1].path, "order-0");
  EXPECT_EQ(b.logs[0].rms, a.logs[2].rms);
}

// Threads split the residual blocks between them; Ceres sums their cost and gradient in a fixed
// order, so the estimate does not depend on the thread count either.
TEST(FitOrder, ThreadCountDoesNotChangeTheEstimate) {
  std::vector<LogData> logs;
  const double steps[2] = {2e-3, -3e-3};
  for (int i = 0; i < 2; ++i) {
    logs.push_back(testing::ClosedLoopLog(testing::GoldenTruth(), steps[i], 1.5, 1e-4, 1e-6, 50 + i));
  }
  FitOptions o;
  o.free = {"sigma2", "Fc", "K_air", "u_bias"};
  o.design_starts = 4;
  const FitResult a = Fit(logs, PlantParams<double>{}, o);
  o.num_threads = 2;
  const FitResult b = Fit(logs, PlantParams<double>{}, o);
  ASSERT_TRUE(a.ok && b.ok) << a.message << " / " << b.message;
  for (std::size_t i = 0; i < a.estimates.size(); ++i) {
    EXPECT_EQ(a.estimates[i].value, b.estimates[i].value) << a.estimates[i].key;
  }
  EXPECT_EQ(a.cost, b.cost);
}

}  // namespace
}  // namespace pneutune
