// SPDX-License-Identifier: MIT
// The plant of paper eq. (13) as a whole: right-hand side, presliding stiffness σ0 below
// breakaway, and the terminal velocity of a constant command.

#include "pneutune/model/plant.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

#include "pneutune/sim/simulator.h"

namespace pneutune {
namespace {

// h_ss(|v|) and g(v, h) from eq. (13), written without the model's code.
double ClosedFormHss(const FrictionParams<double>& p, double v) {
  const double K_f = (1.0 - p.Fc / p.Fs) * std::pow(p.vb, -2.0 / 3.0);
  return K_f * std::pow(std::min(std::fabs(v), p.vb), 2.0 / 3.0);
}
double ClosedFormG(const FrictionParams<double>& p, double v, double h) {
  return p.Fc + ((1.0 - h) * p.Fs - p.Fc) * std::exp(-std::pow(std::fabs(v) / p.vs, p.n));
}
double ClosedFormG(const FrictionParams<double>& p, double v) {
  return ClosedFormG(p, v, ClosedFormHss(p, v));
}

TEST(Plant, AccelerationIsEquation13) {
  PlantParams<double> pp;
  pp.friction.T_inertia = 0.5;
  const Plant<double> plant(pp);
  const PlantState<double> x{0.01, 0.1, 0.0, 2e-5, 0.02};
  const double p = 1.5e4;
  const FrictionParams<double>& f = pp.friction;
  const double abs_v = std::sqrt(x.v * x.v + std::pow(1e-3 * f.v_zero, 2));
  const double g = f.Fc + ((1 - x.h) * f.Fs - f.Fc) * std::exp(-std::pow(abs_v / f.vs, f.n));
  const double F_r = f.sigma0 * x.z + f.sigma1 * (x.v - f.sigma0 * abs_v * x.z / g) + f.sigma2 * x.v;
  const double expected = (4 * pp.stage.S_d * p - pp.stage.k * x.y - F_r) / (pp.stage.m + 0.5);
  EXPECT_DOUBLE_EQ(plant.PistonForce(p), 4 * 198e-6 * p);
  EXPECT_DOUBLE_EQ(plant.Inertia(), 15.5);
  // A few ulp of the largest force (4·S_d·p ≈ 12 N) over the inertia.
  EXPECT_NEAR(plant.Acceleration(x, p), expected, 1e-14 * 12 / 15.5);
}

// Holds the piston force F from rest (ideal valve: p = K_air·u at once) for `duration`; stores
// the state at `t_mark` in *mark.
PlantState<double> HoldForce(const PlantParams<double>& pp, double F, double duration, double t_mark = 0.0,
                             PlantState<double>* mark = nullptr) {
  const Plant<double> plant(pp);
  const Simulator<double> sim(plant);
  const double u = F / (4 * pp.stage.S_d * pp.valve.K_air);
  PlantState<double> x;
  StepCoefficients<double> cache;
  const int n = static_cast<int>(std::lround(duration / 1e-4));
  const int k_mark = static_cast<int>(std::lround(t_mark / 1e-4));
  for (int k = 0; k < n; ++k) {
    if (mark != nullptr && k == k_mark) *mark = x;
    EXPECT_TRUE(sim.Advance(x, u, 1e-4, cache));
  }
  return x;
}

TEST(Plant, SmallForceGivesPreslidingStiffnessSigma0) {
  for (double T_air : {0.0, 0.08}) {
    PlantParams<double> pp;
    pp.valve.T_air = T_air;
    const FrictionParams<double>& f = pp.friction;
    const double F = 1e-3 * f.Fc;
    const PlantState<double> x = HoldForce(pp, F, 3.0);
    // At rest the bristles carry the load: σ0·z = F − k·y − σ2·v (ż = 0). The residual
    // oscillation decays as e^(−σ2·t/2m) (e^−17 after 3 s), far below 1e-6 of F.
    EXPECT_NEAR(f.sigma0 * x.z + f.sigma2 * x.v + pp.stage.k * x.y, F, 1e-6 * F);
    // Displacement: y − z = ∫σ0|v|z/g dt ≥ 0 (the LuGre slip). z ≤ 2F/σ0 (overshoot ≤ 100 %)
    // and ∫|v| ≤ (1 + 2·Σ 0.56^k)·F/σ0 = 3.55·F/σ0 for the ζ = σ2/(2√(σ0 m)) = 0.18
    // oscillation, so y·σ0/F − 1 ≤ 7.1·F/g ≤ 7.5·F/Fc = 0.75 %: stiffness σ0 within that.
    const double ratio = x.y * f.sigma0 / F;
    EXPECT_GE(ratio, 1.0 - 1e-6) << "T_air = " << T_air;
    EXPECT_LE(ratio, 1.0 + 7.5 * F / f.Fc) << "T_air = " << T_air;
  }
}

TEST(Plant, HalfCoulombForceSticks) {
  PlantParams<double> pp;  // Table 2 valve lag: the force ramps in with T_air = 0.08 s
  const FrictionParams<double>& f = pp.friction;
  const double F = 0.5 * f.Fc;
  PlantState<double> mark;
  const PlantState<double> x = HoldForce(pp, F, 3.0, 2.5, &mark);
  // Stuck: the only motion left is the creep of the |v|_ε smoothing. ż = 0 needs
  // v = σ0·z·|v|_ε/g = ρ·√(v² + ε²), ρ = σ0·z/g ≈ F/g ≤ F/Fc = 0.5: v = ε·ρ/√(1 − ρ²) ≤ 0.58·ε.
  // The presliding ring-down (ζ·ω = σ2/2m = 5.8 1/s) is down e^−17 (~1e-12 m/s) after 3 s.
  const double eps = 1e-3 * f.v_zero;
  const double rho = F / f.Fc;
  const double v_creep = eps * rho / std::sqrt(1 - rho * rho);
  EXPECT_LT(std::fabs(x.v), v_creep + 1e-11);
  EXPECT_GT(std::fabs(x.v), 0.5 * v_creep);  // the creep is there: the smoothing is what we think
  // Over the last 0.5 s: creep plus the ring-down left at 2.5 s (e^−14.5 of ~10 µm: 5e-12 m).
  EXPECT_LT(std::fabs(x.y - mark.y), v_creep * 0.5 + 2e-11);
  EXPECT_NEAR(f.sigma0 * x.z + f.sigma2 * x.v + pp.stage.k * x.y, F,
              F * std::exp(-f.sigma2 * 3.0 / (2 * 15)));
  // The LuGre presliding slip (drift while the bristles oscillate under load) makes y larger
  // than F/σ0 (1.53·F/σ0 here, 1.31–1.39 for one monotone loading): tens of µm, not the
  // metres a sliding stage would travel (it cannot: F < Fc leaves no steady sliding).
  EXPECT_GT(x.y, F / f.sigma0);
  EXPECT_LT(x.y, 3.0 * F / f.sigma0);
}

// The quasi-steady sliding state under constant u: v_T solving
//   4·S_d·K_air·(u + u_bias) − k·y − m·v̇ = σ2·v + sign(v)·g(v, h),
// the spring slowly eating force as y grows: v̇ = −k·v/(σ2 + dg/dv) (8e-4 N of m·v̇ at 5 V), and
// the film lagging its falling steady state by h − h_ss = −τ_hn·dh_ss/dt (9e-8 at 0.02 V).
struct SlidingState {
  double v, h;
};
SlidingState TerminalVelocity(const PlantParams<double>& pp, double u, double y) {
  const FrictionParams<double>& f = pp.friction;
  const double F_u = 4 * pp.stage.S_d * pp.valve.K_air * (u + pp.valve.u_bias);
  double v = 0.0, v_dot = 0.0, h_lag = 0.0;
  for (int iter = 0; iter < 4; ++iter) {
    const double F = F_u - pp.stage.k * y - pp.stage.m * v_dot;
    double lo = -10.0, hi = 10.0;  // σ2·v + sign(v)·g is increasing in v for Table 2
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      const double g = ClosedFormG(f, mid, ClosedFormHss(f, mid) + h_lag);
      (f.sigma2 * mid + std::copysign(g, mid) < F ? lo : hi) = mid;
    }
    v = 0.5 * (lo + hi);
    const double dv = 1e-7 * std::fabs(v);
    const double dg_dv =
        (std::copysign(ClosedFormG(f, v + dv), v) - std::copysign(ClosedFormG(f, v - dv), v)) / (2 * dv);
    v_dot = -pp.stage.k * v / (f.sigma2 + dg_dv);
    const double dhss_dt = (ClosedFormHss(f, v + v_dot * 1e-3) - ClosedFormHss(f, v - v_dot * 1e-3)) / 2e-3;
    h_lag = -f.tau_hn * dhss_dt;  // |v| falls, so the film thins (τ_hn)
  }
  return {v, ClosedFormHss(f, v) + h_lag};
}

TEST(Plant, ConstantInputReachesTerminalVelocity) {
  PlantParams<double> pp;
  pp.valve.u_bias = 1e-3;
  const Plant<double> plant(pp);
  const Simulator<double> sim(plant);
  // 0.02 V: Stribeck regime below vb (1.5 mm/s); 0.5 V, −1 V; 5 V: top speed 0.95 m/s.
  for (double u : {0.02, 0.5, -1.0, 5.0}) {
    PlantState<double> x;
    StepCoefficients<double> cache;
    for (int k = 0; k < 30000; ++k) ASSERT_TRUE(sim.Advance(x, u, 1e-4, cache));
    const SlidingState ss = TerminalVelocity(pp, u, x.y);
    // Transients (m/σ2 = 0.086 s, T_air = 0.08 s) are down e^−35 after 3 s, and at constant v
    // the step's fixed point is the exact equilibrium. What remains: the next term of the
    // slow-drift expansion, (m·k/σ2²)·m|v̇|/σ2 = 2.3e-11 m/s at 5 V, the film's second-order
    // lag at 0.02 V (1.5e-11 m/s, 3e-11 of h), and the integrator's O(dt²) on the drift (1e-12
    // m/s, from runs at 0.1/0.05/0.025 ms): 4e-11 m/s and 1e-10 of h.
    EXPECT_NEAR(x.v, ss.v, 4e-11) << "u = " << u;
    EXPECT_NEAR(x.h, ss.h, 1e-10) << "u = " << u;
  }
}

TEST(Plant, JetAccelerationFiniteAtRest) {
  using Jet = ceres::Jet<double, kNumPlantParams>;
  PlantParams<Jet> pp = CastParams<Jet>(PlantParams<double>{});
  for (std::size_t i = 0; i < kNumPlantParams; ++i) PlantParamRef(pp, i).v[i] = 1.0;
  const Plant<Jet> plant(pp);
  const PlantState<Jet> x;  // y = v = p = z = h = 0
  const Jet a = plant.Acceleration(x, Jet(1e3));
  EXPECT_TRUE(std::isfinite(a.a));
  for (std::size_t i = 0; i < kNumPlantParams; ++i) EXPECT_TRUE(std::isfinite(a.v[i])) << i;
  // ∂a/∂S_d = 4·p/m at rest (no friction force yet: z = v = 0).
  EXPECT_NEAR(a.v[1], 4 * 1e3 / 15.0, 1e-12);
}

}  // namespace
}  // namespace pneutune
