// SPDX-License-Identifier: MIT
// The simulator and its exponential-midpoint step: convergence order, stability at large steps
// and top speed, irregular sampling, the zero-order-hold sample convention, divergence reports.

#include "pneutune/sim/simulator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace pneutune {
namespace {

struct SampledInput {
  std::vector<double> t, u;
};

// Samples every dt on [0, duration], u from `profile(t)` (evaluated mid-interval, so a switch at
// a multiple of dt is seen by every grid the same way).
template <typename F>
SampledInput MakeRun(double dt, double duration, F profile) {
  SampledInput r;
  const auto n = static_cast<std::size_t>(std::lround(duration / dt));
  for (std::size_t k = 0; k <= n; ++k) {
    r.t.push_back(static_cast<double>(k) * dt);
    r.u.push_back(profile((static_cast<double>(k) + 0.5) * dt));
  }
  return r;
}

std::vector<PlantState<double>> Replay(const PlantParams<double>& pp, const SampledInput& r, double max_step,
                                       SimStatus* status = nullptr) {
  SimOptions o;
  o.max_step = max_step;
  const Simulator<double> sim(Plant<double>(pp), o);
  std::vector<PlantState<double>> xs;
  const SimStatus s = sim.Replay(PlantState<double>{}, r.t, r.u,
                                 [&](std::size_t, const PlantState<double>& x) { xs.push_back(x); });
  if (status != nullptr) *status = s;
  return xs;
}

double PlusMinusZero(double t) { return t < 1.0 ? 1.0 : (t < 2.0 ? -1.0 : 0.0); }

// Max |y − y_ref| and |v − v_ref| over samples with t in [t0, t1], on the coarse grid (the
// reference is sampled every 4e-4 s, each run every dt = 4e-4/m).
struct StateError {
  double y = 0.0, v = 0.0;
};
StateError MaxError(const std::vector<PlantState<double>>& ref, double dt_ref,
                    const std::vector<PlantState<double>>& x, double dt, double t0, double t1) {
  StateError e;
  const auto m = static_cast<std::size_t>(std::lround(dt_ref / dt));
  for (std::size_t k = 0; k < ref.size(); ++k) {
    const double t = static_cast<double>(k) * dt_ref;
    if (t < t0 || t > t1) continue;
    e.y = std::max(e.y, std::fabs(x[k * m].y - ref[k].y));
    e.v = std::max(e.v, std::fabs(x[k * m].v - ref[k].v));
  }
  return e;
}

TEST(Simulator, SecondOrderConvergence) {
  const PlantParams<double> pp;  // Table 2
  const double T = 3.0, dt_ref = 4e-4;
  const std::vector<PlantState<double>> ref = Replay(pp, MakeRun(dt_ref, T, PlusMinusZero), 1e-6);
  const double dts[] = {4e-4, 2e-4, 1e-4, 5e-5};
  StateError smooth[4], all[4];
  for (int i = 0; i < 4; ++i) {
    const std::vector<PlantState<double>> x = Replay(pp, MakeRun(dts[i], T, PlusMinusZero), dts[i]);
    // "Smooth": [0, 1) s, from rest up to 0.19 m/s, no reversal (the v = 0 crossing near 1.1 s
    // puts |v|^0.5 and |v|^(2/3) kinks inside one step and the τ_hp/τ_hn switch after it).
    smooth[i] = MaxError(ref, dt_ref, x, dts[i], 0.0, 0.9996);
    all[i] = MaxError(ref, dt_ref, x, dts[i], 0.0, T);
    std::printf("dt = %.0e s: max|y err| %.3e m (smooth part %.3e m), max|v err| %.3e m/s (smooth %.3e)\n",
                dts[i], all[i].y, smooth[i].y, all[i].v, smooth[i].v);
  }
  for (int i = 1; i < 4; ++i) {
    const double order_smooth = std::log2(smooth[i - 1].y / smooth[i].y);
    const double order_all = std::log2(all[i - 1].y / all[i].y);
    std::printf("  halving to %.0e: order %.3f (smooth part), %.3f (whole run)\n", dts[i], order_smooth,
                order_all);
    // Second order on the smooth part: the reference's own error is (1e-6/5e-5)² = 4e-4 of the
    // finest run's, so the measured order is the scheme's to ±0.01; 1.8–2.3 allows the
    // pre-asymptotic drift of the first halving.
    EXPECT_GT(order_smooth, 1.8) << dts[i];
    EXPECT_LT(order_smooth, 2.3) << dts[i];
    EXPECT_GT(std::log2(smooth[i - 1].v / smooth[i].v), 1.8) << dts[i];
    // Whole run, kinks included: at least first order plus (one kinked step per crossing).
    EXPECT_GT(order_all, 1.4) << dts[i];
  }
  // Absolute accuracy at the 10 kHz log rate over the whole run (reversal and stop included):
  // 100× below the 1 µm RMS sensor noise (measured: 6.9 nm).
  EXPECT_LT(all[2].y, 1e-8);
}

TEST(Simulator, StableAtOneMillisecondAndTopSpeed) {
  const PlantParams<double> pp;
  // 5 V for 1.5 s (0.95 m/s, bristle rate σ0|v|/g = 3.6e4 1/s: 36 per 1 ms step), then −5 V:
  // a full-speed reversal, the stiffest thing the stage does.
  auto profile = [](double t) { return t < 1.5 ? 5.0 : -5.0; };
  const double dt_ref = 1e-3;
  const std::vector<PlantState<double>> ref = Replay(pp, MakeRun(dt_ref, 3.0, profile), 1e-5);
  SimStatus status;
  const std::vector<PlantState<double>> x = Replay(pp, MakeRun(1e-3, 3.0, profile), 1e-3, &status);
  ASSERT_TRUE(status.ok) << status.message;
  const StateError e = MaxError(ref, dt_ref, x, 1e-3, 0.0, 3.0);
  std::printf("1 ms steps, ±5 V: max|y err| %.3e m, max|v err| %.3e m/s, v(1.5 s) = %.6f m/s\n", e.y, e.v,
              x[1500].v);
  // Second order from 32 nm at 0.1 ms on this run scales by 100 at 1 ms: 3.2 µm if the scheme is
  // still in its asymptotic range at q = σ0|v|dt/g = 36 (it is: measured 3.26 µm); allow 2×.
  // The velocity error follows y's at the mechanical bandwidth σ2/m = 12 1/s: 4e-5 m/s; allow
  // 2×. A blow-up would be metres.
  EXPECT_LT(e.y, 6.5e-6);
  EXPECT_LT(e.v, 8e-5);
  // Terminal velocity at 1 ms equals the fine reference's (at constant v the step's fixed point
  // is the exact equilibrium): 1e-9 m/s.
  EXPECT_NEAR(x[1500].v, ref[1500].v, 1e-9);
  EXPECT_GT(x[1500].v, 0.95);
}

TEST(Simulator, IrregularSamplingIsConsistent) {
  const PlantParams<double> pp;
  // Jittered stamps: intervals uniform in [0.3, 2.6]·0.1 ms, so Advance splits some of them
  // into 2 or 3 equal sub-steps of at most max_step = 0.1 ms.
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> jitter(0.3e-4, 2.6e-4);
  SampledInput r;
  for (double t = 0.0; t < 1.5; t += jitter(rng)) {
    r.t.push_back(t);
    r.u.push_back(t < 0.7 ? 1.0 : -0.5);
  }
  const std::vector<PlantState<double>> x = Replay(pp, r, 1e-4);
  // The same sub-steps spelled out: each interval [t_k, t_k+1) split into the n_k equal parts
  // Advance uses, with u repeated. Identical arithmetic except the sub-step lengths, which
  // differ in the last bit (t_k + j·Δ/n − (t_k + (j−1)·Δ/n) vs Δ/n): relative 1e-16 per step.
  SampledInput fine;
  std::vector<std::size_t> index;
  for (std::size_t k = 0; k + 1 < r.t.size(); ++k) {
    const double d = r.t[k + 1] - r.t[k];
    const auto n = static_cast<std::size_t>(std::ceil(d / 1e-4 - 1e-9));
    index.push_back(fine.t.size());
    for (std::size_t j = 0; j < n; ++j) {
      fine.t.push_back(r.t[k] + static_cast<double>(j) * (d / static_cast<double>(n)));
      fine.u.push_back(r.u[k]);
    }
  }
  index.push_back(fine.t.size());
  fine.t.push_back(r.t.back());
  fine.u.push_back(r.u.back());
  const std::vector<PlantState<double>> xf = Replay(pp, fine, 1e-4);
  double max_diff = 0.0;
  for (std::size_t k = 0; k < r.t.size(); ++k)
    max_diff = std::max(max_diff, std::fabs(x[k].y - xf[index[k]].y));
  // ~15000 steps × 1e-16 relative on y ≲ 0.1 m = 1.5e-13 m if the rounding differences add up
  // coherently (they do not: measured 1e-15); allow 1e-12 m.
  EXPECT_LT(max_diff, 1e-12);
  // And against a 1 µs reference at the same stamps: the jittered run's error is that of a
  // second-order scheme at ≤ 0.1 ms sub-steps on a ±1 V-class profile, so at most the uniform
  // 0.1 ms run's 1e-8 m bound (measured 4 nm).
  const std::vector<PlantState<double>> ref = Replay(pp, r, 1e-6);
  double max_err = 0.0;
  for (std::size_t k = 0; k < r.t.size(); ++k) max_err = std::max(max_err, std::fabs(x[k].y - ref[k].y));
  std::printf("jittered stamps: %zu samples, consistency %.3e m, error vs 1 us reference %.3e m\n",
              r.t.size(), max_diff, max_err);
  EXPECT_LT(max_err, 1e-8);
  EXPECT_GT(max_err, 0.0);
}

TEST(Simulator, ZeroOrderHoldConvention) {
  const PlantParams<double> pp;
  SampledInput r = MakeRun(1e-4, 0.05, [](double t) { return std::sin(200 * t) + 0.5; });
  const std::vector<PlantState<double>> base = Replay(pp, r, 1e-4);
  ASSERT_EQ(base.size(), r.t.size());
  // The last u is never used: bit-identical states.
  SampledInput last = r;
  last.u.back() += 3.0;
  const std::vector<PlantState<double>> xl = Replay(pp, last, 1e-4);
  for (std::size_t k = 0; k < r.t.size(); ++k) {
    ASSERT_EQ(xl[k].y, base[k].y);
    ASSERT_EQ(xl[k].p, base[k].p);
  }
  // u_k acts on [t_k, t_k+1): rows ≤ k are unchanged, row k+1 on moves (pressure first).
  const std::size_t k0 = 200;
  SampledInput mid = r;
  mid.u[k0] += 0.1;
  const std::vector<PlantState<double>> xm = Replay(pp, mid, 1e-4);
  for (std::size_t k = 0; k <= k0; ++k) {
    ASSERT_EQ(xm[k].y, base[k].y) << k;
    ASSERT_EQ(xm[k].p, base[k].p) << k;
  }
  // One 0.1 ms step of a 0.1 V change moves p by K_air·0.1·(1 − e^(−dt/T_air)) = 5.2 Pa.
  EXPECT_NEAR(xm[k0 + 1].p - base[k0 + 1].p, pp.valve.K_air * 0.1 * -std::expm1(-1e-4 / pp.valve.T_air),
              1e-9);
  for (std::size_t k = k0 + 1; k < r.t.size(); ++k) EXPECT_NE(xm[k].y, base[k].y) << k;
}

TEST(Simulator, DivergenceIsReported) {
  // 5 V on a 1 µg stage: 166 N gives 1.7e8 m/s², past v_limit = 100 m/s within the first step.
  PlantParams<double> tiny;
  tiny.stage.m = 1e-9;
  tiny.valve.T_air = 0.0;
  SampledInput r = MakeRun(1e-4, 0.01, [](double) { return 5.0; });
  std::size_t observed = 0;
  const Simulator<double> sim{Plant<double>(tiny)};
  SimStatus s =
      sim.Replay(PlantState<double>{}, r.t, r.u, [&](std::size_t, const PlantState<double>&) { ++observed; });
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.sample, 1u);
  EXPECT_DOUBLE_EQ(s.t, r.t[1]);
  EXPECT_EQ(observed, 1u);  // the bad state is never handed to the observer
  EXPECT_NE(s.message.find("diverged"), std::string::npos) << s.message;

