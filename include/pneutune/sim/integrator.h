#pragma once
// One time step of the plant with the input held (zero-order hold).
//
// Scheme ("exponential midpoint"): the valve and the film are linear first-order lags and are
// advanced exactly; the bristle ODE z' = v − (σ0|v|/g)·z is advanced exactly at the midpoint
// velocity v_m (predicted by a half Euler step), which removes the bristle stiffness
// (σ0|v|/g ≈ 3e4 1/s near top speed) from the stability limit; position and velocity use the
// step means of the forces (trapezoid / midpoint), so the scheme is second order overall.
// Explicit Euler at 0.1 ms errs by µm and plain RK4 diverges above 0.74 m/s (SPEC §1).

#include "pneutune/model/plant.h"

namespace pneutune {

/// Constants of one step length, so a run with a fixed period computes them once.
template <typename T>
struct StepCoefficients {
  double dt = 0.0;
  ValveCoefficients<T> valve;
};

template <typename T>
StepCoefficients<T> MakeStepCoefficients(const Plant<T>& plant, double dt) {
  return {dt, plant.valve().Coefficients(dt)};
}

/// Advances x by c.dt with the commanded voltage u held [V]. Never throws; a non-finite
/// result is left for the caller (the simulator) to detect and report.
template <typename T>
PlantState<T> ExponentialMidpointStep(const Plant<T>& plant, const PlantState<T>& x, const T& u,
                                      const StepCoefficients<T>& c) {
  const double dt = c.dt;
  const T u_eff = plant.valve().EffectiveInput(u);
  const ValveStep<T> valve = plant.valve().Step(x.p, u_eff, c.valve);

  // Predictor: v at mid-step from the acceleration at the start (first order suffices).
  const T v_mid = x.v + T(0.5 * dt) * plant.Acceleration(x, valve.p_mean);

  const FrictionStep<T> fr = plant.friction().Step(x.friction(), v_mid, dt);
  const auto& st = plant.params().stage;
  const T y_mean = x.y + T(0.5 * dt) * x.v;
  const T accel = (plant.PistonForce(valve.p_mean) - st.k * y_mean - fr.force_avg) / plant.Inertia();

  PlantState<T> next;
  next.v = x.v + T(dt) * accel;
  next.y = x.y + T(0.5 * dt) * (x.v + next.v);
  next.p = valve.p_next;
  next.z = fr.next.z;
  next.h = fr.next.h;
  return next;
}

}  // namespace pneutune
