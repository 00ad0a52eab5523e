// SPDX-License-Identifier: MIT
// PI-D on the unfiltered coprime factorization (the Aoki et al. baseline): the starting gains
// are stable on the Table 2 plant, the integrator removes the steady-state error, the
// conditional integration prevents windup on a saturating step, and the noise sensitivity of the
// unfiltered inner loop that motivated the filter Q is visible.

#include "pneutune/control/pi_d.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pneutune/io/gains_json.h"
#include "pneutune/sim/closed_loop.h"

namespace pneutune {
namespace {

ControllerSpec Start() {
  return ReadGainsFile(std::string(PNEUTUNE_SOURCE_DIR) + "/data/gains/start-pi-d.json").spec;
}

ClosedLoopResult RunStep(const ControllerSpec& spec, double step, double noise = 1e-6) {
  Experiment x;
  x.step = step;
  x.lvdt_noise_rms = noise;
  return RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, spec, x);
}

TEST(PiD, StartGainsMatchTheTriplePoleDesign) {
  // (s + ω)³ = s³ + (a1 + g_d·Kd)s² + g_d·Kp·s + g_d·Ki with ω = 15 rad/s, a1 = 218/15.
  const PiDGains g = std::get<PiDGains>(Start().gains);
  const double w = 15.0, a1 = 218.0 / 15.0;
  EXPECT_NEAR(a1 + g.g_d * g.Kd, 3 * w, 1e-2);  // Kd is printed to 4 digits
  EXPECT_NEAR(g.g_d * g.Kp, 3 * w * w, 1e-9);
  EXPECT_NEAR(g.g_d * g.Ki, w * w * w, 1e-9);
}

TEST(PiD, StartGainsAreStableOnTable2) {
  for (double step : {1e-3, -1e-3, 5e-3}) {
    const ClosedLoopResult r = RunStep(Start(), step);
    EXPECT_FALSE(r.diverged) << r.message;
    EXPECT_TRUE(r.metrics.settled) << step;
    // The integrator leaves no steady-state error beyond the noise: mean |e| < 1 µm.
    EXPECT_LT(r.metrics.steady_state_error_m, 1e-6) << step;
    // Triple real pole + the PI zero: the overshoot stays below 25 % of the step.
    EXPECT_LT(r.metrics.overshoot_m, 0.25 * std::abs(step)) << step;
  }
}

TEST(PiD, UnfilteredInnerLoopAmplifiesLvdtNoise) {
  // Without Q, 1 µm of LVDT noise reaches u through g_d·(1 + Kp) and Kd·h_d and the
  // 360 V/(m/s²) of the unfiltered inverse: the command chatters by volts. A filter of
  // T_LPF = 10 ms divides that high-frequency gain by ≈ T_LPF/dt = 100.
  const ClosedLoopResult raw = RunStep(Start(), 1e-3);
  PiDGains g = std::get<PiDGains>(Start().gains);
  g.T_LPF = 0.01;
  const ClosedLoopResult filtered = RunStep(ControllerSpec{g}, 1e-3);
  EXPECT_FALSE(filtered.diverged);
  EXPECT_GT(raw.metrics.chattering_V, 20.0 * filtered.metrics.chattering_V)
      << raw.metrics.chattering_V << " V vs " << filtered.metrics.chattering_V << " V";
  // Without noise the unfiltered loop is quiet: the chattering is the noise's.
  const ClosedLoopResult quiet = RunStep(Start(), 1e-3, 0.0);
  EXPECT_LT(quiet.metrics.chattering_V, 0.01 * raw.metrics.chattering_V);
}

TEST(PiD, SaturatingStepDoesNotWindUp) {
  // 8 mm: r* = Kp·e = 54 mm → far beyond ±5 V. With the model copy on the clipped u and the
  // integrator frozen while clipped, the overshoot stays that of the linear design (< 25 %).
  const ClosedLoopResult r = RunStep(Start(), 8e-3);
  ASSERT_GT(r.metrics.time_in_saturation_s, 0.01);
  EXPECT_TRUE(r.metrics.settled);
  EXPECT_LT(r.metrics.overshoot_m, 0.25 * 8e-3);
  PiDGains g = std::get<PiDGains>(Start().gains);
  g.anti_windup = false;
  const ClosedLoopResult naive = RunStep(ControllerSpec{g}, 8e-3);
  EXPECT_GT(naive.metrics.overshoot_m + naive.metrics.mae_m, r.metrics.overshoot_m + r.metrics.mae_m);
}

}  // namespace
}  // namespace pneutune
