// SPDX-License-Identifier: MIT
// First-order servo valve (paper eq. 13): exact zero-order-hold update, clip and bias.

#include "pneutune/model/servo_valve.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>

namespace pneutune {
namespace {

TEST(ServoValve, StepResponseReaches63PercentAtTair) {
  const ValveParams<double> p;  // T_air = 0.08 s, K_air = 4.2e4 Pa/V
  const ServoValve<double> valve(p);
  const double u = 1.5;
  for (double dt : {1e-4, 1e-3, 0.08}) {
    const ValveCoefficients<double> c = valve.Coefficients(dt);
    double pr = 0.0;
    const int n = static_cast<int>(std::lround(p.T_air / dt));
    for (int i = 0; i < n; ++i) pr = valve.Step(pr, valve.EffectiveInput(u), c).p_next;
    // The update is the exact lag solution, so p(T_air) = K_air·u·(1 − e^−1) = 63.2 % for any
    // dt; only rounding remains (n ≤ 800 multiply-adds of ~1e-16 relative each: < 1e-13).
    EXPECT_NEAR(pr / (p.K_air * u), 1.0 - std::exp(-1.0), 1e-13) << "dt = " << dt;
    EXPECT_NEAR(pr / (p.K_air * u), 0.632, 1e-3);
  }
}

TEST(ServoValve, MeanPressureIsTheExactStepAverage) {
  const ValveParams<double> p;
  const ServoValve<double> valve(p);
  const double p0 = -3e4, u = 2.0, dt = 0.01;
  const ValveStep<double> st = valve.Step(p0, valve.EffectiveInput(u), valve.Coefficients(dt));
  // ∫0^dt [p_ss + (p0 − p_ss)e^(−t/T)] dt / dt = p_ss + (p0 − p_ss)(1 − e^(−dt/T))·T/dt.
  const double p_ss = p.K_air * u;
  const double a = dt / p.T_air;
  // Rounding: 1 − e^(−a) in the reference loses ~log2(1/a) = 3 bits, so 1e-14 of |p0 − p_ss|.
  EXPECT_NEAR(st.p_next, p_ss + (p0 - p_ss) * std::exp(-a), 1e-14 * std::fabs(p0 - p_ss));
  EXPECT_NEAR(st.p_mean, p_ss + (p0 - p_ss) * (1 - std::exp(-a)) / a, 1e-14 * std::fabs(p0 - p_ss));
  // Short step (dt/T_air < 1e-2: series branch): mean → the trapezoid value to O(a²/12).
  const double dts = 1e-5;
  const ValveStep<double> sh = valve.Step(p0, valve.EffectiveInput(u), valve.Coefficients(dts));
  EXPECT_NEAR(sh.p_mean, 0.5 * (p0 + sh.p_next), std::fabs(p0 - p_ss) * std::pow(dts / p.T_air, 2));
  EXPECT_NEAR(sh.p_next, p_ss + (p0 - p_ss) * std::exp(-dts / p.T_air), 1e-14 * std::fabs(p0 - p_ss));
}

TEST(ServoValve, IdealValveFollowsInputImmediately) {
  ValveParams<double> p;
  p.T_air = 0.0;
  p.u_bias = 0.02;
  const ServoValve<double> valve(p);
  const ValveCoefficients<double> c = valve.Coefficients(1e-4);
  EXPECT_TRUE(c.ideal);
  const ValveStep<double> st = valve.Step(123.0, valve.EffectiveInput(1.0), c);
  EXPECT_DOUBLE_EQ(st.p_next, p.K_air * (1.0 + 0.02));
  EXPECT_DOUBLE_EQ(st.p_mean, p.K_air * (1.0 + 0.02));
}

TEST(ServoValve, ClipThenBias) {
  ValveParams<double> p;
  p.u_min = -4.0;
  p.u_max = 3.0;
  p.u_bias = 0.25;
  const ServoValve<double> valve(p);
  EXPECT_DOUBLE_EQ(valve.EffectiveInput(7.0), 3.25);    // clipped to u_max, then biased
  EXPECT_DOUBLE_EQ(valve.EffectiveInput(-9.0), -3.75);  // clipped to u_min, then biased
  EXPECT_DOUBLE_EQ(valve.EffectiveInput(2.9), 3.15);    // not clipped: the bias may exceed u_max
  EXPECT_DOUBLE_EQ(valve.EffectiveInput(3.0), 3.25);
  EXPECT_DOUBLE_EQ(valve.EffectiveInput(0.0), 0.25);
  const ValveStep<double> st = valve.Step(0.0, valve.EffectiveInput(100.0), valve.Coefficients(1.0));
  EXPECT_NEAR(st.p_next, p.K_air * 3.25 * (1 - std::exp(-1.0 / p.T_air)), 1e-9);
}

TEST(ServoValve, JetDerivativeOfCoefficients) {
  using Jet = ceres::Jet<double, 1>;
  ValveParams<Jet> p;
  p.T_air = Jet(0.08, 0);
  const ServoValve<Jet> valve(p);
  // d/dT e^(−dt/T) = e^(−dt/T)·dt/T² and dφ/dT for φ = (1 − e^(−a))/a, a = dt/T, on both branches
  // of the lag averages (a < 1e-2: series; above: expm1). Both are accurate to ~1e-16 relative.
  for (double dt : {1e-4, 1e-2}) {
    const ValveCoefficients<Jet> c = valve.Coefficients(dt);
    const double T = 0.08, a = dt / T, e = std::exp(-a);
    EXPECT_NEAR(c.decay.a, e, 1e-15);
    EXPECT_NEAR(c.decay.v[0], e * dt / (T * T), 1e-13 * e * dt / (T * T)) << dt;
    const double dphi_da = (e * a - (1 - e)) / (a * a);
    const double dphi_dT = dphi_da * (-dt / (T * T));
    EXPECT_NEAR(c.mean.v[0], dphi_dT, 1e-9 * std::fabs(dphi_dT)) << dt;
  }
}

}  // namespace
}  // namespace pneutune
