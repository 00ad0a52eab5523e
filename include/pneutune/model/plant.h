// SPDX-License-Identifier: MIT
#pragma once
// The pneumatic positioning stage of paper eq. (13): stage mass + servo valve + LuGre-film friction.

#include <cmath>

#include "pneutune/model/lugre_film_friction.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/model/servo_valve.h"

namespace pneutune {

/// State x = [y, v, p, z, h] (SI: m, m/s, Pa, m, -). Default: at rest, film fully squeezed.
template <typename T>
struct PlantState {
  T y = T(0.0);  ///< position [m]
  T v = T(0.0);  ///< velocity [m/s]
  T p = T(0.0);  ///< differential chamber pressure [Pa]
  T z = T(0.0);  ///< bristle deflection [m]
  T h = T(0.0);  ///< non-dimensional lubricant film thickness [-]

  FrictionState<T> friction() const { return {z, h}; }
};

/// The plant model: const parameters and the right-hand side pieces; no state, no time.
template <typename T>
class Plant {
 public:
  explicit Plant(const PlantParams<T>& p)
      : p_(p),
        friction_(p.friction),
        valve_(p.valve),
        four_S_d_(T(4.0) * p.stage.S_d),
        inertia_(p.stage.m + p.friction.T_inertia),
        inv_inertia_(T(1.0) / inertia_) {}

  const PlantParams<T>& params() const { return p_; }
  const LuGreFilmFriction<T>& friction() const { return friction_; }
  const ServoValve<T>& valve() const { return valve_; }

  /// Piston force 4·S_d·p [N].
  T PistonForce(const T& p) const { return four_S_d_ * p; }

  /// Effective inertia m + T [kg] (T multiplies v' in F_r, eq. 13).
  const T& Inertia() const { return inertia_; }

  /// 1/(m + T) [1/kg], computed once.
  const T& InverseInertia() const { return inv_inertia_; }

  /// 4·S_d [m²], the divisor of PressureFor.
  const T& FourSd() const { return four_S_d_; }

  // The force balance of eq. (13), (m + T)·v' = 4·S_d·p − k·y − F_r, and nothing else in the
  // project writes it: the integrator, the inner loop's model copy (D), the inverse-model residual
  // and the equilibria (plant_equilibria.h) all call these.

  /// Every force of the balance but friction, 4·S_d·p − k·y [N].
  T DriveForce(const T& y, const T& p) const { return PistonForce(p) - p_.stage.k * y; }

  /// v' = (drive − F_r)/(m + T) [m/s²] from DriveForce and the friction force F_r [N].
  T Acceleration(const T& drive, const T& friction_force) const {
    return (drive - friction_force) * inv_inertia_;
  }

  /// v' at state x with pressure p [m/s²], friction F_r(z, h, v) at x.
  T Acceleration(const PlantState<T>& x, const T& p) const {
    return Acceleration(DriveForce(x.y, p), friction_.Force(x.friction(), x.v));
  }

  /// The piston force the balance needs for v' = a at position y against friction F_r:
  /// (m + T)·a + F_r + k·y [N].
  T RequiredForce(const T& y, const T& a, const T& friction_force) const {
    return inertia_ * a + friction_force + p_.stage.k * y;
  }

  /// The balance solved for the pressure, RequiredForce/(4·S_d) [Pa]: the inverse model D of the
  /// coprime factorization (eq. 16) and, with a = 0 and no friction, the static pressure that
  /// holds the spring at y.
  T PressureFor(const T& y, const T& a, const T& friction_force) const {
    return RequiredForce(y, a, friction_force) / four_S_d_;
  }

 private:
  PlantParams<T> p_;
  LuGreFilmFriction<T> friction_;
  ServoValve<T> valve_;
  T four_S_d_;     // 4·S_d [m²]
  T inertia_;      // m + T [kg]
  T inv_inertia_;  // 1/(m + T) [1/kg]
};

}  // namespace pneutune
