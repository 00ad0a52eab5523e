// SPDX-License-Identifier: MIT
// The independent stage (RK4 at 10 µs, its own right-hand side) against pneutune's Simulator
// (exponential-midpoint scheme at 0.1 ms) replaying the same commands from the same state: on
// Table 2 and on two random plants of the generalization benchmark, for a ±1 V open-loop run and
// for closed-loop PD step logs. Three comparisons:
// - the independent stage at 10 µs vs 5 µs: its own error, which is what is left of RK4's
//   fourth order at the kinks of |v|^n and |v|^(2/3) where v crosses zero (measured ≤ 3e-12 m);
// - pneutune at 1 µs sub-steps vs the independent stage: pneutune's second-order error shrinks by
//   (1e-6/1e-4)² = 1e-4 to below a picometre, so what is left is any difference between the two
//   models (equations, conventions) plus the RK4 error above (measured ≤ 2.4e-12 m);
// - pneutune at its production 0.1 ms vs the independent stage: pneutune's integration error,
//   which its own simulator test bounds by 10 nm over a 3 s ±1 V run (measured here 5.7–6.9 nm
//   on the ±1 V runs, 0.3–1.8 nm on PD steps of 1–8 mm).
// Printed too: how far the literal hard τ_h0 switch at |v| < v_zero would move y against the
// smooth blend both implementations use (measured ≤ 2.6 nm: the convention does not matter at
// the 1 µm noise level).

#include "independent_stage.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "generalization_cases.h"
#include "pneutune/model/plant.h"
#include "pneutune/sim/simulator.h"

namespace pneutune::testing {
namespace {

// Largest |y − y_ref| over the samples of a run [m].
double MaxDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) d = std::max(d, std::abs(a[k] - b[k]));
  return a.size() == b.size() ? d : INFINITY;
}

// pneutune's Simulator replaying u over t from x0, with sub-steps of at most max_step [s].
std::vector<double> PneutuneReplay(const PlantParams<double>& p, const IndependentState& x0,
                                   const std::vector<double>& t, const std::vector<double>& u,
                                   double max_step) {
  SimOptions o;
  o.max_step = max_step;
  const Simulator<double> sim(Plant<double>(p), o);
  PlantState<double> x;
  x.y = x0.y;
  x.v = x0.v;
  x.p = x0.p;
  x.z = x0.z;
  x.h = x0.h;
  std::vector<double> y;
  const SimStatus s =
      sim.Replay(x, t, u, [&](std::size_t, const PlantState<double>& xs) { y.push_back(xs.y); });
  EXPECT_TRUE(s.ok) << s.message;
  return y;
}

std::vector<double> IndependentReplay(const PlantParams<double>& p, IndependentState x,
                                      const std::vector<double>& t, const std::vector<double>& u,
                                      IndependentStageOptions o = {}) {
  const IndependentStage stage(p, o);
  std::vector<double> y;
  for (std::size_t k = 0; k < t.size(); ++k) {
    y.push_back(x.y);
    if (k + 1 < t.size()) stage.Advance(x, u[k], t[k + 1] - t[k]);
  }
  return y;
}

struct ReplayCase {
  std::string name;
  PlantParams<double> p;
  IndependentState x0;
  std::vector<double> t, u;
};

// +1 V for 1 s, −1 V for 1 s, then 0 (from rest, valve empty): up to ~0.2 m/s, a reversal, a stop.
ReplayCase PlusMinusOne(const std::string& name, const PlantParams<double>& p) {
  ReplayCase r{name + " ±1 V", p, {}, {}, {}};
  for (int k = 0; k <= 30000; ++k) {
    r.t.push_back(k * 1e-4);
    r.u.push_back(k < 10000 ? 1.0 : (k < 20000 ? -1.0 : 0.0));
  }
  return r;
}

ReplayCase PdStep(const std::string& name, const GeneralizationCase& c, int log) {
  const PdStepRun run = PdStepLog(c.truth, c.specs[log]);
  return {name + " PD step " + std::to_string(1e3 * c.specs[log].step).substr(0, 5) + " mm", c.truth,
          run.x[0], run.log.t, run.log.u};
}

std::vector<ReplayCase> Runs() {
  const GeneralizationCase a = MakeGeneralizationCase(1, 0, false), b = MakeGeneralizationCase(2, 1, false);
  GeneralizationCase table2 = a;
  table2.truth = PlantParams<double>{};
  return {PlusMinusOne("Table 2", table2.truth), PdStep("Table 2", table2, 0), PdStep("Table 2", table2, 1),
          PlusMinusOne(a.Name(), a.truth),       PdStep(a.Name(), a, 0),       PdStep(a.Name(), a, 1),
          PlusMinusOne(b.Name(), b.truth),       PdStep(b.Name(), b, 0),       PdStep(b.Name(), b, 2)};
}

