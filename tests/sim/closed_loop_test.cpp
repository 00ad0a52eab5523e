// SPDX-License-Identifier: MIT
// The closed-loop runner: the sample convention, determinism from the seed, thread safety,
// quantization, never throwing or returning NaN (invalid inputs and blow-ups are flagged with
// finite penalty metrics), the measured-signal option, trajectories.

#include "pneutune/sim/closed_loop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "pneutune/control/gains.h"

namespace pneutune {
namespace {

ControllerSpec Ppc() { return ControllerSpec{PpcSmcGains{}}; }

TEST(ClosedLoop, TraceFollowsTheSampleConvention) {
  Experiment x;
  x.duration = 1.2;
  VectorTrace trace;
  const ClosedLoopResult r = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x, &trace);
  ASSERT_FALSE(r.diverged) << r.message;
  ASSERT_EQ(trace.rows.size(), x.Samples());
  EXPECT_EQ(x.Samples(), 12001u);
  EXPECT_EQ(r.samples, x.Samples());
  EXPECT_DOUBLE_EQ(trace.rows.back().t, 1.2);
  // Row k: the state at t_k (depends on u_0 … u_{k−1}): the plant starts at rest and row 0's y is
  // exactly 0; the step appears in r at the sample t = 1 s exactly.
  EXPECT_EQ(trace.rows[0].y, 0.0);
  EXPECT_EQ(trace.rows[9999].r, 0.0);
  EXPECT_EQ(trace.rows[10000].r, 1e-3);
  // The measured y differs from the true one by the 1 µm RMS noise: the sample RMS of 12001
  // draws is within 5 % of it (χ² with 12001 degrees of freedom: σ_rms/rms ≈ 0.65 %).
  double ss = 0.0;
  for (const TraceRow& row : trace.rows) ss += (row.y_meas - row.y) * (row.y_meas - row.y);
  EXPECT_NEAR(std::sqrt(ss / static_cast<double>(trace.rows.size())), 1e-6, 0.05e-6);
  for (const TraceRow& row : trace.rows) {
    EXPECT_EQ(row.u, std::clamp(row.u_demand, -5.0, 5.0));  // the DAC clip of the demand
    EXPECT_DOUBLE_EQ(row.e, row.r - row.y);
  }
}

TEST(ClosedLoop, DeterministicFromTheSeedAndThreadSafe) {
  Experiment x;
  const ClosedLoopResult a = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x);
  Experiment x2 = x;
  x2.seed = 2;
  const ClosedLoopResult b = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x2);
  EXPECT_NE(a.metrics.itae_m_s2, b.metrics.itae_m_s2);
  // Same seed in two threads at once: bit-identical (no shared state).
  ClosedLoopResult c, d;
  std::thread t1([&] { c = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x); });
  std::thread t2([&] { d = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x); });
  t1.join();
  t2.join();
  EXPECT_EQ(a.metrics.itae_m_s2, c.metrics.itae_m_s2);
  EXPECT_EQ(a.metrics.itae_m_s2, d.metrics.itae_m_s2);
  EXPECT_EQ(a.metrics.chattering_V, d.metrics.chattering_V);
}

TEST(ClosedLoop, InvalidInputsAreFlaggedNotThrown) {
  Experiment x;
  PpcSmcGains g;
  g.g_s = 150.0;  // > g_d: f(t) never exceeds it
  ClosedLoopResult r = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, ControllerSpec{g}, x);
  EXPECT_TRUE(r.diverged);
  EXPECT_NE(r.message.find("g_s"), std::string::npos) << r.message;
  EXPECT_TRUE(std::isfinite(r.metrics.itae_m_s2) && r.metrics.itae_m_s2 > 0.0);
  EXPECT_TRUE(r.metrics.envelope_violated);
  x.dt = -1.0;
  r = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x);
  EXPECT_TRUE(r.diverged);
  EXPECT_NE(r.message.find("dt_s"), std::string::npos) << r.message;
  x.dt = std::nan("");
  r = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x);
  EXPECT_TRUE(r.diverged);
  EXPECT_TRUE(std::isfinite(r.metrics.mae_m));
}

