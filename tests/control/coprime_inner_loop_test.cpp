// SPDX-License-Identifier: MIT
// The filtered right coprime factorization inner loop: with the plant equal to the model copy
// the closed loop from r* to y is the linear system of eq. (21) (y = y_n), the valve is inverted
// for the sampled hold (second order in dt, not the first-order differenced law), saturation
// keeps the model copy on what the plant can do (anti-windup), and T_LPF = 0 is the
// unfiltered factorization.

#include "pneutune/control/coprime_inner_loop.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "pneutune/model/plant.h"
#include "pneutune/sim/simulator.h"

namespace pneutune {
namespace {

std::string FormatE(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", x);
  return buf;
}

struct InnerRun {
  std::vector<double> t, y, y_n, u, u_demand;
  double max_dev = 0.0;  // max |y − y_n| [m]
  bool saturated = false;
};

// Closes only the inner loop: w = g_d·(r*(t_k) − y_k + y_n,k), u_k = D(w_k), true y (no noise).
InnerRun RunInner(const PlantParams<double>& plant_p, const PlantParams<double>& model,
                  const CoprimeOptions& opt, double dt, double duration,
                  const std::function<double(double)>& r_star) {
  const CoprimeInnerLoop<double> inner(model, opt, dt);
  SimOptions so;
  so.max_step = dt;  // one plant step per sample, so the convergence test sees one dt
  const Simulator<double> sim(Plant<double>(plant_p), so);
  PlantState<double> x;
  InnerLoopState<double> s = inner.Rest(0.0);
  StepCoefficients<double> cache;
  InnerRun run;
  const auto n = static_cast<std::size_t>(std::llround(duration / dt));
  for (std::size_t k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt;
    run.t.push_back(t);
    run.y.push_back(x.y);
    run.y_n.push_back(s.x);
    run.max_dev = std::max(run.max_dev, std::abs(x.y - s.x));
    const InnerLoopOutput<double> out = inner.Step(s, inner.W(r_star(t), x.y, s));
    run.u.push_back(out.u);
    run.u_demand.push_back(out.u_demand);
    run.saturated = run.saturated || out.saturated;
    EXPECT_TRUE(sim.Advance(x, out.u, dt, cache));
  }
  return run;
}

// r*(t) for the accuracy runs: a positive and a negative pulse with smooth edges. With
// g_d = 100 a 0.5 mm r* drives the nominal stage at g_d·r*/a1 ≈ 3.4 mm/s, moves it ~0.5 mm and
// needs |u| ≈ 1.8 V at its edges, inside ±5 V.
double PulseRStar(double t) {
  auto edge = [](double x) { return x <= 0.0 ? 0.0 : (x >= 1.0 ? 1.0 : x * x * (3.0 - 2.0 * x)); };
  return 5e-4 * (edge((t - 0.1) / 0.02) - edge((t - 0.3) / 0.02)) -
         5e-4 * (edge((t - 0.5) / 0.02) - edge((t - 0.7) / 0.02));
}

// Eq. (21) integrated independently (RK4, 20 sub-steps per sample, r* held over each sample):
// w̃' = (−w̃ + g_d·r*)/T_LPF, ÿ = −a1·ẏ − a2·y + w̃.
std::vector<double> Eq21(const PlantParams<double>& p, const CoprimeOptions& opt, double dt,
                         std::size_t samples, const std::function<double(double)>& r_star) {
  const double a1 = opt.f_s / p.stage.m, a2 = p.stage.k / p.stage.m;
  double wf = 0.0, y = 0.0, v = 0.0;
  std::vector<double> ys;
  const int sub = 20;
  const double h = dt / sub;
  for (std::size_t k = 0; k < samples; ++k) {
    ys.push_back(y);
    const double in = opt.g_d * r_star(static_cast<double>(k) * dt);
    auto f = [&](double wf_, double y_, double v_, double& dwf, double& dy, double& dv) {
      dwf = (-wf_ + in) / opt.T_LPF;
      dy = v_;
      dv = -a1 * v_ - a2 * y_ + wf_;
    };
    for (int i = 0; i < sub; ++i) {
      double k1w, k1y, k1v, k2w, k2y, k2v, k3w, k3y, k3v, k4w, k4y, k4v;
      f(wf, y, v, k1w, k1y, k1v);
      f(wf + 0.5 * h * k1w, y + 0.5 * h * k1y, v + 0.5 * h * k1v, k2w, k2y, k2v);
      f(wf + 0.5 * h * k2w, y + 0.5 * h * k2y, v + 0.5 * h * k2v, k3w, k3y, k3v);
      f(wf + h * k3w, y + h * k3y, v + h * k3v, k4w, k4y, k4v);
      wf += h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w);
      y += h / 6 * (k1y + 2 * k2y + 2 * k3y + k4y);
      v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
  }
  return ys;
}

TEST(CoprimeInnerLoop, PerfectModelFollowsEq21) {
  const PlantParams<double> p;  // Table 2; the copy's friction is the plant's
  const CoprimeOptions opt;     // g_d = 100, f_s = 218, T_LPF = 0.01
  const double dt = 1e-4;
  const InnerRun run = RunInner(p, p, opt, dt, 1.0, PulseRStar);
  ASSERT_FALSE(run.saturated);
  const double stroke = *std::max_element(run.y.begin(), run.y.end());
  EXPECT_GT(stroke, 4e-4);  // the pulse really moves the stage through stiction and Stribeck
  // y − y_n: the sampled valve inverse makes p(t_k) = p_ref(t_k) exactly; what is left is the
  // intra-sample shape of p (exponential vs p_ref) and the plant's own second-order step, both
  // O(dt²). 10 nm = 1e-5 of the stroke, two orders below the 1 µm LVDT noise; the differenced
  // continuous law leaves ~12 µm here (the half-sample hold delay), so the bound separates the two by 1000×.
  EXPECT_LT(run.max_dev, 10e-9) << "max |y - y_n| = " << run.max_dev;
  RecordProperty("max_abs_y_minus_yn_m", FormatE(run.max_dev));
  // The same loop against eq. (21) solved independently: y_n is its exact ZOH solution driven by
  // w_k = g_d·r*_k + g_d·(y_n,k − y_k), so the two differ by the response to g_d·(y_n − y)
  // (≤ 100·10 nm·s⁻² for < 1 s through a damper a1 = 14.5 1/s: < 1e-7/14.5 m ≈ 7 nm) plus the
  // plant's y − y_n: 20 nm.
  const std::vector<double> ref = Eq21(p, opt, dt, run.y.size(), PulseRStar);
  double max_err = 0.0;
  for (std::size_t k = 0; k < ref.size(); ++k) max_err = std::max(max_err, std::abs(run.y[k] - ref[k]));
  EXPECT_LT(max_err, 20e-9) << "max |y - y_eq21| = " << max_err;
  RecordProperty("max_abs_y_minus_eq21_m", FormatE(max_err));
}

TEST(CoprimeInnerLoop, SampledValveInverseIsSecondOrder) {
  // Halving dt must cut y − y_n by ~4 (second order). A first-order inverse (differencing the
  // continuous u = (T_air·ṗ_ref + p_ref)/K_air) would only halve it; 3 leaves room for the
  // higher-order terms at these step sizes.
  const PlantParams<double> p;
  const CoprimeOptions opt;
  const double e1 = RunInner(p, p, opt, 1e-4, 1.0, PulseRStar).max_dev;
  const double e2 = RunInner(p, p, opt, 5e-5, 1.0, PulseRStar).max_dev;
  EXPECT_GT(e1 / e2, 3.0) << "dt = 0.1 ms: " << e1 << " m, dt = 0.05 ms: " << e2 << " m";
  RecordProperty("ratio", std::to_string(e1 / e2));
}

TEST(CoprimeInnerLoop, SaturationKeepsModelCopyOnWhatThePlantDoes) {
  // r* = 50 mm asks for a nominal acceleration g_d·r* = 5 m/s², i.e. ≈ 3.6 V/(m/s²)·5 = 18 V at
  // the step and a top speed g_d·r*/a1 = 0.34 m/s that needs more than 5 V: the DAC clips.
  const PlantParams<double> p;
  CoprimeOptions opt;
  auto big = [](double t) { return t >= 0.1 ? 5e-2 : 0.0; };
  const InnerRun aw = RunInner(p, p, opt, 1e-4, 0.6, big);
  ASSERT_TRUE(aw.saturated);
  // The DAC limit is reached, and exactly (the clip, not the law, bounds u).
  EXPECT_EQ(*std::max_element(aw.u.begin(), aw.u.end()), 5.0);
  // With anti-windup the copy is advanced with the w_eff whose D(w_eff) is the clipped u and its
  // pressure follows the clipped u: P∘D = N still holds, to the same O(dt²) residue as above
  // (the Newton solve for w_eff stops at 1e-12 V). Allow 10× the unsaturated bound for the
  // larger speeds (0.3 m/s).
  EXPECT_LT(aw.max_dev, 100e-9) << "max |y - y_n| with anti-windup = " << aw.max_dev;
  // Without it the copy runs on a demand the plant never got: y − y_n grows to centimetres.
  opt.anti_windup = false;
  const InnerRun naive = RunInner(p, p, opt, 1e-4, 0.6, big);
  EXPECT_GT(naive.max_dev, 1e-2) << "max |y - y_n| without anti-windup = " << naive.max_dev;
  RecordProperty("anti_windup_max_dev_m", FormatE(aw.max_dev));
  RecordProperty("naive_max_dev_m", FormatE(naive.max_dev));
}

TEST(CoprimeInnerLoop, SaturatedDemandGivesExactlyTheLimit) {
  const PlantParams<double> p;
  const CoprimeInnerLoop<double> inner(p, CoprimeOptions{}, 1e-4);
  InnerLoopState<double> s = inner.Rest(0.0);
  const InnerLoopOutput<double> out = inner.Step(s, 10.0);  // 10 m/s² → ~36 V demanded
  EXPECT_TRUE(out.saturated);
  EXPECT_GT(out.u_demand, 30.0);
  EXPECT_EQ(out.u, 5.0);
  EXPECT_LT(out.w_applied, 10.0);
  // The copy's pressure is what 5 V gives through the valve over one sample.
  const ServoValve<double> valve(p.valve);
  EXPECT_DOUBLE_EQ(s.p, valve.Step(0.0, 5.0, valve.Coefficients(1e-4)).p_next);
  // ... and the re-advanced nominal state needs that pressure: the Newton residual is < 1e-12 V
  // (5e-11 Pa), but ReferencePressure evaluates ż at the step end from the bristle ODE while the
  // copy uses the exponential update's ż (λ frozen at the midpoint); the two differ only through
  // σ1·Δż/(4·S_d). One sample after rest the nominal speed is < 1e-4 m/s, so Δż < 1e-4 m/s and
  // the difference < 0.01·1e-4/7.9e-4 ≈ 1.3e-3 Pa... in practice far less: tolerance 1e-3 Pa.
  const double xdd = -inner.a1() * s.xd - inner.a2() * s.x + s.w_f;
  EXPECT_NEAR(inner.ReferencePressure(s.x, s.xd, xdd, s.friction), s.p, 1e-3);
}

TEST(CoprimeInnerLoop, JetDerivativeOfDMatchesFiniteDifferences) {
  // D is written once on T: ∂u/∂w through the filter, the nominal model, the friction copy and
  // the valve inverse, by ceres::Jet vs a central difference (δ = 1e-6 m/s²; u is affine in w up
  // to the friction copy's ~1e-3 share, so truncation is negligible; rounding ~1e-16·u/δ).
  using J = ceres::Jet<double, 1>;
  const PlantParams<double> p;
  const CoprimeInnerLoop<double> d(p, CoprimeOptions{}, 1e-4);
  const CoprimeInnerLoop<J> dj(CastParams<J>(p), CoprimeOptions{}, 1e-4);
  // A state in motion (after 200 samples of w = 0.3 m/s²), then one more sample.
  InnerLoopState<double> s = d.Rest(0.0);
  for (int k = 0; k < 200; ++k) d.Step(s, 0.3);
  InnerLoopState<J> sj;
  sj.w_f = J(s.w_f);
  sj.x = J(s.x);
  sj.xd = J(s.xd);
  sj.friction = {J(s.friction.z), J(s.friction.h)};
  sj.p = J(s.p);
  const J u = dj.Step(sj, J(0.3, 0)).u;
  auto u_at = [&](double w) {
    InnerLoopState<double> c = s;
    return d.Step(c, w).u;
  };
  EXPECT_EQ(u.a, u_at(0.3));
  EXPECT_NEAR(u.v[0], (u_at(0.3 + 1e-6) - u_at(0.3 - 1e-6)) / 2e-6, 1e-6 * std::abs(u.v[0]));
}

TEST(CoprimeInnerLoop, NanDemandCommandsNothingAndStaysFinite) {
  const PlantParams<double> p;
  const CoprimeInnerLoop<double> inner(p, CoprimeOptions{}, 1e-4);
  InnerLoopState<double> s = inner.Rest(0.0);
  const InnerLoopOutput<double> out = inner.Step(s, std::nan(""));
  EXPECT_EQ(out.u, 0.0);
  EXPECT_TRUE(std::isfinite(s.x) && std::isfinite(s.xd) && std::isfinite(s.p) && std::isfinite(s.w_f));
}

TEST(CoprimeInnerLoop, UnfilteredFactorizationTracksApproximately) {
  // T_LPF = 0: ẍ_n jumps with w at every sample and the valve cannot follow a jump of p_ref, so
  // y − y_n is no longer O(dt²) but stays bounded by the one-sample pressure lag: a jump Δp of
  // p_ref misses for at most one sample, Δy ≲ 4·S_d·Δp·dt²/m. With the smooth pulse (Δw per
  // sample ≲ g_d·Δr* ≈ 100·5e-4/200 = 2.5e-4 m/s², Δp ≈ 0.24 Pa) that is far below 1 nm per
  // sample; accumulated over the 1e4 samples of the run it stays < 1 µm.
  const PlantParams<double> p;
  CoprimeOptions opt;
  opt.T_LPF = 0.0;
  const InnerRun run = RunInner(p, p, opt, 1e-4, 1.0, [](double t) { return 0.04 * PulseRStar(t); });
  EXPECT_FALSE(run.saturated);
  EXPECT_LT(run.max_dev, 1e-6) << run.max_dev;
  const double stroke = *std::max_element(run.y.begin(), run.y.end());
  EXPECT_GT(stroke, 1e-5);
}

}  // namespace
}  // namespace pneutune
