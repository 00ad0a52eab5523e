// SPDX-License-Identifier: MIT
#pragma once
// An implementation of the plant of paper eq. (13) that shares no code with pneutune's model or
// simulator (only the parameter struct): its own right-hand side, written from the equations,
// integrated by classical RK4 at small fixed sub-steps with the command held over each sample
// (zero-order hold). It makes the data of the generalization benchmark, so that a fit is judged
// on logs pneutune's own integrator did not produce, and it cross-checks that integrator.
//
// Model (state x = [y, v, p, z, h], SI units):
//   (m + T)·v' = 4·S_d·p − k·y − (σ0·z + σ1·z' + σ2·v)
//   T_air·p'   = −p + K_air·u_eff,       u_eff = clip(u, u_min, u_max) + u_bias
//   z'         = v − σ0·|v|·z / g(v, h),  g = Fc + ((1 − h)·Fs − Fc)·exp(−(|v|/vs)^n)
//   h'         = (h_ss − h)/τ_h,          h_ss = K_f·min(|v|, vb)^(2/3), K_f = (1 − Fc/Fs)·vb^(−2/3)
//   τ_h        = τ_hp while the film thickens (h ≤ h_ss), τ_hn while it thins, τ_h0 at rest.
// Two floating-point conventions the equations leave open are taken as pneutune documents them,
// so that the two implementations describe the same plant: |v| is √(v² + ε²) with
// ε = 1e-3·v_zero, and "at rest" is a smooth geometric blend of the rest and moving rates,
// 1/τ_h = (1/τ_h0)·(τ_h0/τ_moving)^(1 − w), w = exp(−ln 2·(v/v_zero)²). A hard switch at
// |v| < v_zero is available (FilmRestRule::kHardSwitch) to measure what that choice is worth.
//
// Sub-step: RK4 is stable on the bristle pole λ = σ0·|v|/g while λ·h < 2.78; at the default
// h = 10 µs that is |v| < 2.78·g/(σ0·h) ≈ 7 m/s with Table 2, well above the 5 V top speed
// (~1 m/s). Its truncation error at 10 µs is far below that of pneutune's second-order scheme at
// 0.1 ms (nm over a 3 s run), so a comparison of the two measures the latter.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "pneutune/model/plant_params.h"

namespace pneutune::testing {

/// State of the independent stage: y [m], v [m/s], p [Pa], z [m], h [-].
struct IndependentState {
  double y = 0.0, v = 0.0, p = 0.0, z = 0.0, h = 0.0;
};

/// How the film time constant switches to τ_h0 at rest.
enum class FilmRestRule {
  kBlend,       ///< pneutune's documented smooth geometric blend around v_zero
  kHardSwitch,  ///< τ_h0 exactly when |v| < v_zero (the notes' literal "v = 0")
};

struct IndependentStageOptions {
  double sub_step = 1e-5;  ///< longest RK4 step [s]
  FilmRestRule film_rest = FilmRestRule::kBlend;
};

/// The plant of eq. (13) with its own RK4 integrator.
class IndependentStage {
 public:
  explicit IndependentStage(const PlantParams<double>& p, IndependentStageOptions o = {}) : p_(p), o_(o) {}

  const PlantParams<double>& params() const { return p_; }

  /// What the valve sees for a commanded u [V].
  double EffectiveInput(double u) const {
    return std::clamp(u, p_.valve.u_min, p_.valve.u_max) + p_.valve.u_bias;
  }

  /// Right-hand side x' at state x with u_eff held [V].
  IndependentState Derivative(const IndependentState& x, double u_eff) const {
    const FrictionParams<double>& f = p_.friction;
    const double eps = 1e-3 * f.v_zero;
    const double abs_v = std::sqrt(x.v * x.v + eps * eps);
    // Stribeck curve with film: at h = 0 the breakaway force is Fs, at h = 1 − Fc/Fs it is Fc.
    const double g = f.Fc + ((1.0 - x.h) * f.Fs - f.Fc) * std::exp(-std::pow(abs_v / f.vs, f.n));
    IndependentState d;
    d.z = x.v - f.sigma0 * abs_v * x.z / g;
    const double friction = f.sigma0 * x.z + f.sigma1 * d.z + f.sigma2 * x.v;
    d.y = x.v;
    d.v = (4.0 * p_.stage.S_d * x.p - p_.stage.k * x.y - friction) / (p_.stage.m + f.T_inertia);
    d.p = p_.valve.T_air > 0.0 ? (p_.valve.K_air * u_eff - x.p) / p_.valve.T_air : 0.0;
    const double K_f = (1.0 - f.Fc / f.Fs) * std::pow(f.vb, -2.0 / 3.0);
    const double h_ss = K_f * std::pow(std::min(abs_v, f.vb), 2.0 / 3.0);
    d.h = (h_ss - x.h) * FilmRate(x.v, x.h <= h_ss);
    return d;
  }

