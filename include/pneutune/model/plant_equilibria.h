// SPDX-License-Identifier: MIT
#pragma once
// Equilibria of eq. (13) that a log or a run starts from: the stage at rest (bristles carrying
// the net force, film squeezed) and in steady sliding (bristles and film at their fixed points
// for the velocity). The forces come from Plant's force balance.

#include "pneutune/model/plant.h"

namespace pneutune {

/// At rest at y0 with chamber pressure p0: v = 0, film squeezed (h = 0), and the bristles
/// carrying the net force, z = clamp(4·S_d·p0 − k·y0, ±g(0, 0))/σ0 (clamped at the break-away
/// force: beyond it the stage would not be at rest). p0 = ServoValve::SettledPressure(u_0) is a
/// settled valve, p0 = 0 a cold start.
template <typename T>
PlantState<T> RestState(const Plant<T>& plant, const T& y0, const T& p0) {
  PlantState<T> x;
  x.y = y0;
  x.v = T(0.0);
  x.p = p0;
  x.h = T(0.0);
  T force = plant.DriveForce(y0, p0);
  const T f_max = plant.friction().G(plant.friction().AbsV(T(0.0)), T(0.0));
  if (force > f_max) force = f_max;
  if (force < -f_max) force = -f_max;
  x.z = force / plant.params().friction.sigma0;
  return x;
}

/// In steady sliding at v0 (≠ 0) from y0 with pressure p0: film and bristles at their fixed
/// points, h = h_ss(|v0|), z = v0·g(|v0|, h)/(σ0·|v0|) (ż = v − σ0|v|z/g = 0).
template <typename T>
PlantState<T> SlidingState(const Plant<T>& plant, const T& y0, const T& v0, const T& p0) {
  const auto& fr = plant.friction();
  PlantState<T> x;
  x.y = y0;
  x.v = v0;
  x.p = p0;
  const T av = fr.AbsV(v0);
  x.h = fr.FilmSteadyState(av);
  x.z = v0 * fr.G(av, x.h) / (plant.params().friction.sigma0 * av);
  return x;
}

}  // namespace pneutune
