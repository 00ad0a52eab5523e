// SPDX-License-Identifier: MIT
// Metrics on analytic signals: an exponential decay e = A·e^(−τ/T) after the step has known
// settling time T·ln(1/band), MAE, ITAE and steady-state error; a sine has a known total
// variation; saturation time and a signal that never settles.

#include "pneutune/metrics/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace pneutune {
namespace {

struct Signal {
  std::vector<double> t, e, u;
};

// Samples every dt on [0, t_end]; e = 0 before t_step, A·e^(−(t − t_step)/T) from it.
Signal Exponential(double A, double T, double dt, double t_step, double t_end) {
  Signal s;
  const auto n = static_cast<std::size_t>(std::llround(t_end / dt));
  for (std::size_t k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt;
    s.t.push_back(t);
    s.e.push_back(t >= t_step - 1e-12 ? A * std::exp(-(t - t_step) / T) : 0.0);
  }
  return s;
}

TEST(Metrics, ExponentialDecay) {
  const double A = 1e-3, T = 0.05, dt = 1e-4, ts = 1.0, te = 3.0, D = te - ts;
  const Signal s = Exponential(A, T, dt, ts, te);
  MetricsOptions opt;  // 2 % band, 0.5 s steady window
  const Metrics m = ComputeMetrics(opt, s.t, s.e, {}, ts, A);
  // Settling: first sample from which A·e^(−τ/T) ≤ 0.02·A, τ ≥ T·ln 50 = 0.19560 s, on the grid.
  EXPECT_TRUE(m.settled);
  EXPECT_DOUBLE_EQ(m.settling_band_m, 0.02 * A);
  EXPECT_GE(m.settling_time_s, T * std::log(50.0) - 1e-12);
  EXPECT_LE(m.settling_time_s, T * std::log(50.0) + dt);
  // MAE: mean over the N + 1 samples of [t_s, t_e]: a geometric series,
  // A·(1 − q^(N+1))/((1 − q)(N + 1)) with q = e^(−dt/T). Exact up to rounding: 1e-12 relative.
  const double q = std::exp(-dt / T), n1 = D / dt + 1.0;
  EXPECT_NEAR(m.mae_m, A * (1 - std::pow(q, n1)) / ((1 - q) * n1), 1e-12 * A);
  // ... and ≈ the continuous mean A·T/D within O(dt/T) = 0.2 %.
  EXPECT_NEAR(m.mae_m, A * T / D, 3e-3 * A * T / D);
  // ITAE: ∫₀^D τ·A·e^(−τ/T) dτ = A·T²·(1 − e^(−D/T)·(1 + D/T)). The trapezoid rule errs by
  // ≈ dt²/12·∫|f''| ≈ dt²/12·A·(2 + …) — relative (dt/T)²/12·2 ≈ 7e-7. Tolerance 1e-5.
  const double itae = A * T * T * (1 - std::exp(-D / T) * (1 + D / T));
  EXPECT_NEAR(m.itae_m_s2, itae, 1e-5 * itae);
  // The paper's per-sample sum in mm·s: the same integral / dt · 1000 (rectangle rule, first
  // order: relative error ≈ dt/(2T)… here f(0) = 0 so the rectangle and trapezoid sums agree to
  // f(D)/2 ≈ 0): 1e-5.
  EXPECT_NEAR(m.itae_sample_sum_mm_s, itae / dt * 1e3, 1e-5 * itae / dt * 1e3);
  // Steady state: mean |e| over the last 0.5 s is A·e^(−1.5/T)-ish ≈ 1e-16: zero to 1e-15 m.
  EXPECT_NEAR(m.steady_state_error_m, 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(m.max_abs_e_m, A);
  EXPECT_EQ(m.overshoot_m, 0.0);  // e > 0 throughout: y never passes r
  EXPECT_EQ(m.samples, static_cast<std::size_t>(n1 + 0.5));
}

TEST(Metrics, NegativeStepIsScoredTheSame) {
  const Signal s = Exponential(-2e-3, 0.03, 1e-4, 1.0, 3.0);
  const Metrics m = ComputeMetrics(MetricsOptions{}, s.t, s.e, {}, 1.0, -2e-3);
  EXPECT_NEAR(m.settling_time_s, 0.03 * std::log(50.0), 1e-4);
  EXPECT_NEAR(m.mae_m, 2e-3 * 0.03 / 2.0, 3e-3 * 2e-3 * 0.03 / 2.0);
  EXPECT_EQ(m.overshoot_m, 0.0);
}

TEST(Metrics, OvershootAndNeverSettling) {
  // e = A·cos(ωτ) forever: overshoot A (y = r − e reaches r + A), never settles; settling time
  // is then the remaining duration with settled = false; steady-state error = mean|cos|·A = 2A/π.
  const double A = 1e-3, w = 2 * M_PI * 10, dt = 1e-4;
  Signal s;
  for (int k = 0; k <= 30000; ++k) {
    const double t = k * dt;
    s.t.push_back(t);
    s.e.push_back(t >= 1.0 - 1e-12 ? A * std::cos(w * (t - 1.0)) : 0.0);
  }
  const Metrics m = ComputeMetrics(MetricsOptions{}, s.t, s.e, {}, 1.0, A);
  EXPECT_FALSE(m.settled);
  EXPECT_DOUBLE_EQ(m.settling_time_s, 2.0);
  EXPECT_NEAR(m.overshoot_m, A, 1e-12);
  // 5 full periods in the window, sampled at both ends (5001 samples, |cos| = 1 at each): the
  // extra end sample biases the mean by (1 − 2/π)/5001 ≈ 7e-5 relative. Tolerance 1e-4.
  EXPECT_NEAR(m.steady_state_error_m, 2 * A / M_PI, 1e-4 * A);
  EXPECT_NEAR(m.steady_peak_to_peak_m, 2 * A, 1e-9);
}

TEST(Metrics, CommandStatistics) {
  // u = 3·sin(2π·5t) over 3 s: total variation 4·3 V per period × 15 periods = 180 V (sampled
  // at 10 kHz the peaks are hit to (2π·5·dt)²/2 ≈ 5e-6 relative). |u| > 2.5 counts as
  // "saturated" here: fraction (2/π)·acos(2.5/3) of the time = 0.3729·3 s.
  const double dt = 1e-4;
  MetricsAccumulator acc(MetricsOptions{}, 1.0, 3.0, 1e-3, false);
  for (int k = 0; k <= 30000; ++k) {
    MetricsSample s;
    s.t = k * dt;
    s.u = 3.0 * std::sin(2 * M_PI * 5 * s.t);
    s.saturated = std::abs(s.u) > 2.5;
    acc.Add(s);
  }
  const Metrics m = acc.Finish();
  EXPECT_NEAR(m.chattering_V, 180.0, 180.0 * 1e-5);
  EXPECT_NEAR(m.max_abs_u_V, 3.0, 1e-6);
  // Each of the 60 saturated intervals is resolved to one sample: ±60·dt.
  EXPECT_NEAR(m.time_in_saturation_s, 2.0 / M_PI * std::acos(2.5 / 3.0) * 3.0, 60 * dt);
}

TEST(Metrics, EnvelopeMarginAndViolation) {
  MetricsAccumulator acc(MetricsOptions{}, 1.0, 3.0, 1e-3, true);
  MetricsSample s;
  s.e_lo = -6e-3;
  s.e_hi = 6e-3;
  s.t = 0.5;
  s.e = 1e-3;
  acc.Add(s);
  EXPECT_FALSE(acc.Finish().envelope_violated);
  EXPECT_NEAR(acc.Finish().envelope_min_margin_m, 5e-3, 1e-15);
  s.t = 1.5;
  s.e = -6.5e-3;
  acc.Add(s);
  const Metrics m = acc.Finish();
  EXPECT_TRUE(m.envelope_violated);
  EXPECT_NEAR(m.envelope_min_margin_m, -0.5e-3, 1e-15);
}

TEST(Metrics, AbsoluteBandAndPenalty) {
  const Signal s = Exponential(1e-3, 0.05, 1e-4, 1.0, 3.0);
  MetricsOptions opt;
  opt.settling_band_m = 1e-5;  // 1 % of the step, absolute
  const Metrics m = ComputeMetrics(opt, s.t, s.e, {}, 1.0, 1e-3);
  EXPECT_NEAR(m.settling_time_s, 0.05 * std::log(100.0), 1e-4);
  EXPECT_EQ(m.settling_band, 0.0);
  // A NaN error is scored as kDivergedError, never propagated.
  std::vector<double> e = s.e;
  e[20000] = std::nan("");
  const Metrics bad = ComputeMetrics(MetricsOptions{}, s.t, e, {}, 1.0, 1e-3);
  EXPECT_TRUE(std::isfinite(bad.mae_m) && std::isfinite(bad.itae_m_s2));
  EXPECT_DOUBLE_EQ(bad.max_abs_e_m, kDivergedError);
}

}  // namespace
}  // namespace pneutune
