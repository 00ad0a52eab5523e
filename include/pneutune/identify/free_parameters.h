// SPDX-License-Identifier: MIT
#pragma once
// The free set of an identification: which plant parameters the fit moves, how each is scaled
// for the solver, and its bounds. The solver works on θ, one unitless coordinate per free
// parameter, centred on a reference value (θ = 0 there):
//   positive parameters (m, T_air, K_air, σ0, σ2, Fc, vs, ...): value = ref·exp(θ)
//   (log-parameterization: one unit of θ is one e-fold whatever the magnitude, so parameters
//   spanning 1e-2 … 1e4 give Jacobian columns of comparable size);
//   signed or possibly-zero parameters (u_bias, ΔF, k, σ1, T): value = ref + scale·θ.
// Fs is never a coordinate: the fit carries ΔF = Fs − Fc ≥ 0 (eq. 13 needs Fs ≥ Fc), so Fs ≥ Fc holds at
// every trial point, and a *fixed* Fs means a fixed ΔF (Fs follows Fc). "--free Fs" frees ΔF;
// "dF" is accepted as a synonym.

#include <cmath>
#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "pneutune/model/plant_params.h"

namespace pneutune {

/// Index used for ΔF = Fs − Fc (not one of the 21 file parameters).
inline constexpr std::size_t kDeltaFIndex = kNumPlantParams;

enum class ParamTransform { kLog, kLinear };

/// One free parameter: key as the user wrote it in canonical form ("dF" for Fs), the plant
/// index, the transform, the reference value at θ = 0, the linear scale, and physical bounds.
struct FreeParameter {
  std::string key;
  std::size_t index = 0;
  ParamTransform transform = ParamTransform::kLog;
  double ref = 0.0;    ///< value at θ = 0 [SI]
  double scale = 1.0;  ///< kLinear: SI units per unit θ
  double lower = 0.0;  ///< physical bounds [SI]
  double upper = 0.0;

  /// Physical value at θ (double or Jet).
  template <typename T>
  T Value(const T& theta) const {
    using std::exp;
    if (transform == ParamTransform::kLog) return T(ref) * exp(theta);
    return T(ref) + T(scale) * theta;
  }
  /// θ of a physical value (inverse of Value).
  double Theta(double value) const {
    return transform == ParamTransform::kLog ? std::log(value / ref) : (value - ref) / scale;
  }
  /// d value / d θ at θ.
  double Slope(double theta) const {
    return transform == ParamTransform::kLog ? ref * std::exp(theta) : scale;
  }
  double ThetaLower() const;
  double ThetaUpper() const;
  /// The bound the reference value (θ = 0) lies on: −1 the lower, +1 the upper, 0 neither (θ
  /// within 1e-6 of the bound's, relative beyond 1). The one test of "at a bound".
  int BoundAtReference() const;
};

/// The default free set (docs/identification.md): sigma0, sigma2, Fc, Fs (as ΔF), vs, T_air, K_air, u_bias.
std::vector<std::string> DefaultFreeKeys();

/// Canonical key: "Fs" → "dF"; others unchanged. Throws InputError for a key that is not a
/// plant parameter or cannot be fitted (u_min, u_max, v_zero), naming it.
std::string CanonicalFreeKey(const std::string& key, const std::string& where);

/// Parses "k1,k2,..." (the --free flag). Throws InputError naming a bad or duplicate key.
std::vector<std::string> ParseFreeList(const std::string& spec);

/// Parses "key=lo:hi" (the --bound flag; either side may be empty = default). Throws InputError.
std::pair<std::string, std::pair<double, double>> ParseBound(const std::string& spec);

/// User bounds by canonical key; NaN = keep the default on that side.
using BoundMap = std::map<std::string, std::pair<double, double>>;

/// Physical value of a canonical key in p ("dF" = Fs − Fc).
double FreeKeyValue(const PlantParams<double>& p, const std::string& key);
/// Sets a canonical key in p; setting "dF" sets Fs = Fc + dF, setting "Fc" keeps ΔF.
void SetFreeKeyValue(PlantParams<double>& p, const std::string& key, double value);

/// The free set at a reference point `ref`: transform, scale and bounds for each key. Throws
/// InputError naming the key when the reference lies outside the bounds, a log-parameterized
/// parameter starts at a value <= 0 (e.g. T_air = 0: an ideal valve has no lag to fit), or a
/// bound is inverted.
std::vector<FreeParameter> MakeFreeSet(const std::vector<std::string>& keys, const PlantParams<double>& ref,
                                       const BoundMap& bounds);

/// Re-centres a free set on new reference values (θ = 0 at p), keeping scales and bounds.
std::vector<FreeParameter> Recenter(std::vector<FreeParameter> set, const PlantParams<double>& p);

/// Plant parameters at θ: `base` (cast to T) with the free entries replaced, and Fs = Fc + ΔF
/// (ΔF free, or the base's Fs − Fc).
template <typename T>
PlantParams<T> ApplyFree(const PlantParams<double>& base, const std::vector<FreeParameter>& set,
                         const T* theta) {
  PlantParams<T> p = CastParams<T>(base);
  T dF = T(base.friction.Fs - base.friction.Fc);
  for (std::size_t i = 0; i < set.size(); ++i) {
    const T v = set[i].Value(theta[i]);
    if (set[i].index == kDeltaFIndex) {
      dF = v;
    } else {
      PlantParamRef(p, set[i].index) = v;
    }
  }
  p.friction.Fs = p.friction.Fc + dF;
  return p;
}

/// Plain-double convenience.
PlantParams<double> ApplyFree(const PlantParams<double>& base, const std::vector<FreeParameter>& set,
                              const std::vector<double>& theta);

}  // namespace pneutune