  /// Advances x over dt [s] with u [V] held, in ⌈dt/sub_step⌉ equal RK4 steps.
  void Advance(IndependentState& x, double u, double dt) const {
    const double u_eff = EffectiveInput(u);
    if (!(p_.valve.T_air > 0.0)) x.p = p_.valve.K_air * u_eff;  // ideal valve: p follows u_eff
    const auto n = static_cast<std::size_t>(std::ceil(dt / o_.sub_step - 1e-9));
    const double h = dt / static_cast<double>(std::max<std::size_t>(n, 1));
    for (std::size_t i = 0; i < std::max<std::size_t>(n, 1); ++i) {
      const IndependentState k1 = Derivative(x, u_eff);
      const IndependentState k2 = Derivative(Axpy(x, 0.5 * h, k1), u_eff);
      const IndependentState k3 = Derivative(Axpy(x, 0.5 * h, k2), u_eff);
      const IndependentState k4 = Derivative(Axpy(x, h, k3), u_eff);
      x.y += h / 6.0 * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y);
      x.v += h / 6.0 * (k1.v + 2.0 * k2.v + 2.0 * k3.v + k4.v);
      x.p += h / 6.0 * (k1.p + 2.0 * k2.p + 2.0 * k3.p + k4.p);
      x.z += h / 6.0 * (k1.z + 2.0 * k2.z + 2.0 * k3.z + k4.z);
      x.h += h / 6.0 * (k1.h + 2.0 * k2.h + 2.0 * k3.h + k4.h);
    }
  }

 private:
  // 1/τ_h [1/s] at velocity v, thickening (h ≤ h_ss) or thinning.
  double FilmRate(double v, bool thickening) const {
    const FrictionParams<double>& f = p_.friction;
    const double moving = 1.0 / (thickening ? f.tau_hp : f.tau_hn);
    const double rest = 1.0 / f.tau_h0;
    if (o_.film_rest == FilmRestRule::kHardSwitch) return std::abs(v) < f.v_zero ? rest : moving;
    const double w = std::exp(-std::numbers::ln2 * (v / f.v_zero) * (v / f.v_zero));
    return rest * std::pow(moving / rest, 1.0 - w);
  }

  static IndependentState Axpy(const IndependentState& x, double a, const IndependentState& d) {
    return {x.y + a * d.y, x.v + a * d.v, x.p + a * d.p, x.z + a * d.z, x.h + a * d.h};
  }

  PlantParams<double> p_;
  IndependentStageOptions o_;
};

/// Uniform doubles and Gaussian deviates from std::mt19937_64 with the algorithms spelled out
/// here (std::normal_distribution and std::uniform_real_distribution are library-specific), so
/// the benchmark's data are the same with any standard library.
class SeededRandom {
 public:
  explicit SeededRandom(std::uint64_t seed) : rng_(seed) {}

  /// Uniform on [0, 1): the top 53 bits of one draw.
  double Uniform() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Log-uniform on [lo, hi] (lo, hi > 0): a factor range symmetric in ratio.
  double LogUniform(double lo, double hi) { return lo * std::exp(std::log(hi / lo) * Uniform()); }

  /// Standard normal deviate (Box–Muller, both values of a pair used).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - Uniform();  // (0, 1]: log is finite
    const double u2 = Uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * std::numbers::pi * u2);
  }

  std::uint64_t Next() { return rng_(); }

 private:
  std::mt19937_64 rng_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

/// A 16-bit position sensor over ±full_scale [m]: rounds to the nearest of 65,536 codes
/// (LSB = 2·full_scale/65536 = 0.76 µm at ±25 mm; its own RMS error is LSB/√12 = 0.22 µm) and
/// saturates at the ends of the range.
inline double Quantize16(double y, double full_scale = 0.025) {
  const double lsb = 2.0 * full_scale / 65536.0;
  const double code = std::clamp(std::nearbyint(y / lsb), -32768.0, 32767.0);
  return code * lsb;
}

}  // namespace pneutune::testing
