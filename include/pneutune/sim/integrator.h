// SPDX-License-Identifier: MIT
#pragma once
// One time step of the plant with the input held (zero-order hold).
//
// Scheme ("exponential midpoint"): the valve and the film are linear first-order lags and are
// advanced exactly; the bristle ODE z' = v − (σ0|v|/g)·z is advanced exactly at the midpoint
// velocity v_m (predicted by a half Euler step), which removes the bristle stiffness
// (σ0|v|/g ≈ 3e4 1/s near top speed) from the stability limit; position and velocity use the
// step means of the forces (trapezoid / midpoint), so the scheme is second order overall.
// Explicit Euler at 0.1 ms errs by µm and plain RK4 diverges above 0.74 m/s (measured on Table 2).
//
// Measured (tests/sim/simulator_test.cpp, Table 2, ±1 V run over 3 s): error 6.9 nm at 0.1 ms,
// ×4 per halving of the step (order 2.00 with the reversal and the stop included); stable at
// 1 ms and 0.95 m/s (3 µm).

#include "pneutune/model/plant.h"

// GCC stops inlining Eigen's kernels into the Jet operators of a function this large once the
// translation unit's inlining budget is spent (Jet<double,14> replay, ns per step without →
// with flattening: 815 → 353 at -O3 -DNDEBUG, 545 → 360 at -O2). Flattening the step makes the
// Jet speed independent of what else the including file instantiates; it costs ~20 % more
// compile time in optimised builds. Not at -O0 (pointless) nor under AddressSanitizer (where
// flattening the instrumented Jet code takes GCC tens of minutes).
#if (defined(__GNUC__) || defined(__clang__)) && defined(__OPTIMIZE__) && !defined(__SANITIZE_ADDRESS__)
#define PNEUTUNE_FLATTEN [[gnu::flatten]]
#else
#define PNEUTUNE_FLATTEN
#endif

namespace pneutune {

/// Constants of one step length, so a run with a fixed period computes them once.
template <typename T>
struct StepCoefficients {
  double dt = 0.0;
  ValveCoefficients<T> valve;
  FrictionStepCoefficients<T> friction;
};

template <typename T>
StepCoefficients<T> MakeStepCoefficients(const Plant<T>& plant, double dt) {
  return {dt, plant.valve().Coefficients(dt), plant.friction().Coefficients(dt)};
}

/// Advances x by c.dt with the commanded voltage u held [V]. Never throws; a non-finite
/// result is left for the caller (the simulator) to detect and report.
///
/// The predictor needs the start acceleration only to O(dt). Its one g-dependent term,
/// σ1·σ0|v|z/g, is therefore evaluated with g at (v_g, h), v_g being the half-step velocity
/// without that term; v_g and the corrected midpoint velocity v_m differ by
/// dt/2·σ1·σ0|v|z/(g·(m+T)) (~1e-8 relative), so the velocity terms (|v|^n, e^(−s), h_ss) are
/// computed once, at v_g, and carried to v_m by a Taylor step (TermsNear, exact to rounding).
template <typename T>
PNEUTUNE_FLATTEN PlantState<T> ExponentialMidpointStep(const Plant<T>& plant, const PlantState<T>& x,
                                                       const T& u, const StepCoefficients<T>& c) {
  const double dt = c.dt;
  const LuGreFilmFriction<T>& friction = plant.friction();
  const FrictionParams<T>& fp = friction.params();
  const T u_eff = plant.valve().EffectiveInput(u);
  const ValveStep<T> valve = plant.valve().Step(x.p, u_eff, c.valve);
  // Forces that do not depend on friction: 4·S_d·p̄ − k·ȳ with the step means p̄ (exact) and
  // ȳ = y + v·dt/2 (the mean of y to O(dt²), enough for a second-order step).
  const T drive = plant.DriveForce(x.y + x.v * (0.5 * dt), valve.p_mean);

  // Predictor: v at mid-step from the start acceleration, friction σ0·z + σ1·ż + σ2·v with
  // ż = v − σ0|v|z/g split into its g-free part and the bristle-relaxation term.
  const T half_dt_over_m = plant.InverseInertia() * (0.5 * dt);
  const T v_g = x.v + (drive - fp.sigma0 * x.z - (fp.sigma1 + fp.sigma2) * x.v) * half_dt_over_m;
  const VelocityTerms<T> at_v_g = friction.Terms(friction.AbsV(v_g));
  const T relax = fp.sigma1 * fp.sigma0 * friction.AbsV(x.v) * x.z / friction.G(at_v_g, x.h);
  const T v_mid = v_g + relax * half_dt_over_m;

  const FrictionStep<T> fr =
      friction.Step(x.friction(), v_mid, friction.TermsNear(at_v_g, friction.AbsV(v_mid)), c.friction);
  const T accel = plant.Acceleration(drive, fr.force_avg);

  PlantState<T> next;
  next.v = x.v + accel * dt;
  next.y = x.y + (x.v + next.v) * (0.5 * dt);
  next.p = valve.p_next;
  next.z = fr.next.z;
  next.h = fr.next.h;
  return next;
}

}  // namespace pneutune
