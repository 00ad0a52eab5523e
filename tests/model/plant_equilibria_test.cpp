// SPDX-License-Identifier: MIT
// The force balance of eq. (13) in its forms (forward: v'; inverse: the pressure for a given v')
// and the equilibria built on it: rest (bristles carry the net force) and steady sliding.

#include "pneutune/model/plant_equilibria.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace pneutune {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

TEST(ForceBalance, PressureForInvertsTheAcceleration) {
  PlantParams<double> pp;
  pp.friction.T_inertia = 0.5;
  const Plant<double> plant(pp);
  for (double y : {-0.02, 0.0, 0.013}) {
    for (double a : {-3.0, 0.0, 0.7}) {
      for (double F : {-0.4, 0.0, 2.5}) {
        const double p = plant.PressureFor(y, a, F);
        // (m + T)·a + F + k·y: every term within 4·S_d·p's magnitude, a few ulp each.
        const double scale = std::abs(plant.Inertia() * a) + std::abs(F) + std::abs(pp.stage.k * y);
        EXPECT_NEAR(plant.Acceleration(plant.DriveForce(y, p), F), a, 8 * kEps * scale / plant.Inertia())
            << y << " " << a << " " << F;
        EXPECT_NEAR(plant.RequiredForce(y, a, F), plant.PistonForce(p), 4 * kEps * scale);
      }
    }
  }
  // With no motion and no friction it is the static pressure of the spring: k·y/(4·S_d).
  EXPECT_DOUBLE_EQ(plant.PressureFor(0.01, 0.0, 0.0), pp.stage.k * 0.01 / (4 * pp.stage.S_d));
}

TEST(Equilibria, RestStateHoldsTheStageBelowBreakaway) {
  const PlantParams<double> pp;
  const Plant<double> plant(pp);
  const double y0 = 2e-3;
  // A command whose piston force is 0.3 N short of the spring's: friction at rest takes it.
  const double p0 = plant.PressureFor(y0, 0.0, -0.3);
  const PlantState<double> x = RestState(plant, y0, p0);
  EXPECT_EQ(x.v, 0.0);
  EXPECT_EQ(x.h, 0.0);
  EXPECT_NEAR(pp.friction.sigma0 * x.z, -0.3, 1e-15);
  // v' = 0 up to the σ1·ż of the at-rest regularisation, |ż| = σ0·ε·|z|/g with ε = 1e-3·v_zero
  // and σ0|z| ≤ g: |σ1·ż| ≤ σ1·ε; and rounding of 4·S_d·p − k·y − σ0·z (a few ulp of 4·S_d·p).
  const double bound =
      (pp.friction.sigma1 * 1e-3 * pp.friction.v_zero + 8 * kEps * plant.PistonForce(p0)) / plant.Inertia();
  EXPECT_LE(std::abs(plant.Acceleration(x, p0)), bound);
}

TEST(Equilibria, RestStateBeyondBreakawayIsClampedAndAccelerates) {
  const PlantParams<double> pp;
  const Plant<double> plant(pp);
  const double p0 = plant.PressureFor(0.0, 0.0, 1.0);  // 1 N net push, Fs = 0.41 N
  const PlantState<double> x = RestState(plant, 0.0, p0);
  // Clamped at the break-away force g(v, h) at rest (|v| regularised to 1e-3·v_zero, h = 0): just
  // under Fs.
  const double g0 = plant.friction().G(plant.friction().AbsV(0.0), 0.0);
  EXPECT_NEAR(pp.friction.sigma0 * x.z, g0, 4 * kEps * g0);
  EXPECT_LE(g0, pp.friction.Fs);
  EXPECT_GT(plant.Acceleration(x, p0), 0.5 / plant.Inertia());  // (1 − 0.41) N at least, less σ1·ż
}

TEST(Equilibria, SlidingStateCarriesTheSteadyStribeckForce) {
  const PlantParams<double> pp;
  const Plant<double> plant(pp);
  for (double v : {-0.2, -1e-3, 2e-4, 0.05}) {
    const PlantState<double> x = SlidingState(plant, 0.0, v, 0.0);
    // At the bristles' fixed point ż = 0, so F_r = σ0·z + σ2·v = g(v, h_ss)·sign(v) + σ2·v.
    const double F = plant.friction().SteadyForce(v);
    EXPECT_NEAR(plant.friction().Force(x.friction(), v), F, 8 * kEps * std::abs(F)) << v;
    EXPECT_EQ(x.h, plant.friction().FilmSteadyState(plant.friction().AbsV(v))) << v;
  }
}

TEST(Equilibria, SettledPressureIsTheValveFixedPoint) {
  PlantParams<double> pp;
  pp.valve.u_bias = 0.03;
  const Plant<double> plant(pp);
  for (double u : {-7.0, -0.4, 0.0, 1.2, 9.0}) {  // beyond ±5 V the DAC clips
    const double p = plant.valve().SettledPressure(u);
    const ValveStep<double> s =
        plant.valve().Step(p, plant.valve().EffectiveInput(u), plant.valve().Coefficients(1e-3));
    EXPECT_NEAR(s.p_next, p, 4 * kEps * std::abs(p)) << u;
  }
  EXPECT_DOUBLE_EQ(plant.valve().SettledPressure(9.0), pp.valve.K_air * (5.0 + 0.03));
}

}  // namespace
}  // namespace pneutune
