// SPDX-License-Identifier: MIT
#pragma once
// The one check of what eq. (13) can run with. The plant-file reader turns a problem into an
// error naming the file and key; the robust-tuning sampler redraws a plant that has one.

#include <string>

#include "pneutune/model/plant_params.h"

namespace pneutune {

/// The first impossible parameter: its key as in a plant file ("friction.Fs"), what was
/// expected, and the value. key empty = a plant eq. (13) can run with.
struct PlantProblem {
  std::string key;
  std::string expected;  ///< e.g. "a number > 0", "a number >= Fc (0.5)"
  double got = 0.0;
  bool ok() const { return key.empty(); }
};

/// Largest plausible pressure difference across the piston [Pa]: 10 times a pneumatic supply
/// pressure (1.6 MPa), so that K_air·max|u_eff| at a full command stays within it.
inline constexpr double kMaxPressureSpan = 1.6e7;

/// Every parameter finite; m, S_d, K_air, σ0, Fs, vs, n, vb, τ_hp, τ_hn, τ_h0, v_zero > 0;
/// k, T_air, σ1, σ2, Fc, T ≥ 0; u_max > u_min; Fs ≥ Fc (g(v, h) and the film's K_f need it).
/// Fc = 0 (no Coulomb level) and T_air = 0 (an ideal valve) are allowed. Plausibility: the
/// valve's null u = −u_bias within [u_min, u_max]; K_air·max(|u_min + u_bias|, |u_max + u_bias|)
/// <= kMaxPressureSpan.
PlantProblem CheckPlant(const PlantParams<double>& p);

}  // namespace pneutune