TEST(IndependentStage, AgreesWithPneutuneSimulator) {
  for (const ReplayCase& r : Runs()) {
    const std::vector<double> y_ind = IndependentReplay(r.p, r.x0, r.t, r.u);
    const std::vector<double> y_fine = PneutuneReplay(r.p, r.x0, r.t, r.u, 1e-6);
    const std::vector<double> y_prod = PneutuneReplay(r.p, r.x0, r.t, r.u, 1e-4);
    // The independent stage's own convergence: halving its step changes nothing visible.
    IndependentStageOptions half;
    half.sub_step = 5e-6;
    const std::vector<double> y_half = IndependentReplay(r.p, r.x0, r.t, r.u, half);
    IndependentStageOptions hard;
    hard.film_rest = FilmRestRule::kHardSwitch;
    const std::vector<double> y_hard = IndependentReplay(r.p, r.x0, r.t, r.u, hard);
    double travel = 0.0;
    for (double y : y_ind) travel = std::max(travel, std::abs(y - y_ind[0]));
    const double model = MaxDiff(y_fine, y_ind), prod = MaxDiff(y_prod, y_ind), self = MaxDiff(y_half, y_ind);
    std::printf(
        "%-24s travel %6.2f mm | max|y diff|: pneutune 1 us %.2e m, pneutune 0.1 ms %.2e m, RK4 10 vs 5 us "
        "%.2e m; hard rest switch instead of the blend %.2e m\n",
        r.name.c_str(), 1e3 * travel, model, prod, self, MaxDiff(y_hard, y_ind));
    // Bounds: 3× the largest measured own error; the model check 10× the RK4 error it contains
    // (still 50× below pneutune's production error, so a model difference cannot hide in it);
    // production: pneutune's documented 10 nm.
    EXPECT_LT(self, 1e-11) << r.name;
    EXPECT_LT(model, 3e-11) << r.name;
    EXPECT_LT(prod, 1e-8) << r.name;
  }
}

// The sensor model: LSB 0.76 µm over ±25 mm, saturating; the Gaussian deviates have unit
// variance and zero mean (10⁶ samples: standard errors 1e-3 on the mean, 1.4e-3 on the variance).
TEST(IndependentStage, SensorAndNoise) {
  const double lsb = 0.05 / 65536.0;
  EXPECT_DOUBLE_EQ(Quantize16(0.4 * lsb), 0.0);
  EXPECT_DOUBLE_EQ(Quantize16(0.6 * lsb), lsb);
  EXPECT_DOUBLE_EQ(Quantize16(1.0), 32767.0 * lsb);
  EXPECT_DOUBLE_EQ(Quantize16(-1.0), -0.025);
  SeededRandom rng(7);
  double sum = 0.0, sum2 = 0.0;
  const int n = 1000000;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Normal();
    sum += x;
    sum2 += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 5e-3);
  EXPECT_NEAR(sum2 / n, 1.0, 7e-3);
}

// A PD log starts at rest: the loop's rest point holds until the step (only the noise moves it,
// by far less than a micrometre), and the stage then reaches the step to within the PD's
// friction dead band Fs/(4·S_d·K_air·kp).
TEST(IndependentStage, PdLogStartsAtRestAndFollowsTheStep) {
  const GeneralizationCase c = MakeGeneralizationCase(1, 3, false);
  for (const PdStepSpec& s : c.specs) {
    const PdStepRun run = PdStepLog(c.truth, s);
    const auto k_step = static_cast<std::size_t>(std::ceil(s.t_step / s.dt));
    double drift = 0.0;
    for (std::size_t k = 0; k < k_step; ++k) drift = std::max(drift, std::abs(run.x[k].y - run.x[0].y));
    EXPECT_LT(drift, 1e-6) << s.name;
    const double band = c.truth.friction.Fs / (4.0 * c.truth.stage.S_d * c.truth.valve.K_air * s.gains.kp);
    EXPECT_NEAR(run.x.back().y, s.step + run.x[0].y, 1.5 * band + 1e-5) << s.name;
    std::printf(
        "%s: step %+.2f mm at %.2f s, kp %.0f V/m, kd %.2f V s/m, tf %.1f ms; drift before %.2e m, "
        "final error %.1f um (band %.1f um), max|u| %.2f V\n",
        s.name.c_str(), 1e3 * s.step, s.t_step, s.gains.kp, s.gains.kd, 1e3 * s.gains.tf, drift,
        1e6 * (run.x.back().y - s.step - run.x[0].y), 1e6 * band,
        *std::max_element(run.log.u.begin(), run.log.u.end(),
                          [](double x, double y) { return std::abs(x) < std::abs(y); }));
  }
}

}  // namespace
}  // namespace pneutune::testing
