// SPDX-License-Identifier: MIT
// LuGre friction with lubricant film (paper eq. 13): Stribeck curve in steady sliding, film time
// constants, the exactness of the frozen-velocity step, and finite Jet derivatives at rest.

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "pneutune/model/lugre_film_friction.h"

namespace pneutune {
namespace {

using Friction = LuGreFilmFriction<double>;

// The Stribeck curve with the film at steady state, written from eq. (13) without the model's code:
// F = σ2·v + sign(v)·[Fc + ((1 − h_ss)·Fs − Fc)·exp(−(|v|/vs)^n)],
// h_ss = K_f·|v|^(2/3) (|v| ≤ vb), K_f·vb^(2/3) otherwise, K_f = (1 − Fc/Fs)·vb^(−2/3).
double ClosedFormSteadyForce(const FrictionParams<double>& p, double v) {
  const double a = std::fabs(v);
  const double K_f = (1.0 - p.Fc / p.Fs) * std::pow(p.vb, -2.0 / 3.0);
  const double h_ss = a <= p.vb ? K_f * std::pow(a, 2.0 / 3.0) : K_f * std::pow(p.vb, 2.0 / 3.0);
  const double g = p.Fc + ((1.0 - h_ss) * p.Fs - p.Fc) * std::exp(-std::pow(a / p.vs, p.n));
  return p.sigma2 * v + std::copysign(g, v);
}

// Drives Step at a constant velocity from z = h = 0 for `duration` seconds.
FrictionStep<double> SlideAt(const Friction& f, double v, double dt, double duration) {
  FrictionState<double> s;
  FrictionStep<double> out{s, 0.0};
  const int n = static_cast<int>(std::ceil(duration / dt));
  for (int i = 0; i < n; ++i) {
    out = f.Step(s, v, dt);
    s = out.next;
  }
  return out;
}

TEST(LuGreFilmFriction, SteadySlidingGivesStribeckCurve) {
  const FrictionParams<double> p;  // Table 2: vb = 5 mm/s < vs = 10 mm/s
  const Friction f(p);
  const double eps = f.abs_eps();
  // Below vb (film still thickening with speed), between vb and vs, above vs; both signs.
  for (double speed : {1e-4, 2e-3, 4.5e-3, 7e-3, 0.03, 0.5}) {
    for (double sign : {1.0, -1.0}) {
      const double v = sign * speed;
      // Slowest relaxations: bristles at σ0|v|/g (3.7 1/s at 0.1 mm/s), film at 1/τ_hp. 40 of the
      // slowest time constants leave e^−40 ≈ 4e-18 of the initial transient.
      const double t_relax = std::max(p.Fs / (p.sigma0 * speed), std::max(p.tau_hp, p.tau_hn));
      const FrictionStep<double> st = SlideAt(f, v, 1e-3, 40.0 * t_relax);
      const double expected = ClosedFormSteadyForce(p, v);
      // The step is the exact solution at frozen v, so its fixed point is the exact steady state;
      // the model differs from the closed form only through |v|_ε = √(v² + ε²): relative
      // (ε/v)²/2 on sign(v) and on |v| (|v|·dg/d|v| ≤ Fs here), plus ~1e-13 relative rounding.
      const double tol = p.Fs * (eps / speed) * (eps / speed) + 1e-13 * (std::fabs(expected) + p.Fs);
      EXPECT_NEAR(st.force_avg, expected, tol) << "v = " << v;
      EXPECT_NEAR(f.SteadyForce(v), expected, tol) << "v = " << v;
      // Steady bristle deflection σ0·z = g·sign(v) (ż = 0).
      EXPECT_NEAR(p.sigma0 * st.next.z, expected - p.sigma2 * v, tol) << "v = " << v;
    }
  }
}

TEST(LuGreFilmFriction, StribeckLandmarks) {
  const FrictionParams<double> p;
  const Friction f(p);
  // Above vb the film is at h_max = 1 − Fc/Fs, so (1 − h)·Fs = Fc and g = Fc exactly, whatever
  // the Stribeck factor: only rounding of 1 − (1 − Fc/Fs) remains (a few ulp of Fs).
  auto g_steady = [&f](double v) { return f.G(f.AbsV(v), f.FilmSteadyState(f.AbsV(v))); };
  for (double v : {0.006, 0.02, 0.9, -0.9}) EXPECT_NEAR(g_steady(v), p.Fc, 4e-16) << v;
  // Breakaway: at rest the film is gone and exp(−(|v|/vs)^n) → 1, so g → Fs. The model's |v|
  // never drops below ε = 1e-9 m/s: (ε/vs)^0.5 = 3.2e-4 of Fs − Fc and h_ss(ε)·Fs ≈ 3.4e-7 N
  // keep g0 3.5e-6 N below Fs. Exactly: the closed form at |v| = ε (rounding only).
  const double eps = f.abs_eps();
  const double g0 = f.G(f.AbsV(0.0), f.FilmSteadyState(f.AbsV(0.0)));
  EXPECT_NEAR(g0, ClosedFormSteadyForce(p, eps) - p.sigma2 * eps, 1e-15);
  EXPECT_NEAR(g0, p.Fs, 4e-6);
  // The Stribeck dip: steady friction falls strictly from Fs toward Fc below vb (film thickening
  // and exp(−(|v|/vs)^n) both lower it) and equals Fc above vb.
  double prev = p.Fs + 1e-12;
  for (double v = 1e-6; v < p.vb; v *= 1.5) {
    const double g = g_steady(v);
    EXPECT_LT(g, prev) << v;
    EXPECT_GT(g, p.Fc) << v;
    prev = g;
  }
}

TEST(LuGreFilmFriction, ForceIsBristleForcePlusViscous) {
  const FrictionParams<double> p;
  const Friction f(p);
  const FrictionState<double> s{1.2e-5, 0.013};
  const double v = -0.004;
  const double abs_v = std::sqrt(v * v + f.abs_eps() * f.abs_eps());
  const double g = p.Fc + ((1 - s.h) * p.Fs - p.Fc) * std::exp(-std::pow(abs_v / p.vs, p.n));
  const double zdot = v - p.sigma0 * abs_v * s.z / g;  // eq. (13)
  // Same arithmetic in another order: a few ulp of the largest term (σ2·v ≈ 0.7 N).
  EXPECT_NEAR(f.Force(s, v), p.sigma0 * s.z + p.sigma1 * zdot + p.sigma2 * v, 1e-14);
  EXPECT_NEAR(f.G(abs_v, s.h), g, 1e-15);
}

// Film relaxation: h − h_ss decays as e^(−t/τ) at frozen v; returns the measured τ.
double MeasuredFilmTau(const Friction& f, double v, double h0, double dt, double duration) {
  FrictionState<double> s{0.0, h0};
  const int n = static_cast<int>(std::lround(duration / dt));
  for (int i = 0; i < n; ++i) s = f.Step(s, v, dt).next;
  const double h_ss = f.FilmSteadyState(f.AbsV(v));
  return n * dt / std::log((h0 - h_ss) / (s.h - h_ss));
}

TEST(LuGreFilmFriction, FilmTimeConstants) {
  const FrictionParams<double> p;
  const Friction f(p);
  const double h_max = 1.0 - p.Fc / p.Fs;
  // Each step multiplies h − h_ss by e^(−dt/τ) exactly (rounded), so after n steps the measured τ
  // carries ~n·1e-16 relative error on the gap over ln(gap ratio) ≈ 2: 1e-10 is generous.
  // Thickening (h < h_ss, moving, above vb so h_ss = h_max): τ_hp.
  EXPECT_NEAR(MeasuredFilmTau(f, 0.02, 0.0, 1e-4, 2 * p.tau_hp), p.tau_hp, 1e-10 * p.tau_hp);
  EXPECT_NEAR(MeasuredFilmTau(f, -0.02, 0.0, 1e-4, 2 * p.tau_hp), p.tau_hp, 1e-10 * p.tau_hp);
  // Thinning (h > h_ss, moving below vb): τ_hn.
  EXPECT_NEAR(MeasuredFilmTau(f, 0.002, h_max, 1e-3, 2 * p.tau_hn), p.tau_hn, 1e-10 * p.tau_hn);
  EXPECT_NEAR(MeasuredFilmTau(f, -0.002, h_max, 1e-3, 2 * p.tau_hn), p.tau_hn, 1e-10 * p.tau_hn);
  // At rest (v = 0 exactly): τ_h0, the film squeezed out slowly toward h_ss(ε) ≈ 1e-6.
  EXPECT_NEAR(MeasuredFilmTau(f, 0.0, h_max, 1e-2, 2 * p.tau_h0), p.tau_h0, 1e-10 * p.tau_h0);
  // One long step equals many short ones (the film update is exact at frozen v): here after one
  // τ_hp the gap is e^−1 of the initial one to rounding.
  const FrictionState<double> one = f.Step({0.0, 0.0}, 0.02, p.tau_hp).next;
  EXPECT_NEAR(one.h, h_max * (1.0 - std::exp(-1.0)), 1e-16);
}

TEST(LuGreFilmFriction, FilmRateSwitchesAtVZero) {
  const FrictionParams<double> p;
  const Friction f(p);
  const double h_ss = 0.01;
  // Exactly at rest: 1/τ_h0; well above v_zero: the moving branch picked by sign(h_ss − h).
  EXPECT_DOUBLE_EQ(f.FilmRate(0.0, 0.02, h_ss), 1.0 / p.tau_h0);
  EXPECT_DOUBLE_EQ(f.FilmRate(20 * p.v_zero, 0.005, h_ss), 1.0 / p.tau_hp);
  EXPECT_DOUBLE_EQ(f.FilmRate(-20 * p.v_zero, 0.02, h_ss), 1.0 / p.tau_hn);
  EXPECT_DOUBLE_EQ(f.FilmRate(0.5, h_ss, h_ss), 1.0 / p.tau_hp);  // h = h_ss counts as thickening
  // v_zero is the rest threshold: the blend is geometric with its midpoint at |v| = v_zero, so
  // the rate there is √(1/τ_h0 · 1/τ_hn) (to rounding of exp/log), below it nearer rest, above it
  // nearer motion. Monotone in |v| in between.
  const double mid = std::sqrt(1.0 / (p.tau_h0 * p.tau_hn));
  EXPECT_NEAR(f.FilmRate(p.v_zero, 0.02, h_ss), mid, 1e-13 * mid);
  EXPECT_NEAR(f.FilmRate(-p.v_zero, 0.02, h_ss), mid, 1e-13 * mid);
  double prev = 1.0 / p.tau_h0;
  for (double v = 0.05 * p.v_zero; v < 8 * p.v_zero; v *= 1.2) {
    const double r = f.FilmRate(v, 0.02, h_ss);
    EXPECT_GT(r, prev) << v;
    EXPECT_LE(r, 1.0 / p.tau_hn * (1 + 1e-15)) << v;
    prev = r;
  }
  EXPECT_LT(f.FilmRate(0.5 * p.v_zero, 0.02, h_ss), mid);
  EXPECT_GT(f.FilmRate(2.0 * p.v_zero, 0.02, h_ss), mid);
}

TEST(LuGreFilmFriction, FrozenVelocityStepIsExact) {
  const FrictionParams<double> p;
  const Friction f(p);
  for (double v : {0.05, -0.001}) {
    // With h at h_ss the film does not move, g is constant, and the bristle ODE is linear with
    // constant coefficients: one step of 10 ms must equal 100 steps of 0.1 ms, and its mean
    // force the average of theirs, to rounding (~100 operations of 1e-16 relative).
    const FrictionState<double> s0{-1e-5, f.FilmSteadyState(f.AbsV(v))};
    const FrictionStep<double> big = f.Step(s0, v, 1e-2);
    FrictionState<double> s = s0;
    double force_sum = 0.0;
    for (int i = 0; i < 100; ++i) {
      const FrictionStep<double> st = f.Step(s, v, 1e-4);
      force_sum += st.force_avg;
      s = st.next;
    }
    EXPECT_NEAR(big.next.z, s.z, 1e-13 * std::fabs(s0.z)) << v;
    EXPECT_NEAR(big.next.h, s.h, 1e-15) << v;
    EXPECT_NEAR(big.force_avg, force_sum / 100, 1e-13 * (p.Fs + p.sigma2 * std::fabs(v))) << v;
    // A short step (q = σ0|v|dt/g < 1e-2: series branch of the lag averages) gives the force
    // at mid-step to first order: F(0) + (σ0·ż + σ1·z̈)·dt/2, z̈ = −λ·ż, λ = σ0|v|/g. The next
    // term is (σ0·λ² + σ1·λ³)·|ż|·dt²/6 (2e-9 N at 5 cm/s); allow twice that plus rounding.
    const double dt = 1e-7;
    const double lambda = p.sigma0 * f.AbsV(v) / f.G(f.AbsV(v), s0.h);
    const double zdot = v - lambda * s0.z;
    const FrictionStep<double> tiny = f.Step(s0, v, dt);
    const double tol_short =
        2 * (p.sigma0 + p.sigma1 * lambda) * lambda * lambda * std::fabs(zdot) * dt * dt / 6;
    EXPECT_NEAR(tiny.force_avg, f.Force(s0, v) + (p.sigma0 - p.sigma1 * lambda) * zdot * dt / 2,
                tol_short + 1e-14)
        << v;
  }
}

TEST(LuGreFilmFriction, JetDerivativesFiniteAtRest) {
  using Jet = ceres::Jet<double, 13>;
  FrictionParams<Jet> p;
  Jet* fields[] = {&p.sigma0, &p.sigma1,    &p.sigma2, &p.Fc,     &p.Fs,     &p.vs,    &p.n,
                   &p.vb,     &p.T_inertia, &p.tau_hp, &p.tau_hn, &p.tau_h0, &p.v_zero};
  for (int i = 0; i < 13; ++i) fields[i]->v[i] = 1.0;
  const LuGreFilmFriction<Jet> f(p);
  const Jet v(0.0);  // exactly at rest, z = h = 0: |v|, |v|^(2/3), (|v|/vs)^n all have a kink here
  const FrictionState<Jet> s;
  const Jet abs_v = f.AbsV(v);
  const Jet values[] = {abs_v,
                        f.G(abs_v, s.h),
                        f.FilmSteadyState(abs_v),
                        f.FilmRate(v, s.h, f.FilmSteadyState(abs_v)),
                        f.Force(s, v),
                        f.SteadyForce(v),
                        f.Step(s, v, 1e-4).force_avg,
                        f.Step(s, v, 1e-4).next.z,
                        f.Step(s, v, 1e-4).next.h};
  for (const Jet& x : values) {
    EXPECT_TRUE(std::isfinite(x.a));
    for (int i = 0; i < 13; ++i) EXPECT_TRUE(std::isfinite(x.v[i])) << "derivative " << i;
  }
  // ∂g/∂Fs at rest: g = Fc + (Fs − Fc)·exp(−(ε/vs)^n) → exp(−(ε/vs)^n) = 0.99968 (h = 0).
  EXPECT_NEAR(values[1].v[4], std::exp(-std::sqrt(1e-9 / 0.01)), 1e-12);
}

}  // namespace
}  // namespace pneutune