TEST(ClosedLoop, BlowUpIsFlaggedWithFinitePenalty) {
  // A divergence limit of 0.5 mm makes a 1 mm step "diverge" part-way: the rest of the run is
  // scored at |e| = kDivergedError, so the ITAE is large but finite.
  SimOptions so;
  so.y_limit = 5e-4;
  Experiment x;
  const ClosedLoopResult r =
      RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x, nullptr, so);
  EXPECT_TRUE(r.diverged);
  EXPECT_TRUE(r.metrics.diverged);
  EXPECT_LT(r.samples, x.Samples());
  EXPECT_GT(r.samples, 10000u);
  EXPECT_NE(r.message.find("diverged"), std::string::npos) << r.message;
  EXPECT_FALSE(r.metrics.settled);
  EXPECT_GT(r.metrics.itae_m_s2, 0.5);  // ≈ kDivergedError·(2 s)²/2 = 2 m·s²
  EXPECT_TRUE(std::isfinite(r.metrics.itae_m_s2));
}

TEST(ClosedLoop, QuantizedLvdt) {
  // 1 µm resolution and no noise: every measured sample is a multiple of 1 µm.
  Experiment x;
  x.lvdt_noise_rms = 0.0;
  x.lvdt_quantization = 1e-6;
  VectorTrace trace;
  const ClosedLoopResult r = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x, &trace);
  EXPECT_FALSE(r.diverged);
  for (const TraceRow& row : trace.rows) {
    const double k = row.y_meas / 1e-6;
    EXPECT_NEAR(k, std::round(k), 1e-6);
  }
  // The loop still settles to within the quantum (±0.5 µm ≪ the 20 µm band).
  EXPECT_TRUE(r.metrics.settled);
}

TEST(ClosedLoop, MeasuredSignalOptionScoresTheNoise) {
  Experiment x;
  const ClosedLoopResult t = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x);
  x.metrics.signal = MetricsSignal::kMeasured;
  const ClosedLoopResult m = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x);
  // Measured e carries the 1 µm RMS noise: mean |noise| = √(2/π)·1 µm = 0.80 µm dominates the
  // steady-state error (the true error there is ~0.06 µm).
  EXPECT_NEAR(m.metrics.steady_state_error_m, std::sqrt(2 / M_PI) * 1e-6, 0.1e-6);
  EXPECT_LT(t.metrics.steady_state_error_m, 0.2e-6);
}

TEST(ClosedLoop, SmoothStepAndTrajectory) {
  Experiment x;
  x.shape = ReferenceShape::kSmoothStep;
  x.rise_time = 0.1;
  const ClosedLoopResult s = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x);
  EXPECT_FALSE(s.diverged);
  EXPECT_TRUE(s.metrics.settled);
  // A ramp out to 2 mm and back to 1 mm as a trajectory.
  x.shape = ReferenceShape::kTrajectory;
  x.trajectory_t = {0.0, 1.0, 1.2, 1.6};
  x.trajectory_r = {0.0, 0.0, 2e-3, 1e-3};
  VectorTrace trace;
  const ClosedLoopResult tr = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Ppc(), x, &trace);
  EXPECT_FALSE(tr.diverged) << tr.message;
  EXPECT_TRUE(tr.metrics.settled);
  EXPECT_NEAR(trace.rows[11000].r, 1e-3, 1e-12);  // halfway up the first ramp
  EXPECT_FALSE(tr.metrics.envelope_violated);
}

TEST(ClosedLoop, AllThreeControllersRun) {
  Experiment x;
  for (const ControllerSpec& spec : {Ppc(), ControllerSpec{PiDGains{}}, ControllerSpec{PdD2Gains{}}}) {
    const ClosedLoopResult r = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, spec, x);
    EXPECT_FALSE(r.diverged) << spec.name() << ": " << r.message;
    EXPECT_TRUE(r.metrics.settled) << spec.name();
    EXPECT_EQ(r.metrics.envelope_defined, spec.kind() == ControllerKind::kPpcSmc);
  }
}

}  // namespace
}  // namespace pneutune