  // Non-finite state (Fs = Fc = 0: g = 0 and h_max = 0/0): NaN is caught, not propagated.
  PlantParams<double> nan_plant;
  nan_plant.friction.Fc = 0.0;
  nan_plant.friction.Fs = 0.0;
  SimStatus s2;
  const std::vector<PlantState<double>> xs = Replay(nan_plant, r, 1e-4, &s2);
  EXPECT_FALSE(s2.ok);
  EXPECT_GE(s2.sample, 1u);
  EXPECT_EQ(xs.size(), s2.sample);
  for (const PlantState<double>& x : xs) EXPECT_TRUE(std::isfinite(x.y) && std::isfinite(x.v));

  // Healthy run: ok, every sample observed.
  SimStatus s3;
  EXPECT_EQ(Replay(PlantParams<double>{}, r, 1e-4, &s3).size(), r.t.size());
  EXPECT_TRUE(s3.ok) << s3.message;
}

TEST(Simulator, BadTimeStampsAreReported) {
  SampledInput r = MakeRun(1e-4, 0.01, [](double) { return 1.0; });
  r.t[50] = r.t[49];  // repeated stamp
  SimStatus s;
  const std::vector<PlantState<double>> xs = Replay(PlantParams<double>{}, r, 1e-4, &s);
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.sample, 50u);
  EXPECT_EQ(xs.size(), 50u);
  EXPECT_NE(s.message.find("increas"), std::string::npos) << s.message;
  SampledInput bad_u = MakeRun(1e-4, 0.01, [](double) { return 1.0; });
  bad_u.u[10] = std::nan("");
  EXPECT_EQ(Replay(PlantParams<double>{}, bad_u, 1e-4, &s).size(), 11u);  // rows 0…10 are fine
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.sample, 10u);  // the row whose u is bad
  EXPECT_NE(s.message.find("u"), std::string::npos) << s.message;
  bad_u.u[10] = 1.0;
  bad_u.u.back() = std::nan("");  // the last u is never used
  EXPECT_EQ(Replay(PlantParams<double>{}, bad_u, 1e-4, &s).size(), bad_u.t.size());
  EXPECT_TRUE(s.ok) << s.message;
  SampledInput short_u = MakeRun(1e-4, 0.01, [](double) { return 1.0; });
  short_u.u.resize(10);
  EXPECT_TRUE(Replay(PlantParams<double>{}, short_u, 1e-4, &s).empty());
  EXPECT_FALSE(s.ok);
}

}  // namespace
}  // namespace pneutune
