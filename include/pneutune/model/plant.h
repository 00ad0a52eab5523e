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
        inv_inertia_(T(1.0) / (p.stage.m + p.friction.T_inertia)) {}

  const PlantParams<T>& params() const { return p_; }
  const LuGreFilmFriction<T>& friction() const { return friction_; }
  const ServoValve<T>& valve() const { return valve_; }

  /// Piston force 4·S_d·p [N].
  T PistonForce(const T& p) const { return four_S_d_ * p; }

  /// Effective inertia m + T [kg] (T multiplies v' in F_r, eq. 13).
  T Inertia() const { return p_.stage.m + p_.friction.T_inertia; }

  /// 1/(m + T) [1/kg], computed once.
  const T& InverseInertia() const { return inv_inertia_; }

  /// v' at state x with pressure p: ((4·S_d·p − k·y − F_r)/(m + T)) [m/s²].
  T Acceleration(const PlantState<T>& x, const T& p) const {
    return (PistonForce(p) - p_.stage.k * x.y - friction_.Force(x.friction(), x.v)) * inv_inertia_;
  }

 private:
  PlantParams<T> p_;
  LuGreFilmFriction<T> friction_;
  ServoValve<T> valve_;
  T four_S_d_;     // 4·S_d [m²]
  T inv_inertia_;  // 1/(m + T) [1/kg]
};

}  // namespace pneutune
