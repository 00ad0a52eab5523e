// SPDX-License-Identifier: MIT
#pragma once
// First-order servo valve (paper eq. 13): T_air·p' = −p + K_air·u_eff.

#include <cmath>

#include "pneutune/model/plant_params.h"
#include "pneutune/model/scalar.h"

namespace pneutune {

/// Per-step constants of the exact valve update for a step dt (cached by the simulator).
template <typename T>
struct ValveCoefficients {
  bool ideal = false;  ///< T_air = 0: p follows K_air·u_eff without lag
  T decay = T(0.0);    ///< e^(−dt/T_air)
  T mean = T(0.0);     ///< φ(dt/T_air) = (1 − e^(−dt/T_air))·T_air/dt
};

template <typename T>
struct ValveStep {
  T p_next;  ///< pressure at the end of the step [Pa]
  T p_mean;  ///< mean pressure over the step [Pa]
};

template <typename T>
class ServoValve {
 public:
  explicit ServoValve(const ValveParams<T>& p) : p_(p) {}
  const ValveParams<T>& params() const { return p_; }

  /// What the valve sees: clip(u, u_min, u_max) + u_bias [V].
  T EffectiveInput(const T& u) const {
    T uc = u;
    if (uc < p_.u_min) uc = p_.u_min;
    if (uc > p_.u_max) uc = p_.u_max;
    return uc + p_.u_bias;
  }

  /// The pressure the valve settles to with u held, K_air·u_eff(u) [Pa] (p' = 0 in eq. 13).
  T SettledPressure(const T& u) const { return p_.K_air * EffectiveInput(u); }

  ValveCoefficients<T> Coefficients(double dt) const {
    ValveCoefficients<T> c;
    if (ValueOf(p_.T_air) <= 0.0) {
      c.ideal = true;
      return c;
    }
    T phi, psi;
    const T x = T(dt) / p_.T_air;
    LagAverages(x, phi, psi);
    c.mean = phi;
    c.decay = T(1.0) - x * phi;
    return c;
  }

  /// Exact update over a step with u_eff held (zero-order hold).
  ValveStep<T> Step(const T& p, const T& u_eff, const ValveCoefficients<T>& c) const {
    const T p_ss = p_.K_air * u_eff;
    if (c.ideal) return {p_ss, p_ss};
    return {p_ss + (p - p_ss) * c.decay, p_ss + (p - p_ss) * c.mean};
  }

 private:
  ValveParams<T> p_;
};

}  // namespace pneutune
