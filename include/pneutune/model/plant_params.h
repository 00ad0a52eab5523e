// SPDX-License-Identifier: MIT
#pragma once
// Parameters of the pneumatic stage (paper eq. 13, Table 2). SI units throughout.
// A plain struct templated on the scalar so identification can carry ceres::Jet parameters
// through the same model code that tuning runs with double.

#include <array>
#include <cstddef>
#include <string_view>

namespace pneutune {

/// Stage (mass-spring) parameters.
template <typename T>
struct StageParams {
  T m = T(15.0);      ///< moving mass m [kg]
  T S_d = T(198e-6);  ///< piston area S_d [m^2] (force = 4·S_d·p)
  T k = T(0.01);      ///< spring constant k [N/m]
};

/// First-order servo valve: p' = (-p + K_air·u_eff)/T_air.
template <typename T>
struct ValveParams {
  T T_air = T(0.08);   ///< valve/chamber time constant T_air [s]; 0 = ideal actuator
  T K_air = T(4.2e4);  ///< static pressure gain K_air [Pa/V]
  T u_bias = T(0.0);   ///< valve null offset added after the clip [V]
  T u_min = T(-5.0);   ///< DAC lower limit on the commanded u [V]
  T u_max = T(5.0);    ///< DAC upper limit on the commanded u [V]
};

/// LuGre friction with lubricant-film dynamics (Yanada-type extension).
template <typename T>
struct FrictionParams {
  T sigma0 = T(1.5e4);   ///< bristle stiffness σ0 [N/m]
  T sigma1 = T(0.01);    ///< bristle damping σ1 [N·s/m]
  T sigma2 = T(174.0);   ///< viscous coefficient σ2 [N·s/m]
  T Fc = T(0.4);         ///< Coulomb force Fc [N]
  T Fs = T(0.41);        ///< static (breakaway) force Fs [N]
  T vs = T(0.01);        ///< Stribeck velocity vs [m/s]
  T n = T(0.5);          ///< Stribeck exponent n [-]
  T vb = T(0.005);       ///< film saturation velocity vb [m/s]
  T T_inertia = T(0.0);  ///< inertial friction term, the paper's T (file key "T"; multiplies v') [kg]
  T tau_hp = T(0.01);    ///< film time constant while thickening τ_hp [s]
  T tau_hn = T(0.2);     ///< film time constant while thinning τ_hn [s]
  T tau_h0 = T(20.0);    ///< film time constant at rest τ_h0 [s]
  T v_zero = T(1e-6);    ///< |v| below which the stage counts as at rest [m/s]
};

/// The whole plant: stage, valve, friction. Defaults are the paper's Table 2.
template <typename T>
struct PlantParams {
  StageParams<T> stage;
  ValveParams<T> valve;
  FrictionParams<T> friction;
};

/// Flat indexing of the 21 scalar parameters, in file order (stage, valve, friction).
/// Identification uses it to free a subset by name.
inline constexpr std::size_t kNumPlantParams = 21;

/// Group ("stage", "valve", "friction") and key of parameter i, as in the plant file.
struct PlantParamName {
  std::string_view group;
  std::string_view key;
};

inline constexpr std::array<PlantParamName, kNumPlantParams> kPlantParamNames = {{
    {"stage", "m"},         {"stage", "S_d"},       {"stage", "k"},         {"valve", "T_air"},
    {"valve", "K_air"},     {"valve", "u_bias"},    {"valve", "u_min"},     {"valve", "u_max"},
    {"friction", "sigma0"}, {"friction", "sigma1"}, {"friction", "sigma2"}, {"friction", "Fc"},
    {"friction", "Fs"},     {"friction", "vs"},     {"friction", "n"},      {"friction", "vb"},
    {"friction", "T"},      {"friction", "tau_hp"}, {"friction", "tau_hn"}, {"friction", "tau_h0"},
    {"friction", "v_zero"},
}};

/// Index of a parameter by key ("sigma0"), or kNumPlantParams if there is none.
inline constexpr std::size_t PlantParamIndex(std::string_view key) {
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    if (kPlantParamNames[i].key == key) return i;
  }
  return kNumPlantParams;
}

/// Mutable reference to parameter i (order of kPlantParamNames).
template <typename T>
T& PlantParamRef(PlantParams<T>& p, std::size_t i) {
  T* const fields[kNumPlantParams] = {
      &p.stage.m,         &p.stage.S_d,          &p.stage.k,         &p.valve.T_air,     &p.valve.K_air,
      &p.valve.u_bias,    &p.valve.u_min,        &p.valve.u_max,     &p.friction.sigma0, &p.friction.sigma1,
      &p.friction.sigma2, &p.friction.Fc,        &p.friction.Fs,     &p.friction.vs,     &p.friction.n,
      &p.friction.vb,     &p.friction.T_inertia, &p.friction.tau_hp, &p.friction.tau_hn, &p.friction.tau_h0,
      &p.friction.v_zero};
  return *fields[i];
}

template <typename T>
const T& PlantParamRef(const PlantParams<T>& p, std::size_t i) {
  return PlantParamRef(const_cast<PlantParams<T>&>(p), i);
}

/// Converts parameters to another scalar type (double → Jet with zero derivative, etc.).
template <typename To, typename From>
PlantParams<To> CastParams(const PlantParams<From>& from) {
  PlantParams<To> to;
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    PlantParamRef(to, i) = To(PlantParamRef(from, i));
  }
  return to;
}

}  // namespace pneutune
