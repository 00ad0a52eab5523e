// SPDX-License-Identifier: MIT
// The last stage with stiffer continuity (continuity_tightening.h): it must reach more of the
// logs' information without giving up the fit.

#include "pneutune/identify/continuity_tightening.h"

#include <gtest/gtest.h>

#include <cmath>

#include "synthetic_logs.h"

namespace pneutune {
namespace {

// Three 3 s closed-loop logs of Table 2 (steps +5, −3, +8 mm, 1 µm noise), five parameters from
// +30 %: the setting in which the default weight was measured to leave 2.4× (σ2) to 5× (ΔF) of
// the single-shooting standard errors.
TEST(FitContinuityTightening, SmallerStandardErrorsAndTheTruthStillInside) {
  const PlantParams<double> truth;
  std::vector<LogData> logs;
  const double steps[3] = {5e-3, -3e-3, 8e-3};
  for (int i = 0; i < 3; ++i) {
    logs.push_back(
        testing::ClosedLoopLog(truth, steps[i], 3.0, 1e-4, 1e-6, 31 + i, "log" + std::to_string(i)));
  }
  PlantParams<double> init = truth;
  init.friction.sigma2 *= 1.3;
  init.friction.Fc *= 1.3;
  init.friction.Fs *= 1.3;
  init.valve.T_air *= 1.3;
  init.valve.K_air *= 1.3;
  FitOptions o;
  o.free = {"sigma2", "Fc", "Fs", "T_air", "K_air"};
  o.num_threads = 2;
  const FitResult first = Fit(logs, init, o);
  ASSERT_TRUE(first.ok) << first.message;
  const FitResult tight = TightenContinuity(logs, first, 30.0);
  ASSERT_TRUE(tight.ok) << tight.message;
  EXPECT_EQ(tight.verdict, FitVerdict::kOk);
  EXPECT_DOUBLE_EQ(tight.options.continuity_weight, 30.0 * first.options.continuity_weight);
  ASSERT_EQ(tight.estimates.size(), first.estimates.size());
  // The refit's record starts with the first fit's stages and the user's start.
  ASSERT_GT(tight.stages.size(), first.stages.size());
  EXPECT_EQ(tight.stages.front().name, first.stages.front().name);
  EXPECT_EQ(tight.iterations, first.iterations + tight.stages.back().iterations);
  for (std::size_t i = 0; i < tight.estimates.size(); ++i) {
    const ParameterEstimate& a = first.estimates[i];
    const ParameterEstimate& b = tight.estimates[i];
    ASSERT_EQ(a.key, b.key);
    EXPECT_DOUBLE_EQ(b.initial, a.initial) << b.key;
    // Stiffer continuity only adds information (the continuity rows' weight grows, so the
    // information matrix grows by a positive semi-definite term and the marginal covariance of θ
    // shrinks); σ̂ rises with the cost by < 0.1 % (44757 → 44768 measured). So no standard error
    // may grow beyond that.
    EXPECT_LT(b.std_error, a.std_error * 1.001) << b.key;
    // And both estimates must hold the truth within 4 standard errors (a normal variate beyond
    // 4σ has probability 6e-5: for 10 checks, 6e-4 of false alarms).
    const double t = FreeKeyValue(truth, b.key);
    EXPECT_LT(std::abs(a.value - t), 4.0 * a.std_error) << a.key;
    EXPECT_LT(std::abs(b.value - t), 4.0 * b.std_error) << b.key;
  }
  // Measured here: σ2's standard error ×0.41 (the single-shooting limit); above 0.6 the tightening
  // would no longer reach most of the information it was written for.
  EXPECT_LT(tight.estimates[0].std_error, 0.6 * first.estimates[0].std_error);
  // The cost at stiffer continuity is at least the first fit's: D + 900·C ≥ D + C everywhere,
  // so its minimum is too. And it may rise by at most what the segment states gave up: each of
  // the 5 components at each of the 33 segment boundaries (11 per 3 s log at 0.25 s) fitted
  // about ½ unit of noise at most, so ΔC ≤ 5·33 (measured: +10.5) — the same fit, not another
  // optimum.
  EXPECT_GE(tight.cost, first.cost * (1.0 - 1e-12));
  EXPECT_LT(tight.cost - first.cost, 5.0 * 33.0);
}

TEST(FitContinuityTightening, FactorOneOrAFailedFitLeavesTheResult) {
  FitResult failed;
  failed.ok = false;
  failed.message = "did not run";
  EXPECT_EQ(TightenContinuity({}, failed, 30.0).message, "did not run");
  FitResult ok;
  ok.ok = true;
  ok.cost = 1.0;
  EXPECT_EQ(TightenContinuity({}, ok, 1.0).cost, 1.0);
  EXPECT_EQ(TightenContinuity({}, ok, std::nan("")).cost, 1.0);
}

}  // namespace
}  // namespace pneutune
