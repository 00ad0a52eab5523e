// SPDX-License-Identifier: MIT
#pragma once
// LuGre friction with lubricant-film dynamics (paper eq. 13, Yanada-type film model).

#include <cmath>

#include "pneutune/model/cube_root.h"
#include "pneutune/model/exp_near_zero.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/model/scalar.h"

namespace pneutune {

/// Friction internal state: bristle deflection z [m], film thickness h [-].
template <typename T>
struct FrictionState {
  T z = T(0.0);
  T h = T(0.0);
};

/// Result of advancing the friction state over one step at a held velocity.
template <typename T>
struct FrictionStep {
  FrictionState<T> next;
  T force_avg;  ///< mean of σ0·z + σ1·ż + σ2·v over the step [N]
};

/// The velocity-dependent pieces of the friction at one speed |v|_ε, evaluated once and shared
/// by everything that needs them at that speed.
template <typename T>
struct VelocityTerms {
  T abs_v;      ///< |v|_ε [m/s]
  T inv_abs_v;  ///< 1/|v|_ε [s/m]
  T s;          ///< (|v|/vs)^n [-]
  T E;          ///< exp(−s): the Stribeck factor [-]
  T h_ss;       ///< steady-state film thickness h_ss(|v|) [-]
};

/// Constants of a friction step of length dt (the film's exact decay factors per half step).
template <typename T>
struct FrictionStepCoefficients {
  double dt = 0.0;
  T sigma0_dt = T(0.0);      ///< σ0·dt [N·s/m]
  T inv_sigma0_dt = T(0.0);  ///< 1/(σ0·dt) [m/(N·s)]
  T film_half_p = T(1.0);    ///< e^(−dt/(2·τ_hp)): half-step film decay while thickening
  T film_half_n = T(1.0);    ///< e^(−dt/(2·τ_hn)): half-step film decay while thinning
};

/// The friction model: const, parameters only; its state lives in FrictionState. Derived
/// constants (1/τ, ln τ ratios, h_max, ε²…) are computed once here; the object is immutable.
template <typename T>
class LuGreFilmFriction {
 public:
  /// Relative smoothing of |v|: eps = kAbsEpsFraction · v_zero. At 1e-9 m/s the bristles relax
  /// at rest with rate σ0·eps/Fs ≈ 4e-5 1/s (Table 2), far below anything a 3 s log sees.
  static constexpr double kAbsEpsFraction = 1e-3;

  explicit LuGreFilmFriction(const FrictionParams<T>& p)
      : p_(p),
        eps2_((p.v_zero * kAbsEpsFraction) * (p.v_zero * kAbsEpsFraction)),
        h_max_(T(1.0) - p.Fc / p.Fs),
        dF_(p.Fs - p.Fc),
        inv_vs_(T(1.0) / p.vs),
        inv_vb_(T(1.0) / p.vb),
        b2_(p.n * (p.n - 1.0) * 0.5),
        n_is_half_(ValueOf(p.n) == 0.5 && HasZeroDerivative(p.n)),
        rate_p_(T(1.0) / p.tau_hp),
        rate_n_(T(1.0) / p.tau_hn),
        rate_0_(T(1.0) / p.tau_h0),
        log_ratio_p_(Log(p.tau_h0 / p.tau_hp)),
        log_ratio_n_(Log(p.tau_h0 / p.tau_hn)),
        blend_scale_(T(kLn2) / (p.v_zero * p.v_zero)),
        blend_cutoff_(kBlendCutoff * ValueOf(p.v_zero)),
        abs_shortcut_(kAbsShortcut * kAbsEpsFraction * ValueOf(p.v_zero)) {}

  const FrictionParams<T>& params() const { return p_; }

  double abs_eps() const { return kAbsEpsFraction * ValueOf(p_.v_zero); }

  // The derived constants, for the C exporter (the DSP code uses these values, not its own).
  const T& eps2() const { return eps2_; }
  const T& h_max() const { return h_max_; }
  const T& dF() const { return dF_; }
  const T& inv_vs() const { return inv_vs_; }
  const T& inv_vb() const { return inv_vb_; }
  bool n_is_half() const { return n_is_half_; }
  const T& rate_p() const { return rate_p_; }
  const T& rate_n() const { return rate_n_; }
  const T& rate_0() const { return rate_0_; }
  const T& log_ratio_p() const { return log_ratio_p_; }
  const T& log_ratio_n() const { return log_ratio_n_; }
  const T& blend_scale() const { return blend_scale_; }
  double blend_cutoff() const { return blend_cutoff_; }
  double abs_shortcut() const { return abs_shortcut_; }

  /// |v|_ε = √(v² + ε²) [m/s]. ε carries v_zero's derivative. Above 2^27·ε the ε² term is below
  /// half an ulp of v², and |v| itself is returned (same value and derivative to rounding).
  T AbsV(const T& v) const {
    using std::sqrt;
    const double vv = ValueOf(v);
    if (vv > abs_shortcut_) return v;
    if (vv < -abs_shortcut_) return -v;
    return sqrt(v * v + eps2_);
  }

  /// Stribeck function with film: g(v,h) = Fc + ((1−h)·Fs − Fc)·exp(−(|v|/vs)^n) [N].
  T G(const T& abs_v, const T& h) const { return p_.Fc + (dF_ - h * p_.Fs) * StribeckFactor(abs_v); }
  T G(const VelocityTerms<T>& t, const T& h) const { return p_.Fc + (dF_ - h * p_.Fs) * t.E; }

  /// Steady-state film thickness h_ss(v) = (1 − Fc/Fs)·min(|v|/vb, 1)^(2/3)
  /// (the spec's K_f·|v|^(2/3) with K_f = (1 − Fc/Fs)·vb^(−2/3)).
  T FilmSteadyState(const T& abs_v) const {
    if (abs_v >= p_.vb) return h_max_;
    const T r = abs_v * inv_vb_;
    return h_max_ * CubeRoot(r * r);
  }

  /// The velocity terms at speed abs_v = |v|_ε, evaluated exactly. (|v|/vs)^n is a square root
  /// when n is exactly 0.5 and carries no derivative (the paper's value), else exp(n·ln(|v|/vs)).
  VelocityTerms<T> Terms(const T& abs_v) const {
    VelocityTerms<T> t{abs_v, T(1.0) / abs_v, StribeckExponent(abs_v), T(0.0), FilmSteadyState(abs_v)};
    t.E = ExpNearZero(-t.s);
    return t;
  }

  /// exp(−(|v|/vs)^n), the velocity factor of g [-].
  T StribeckFactor(const T& abs_v) const { return ExpNearZero(-StribeckExponent(abs_v)); }

  /// The velocity terms at abs_v from those at a nearby speed: with δ = abs_v/ref.abs_v − 1, by
  /// Taylor series to δ² when |δ| ≤ 1e-6 and both speeds are on the same side of vb, otherwise
  /// exactly. Remainders: (n·s·δ)³/6 relative on E (2e-17 at s = 10, i.e. 1 m/s with Table 2),
  /// δ³ on the rest. The integrator uses it to move from its predicted speed to the corrected one.
  VelocityTerms<T> TermsNear(const VelocityTerms<T>& ref, const T& abs_v) const {
    const T d = (abs_v - ref.abs_v) * ref.inv_abs_v;
    const double dv = ValueOf(d);
    const bool below_vb = abs_v < p_.vb;
    if (!(std::abs(dv) <= kNearDelta) || below_vb != (ref.abs_v < p_.vb)) return Terms(abs_v);
    const T ds = ref.s * d * (p_.n + b2_ * d);
    VelocityTerms<T> t{abs_v, ref.inv_abs_v * (T(1.0) - d * (T(1.0) - d)), ref.s + ds,
                       ref.E * (T(1.0) - ds * (T(1.0) - ds * 0.5)), h_max_};
    if (below_vb) t.h_ss = ref.h_ss * (T(1.0) + d * (T(2.0 / 3.0) - d * (1.0 / 9.0)));
    return t;
  }

  /// Film relaxation rate 1/τ_h [1/s]. τ_hp/τ_hn switch on the sign of h_ss − h (a kink: h − h_ss
  /// vanishes there). The rest branch τ_h0 is a ×100…×2000 jump, so it is blended in smoothly and
  /// geometrically: rate = (1/τ_h0)·(τ_h0/τ_moving)^(1−w), w = exp(−ln 2·(v/v_zero)²). So w = 1 at
  /// rest (rate 1/τ_h0 exactly), the rate is the geometric mean of the two at |v| = v_zero (v_zero
  /// is the rest threshold, as documented), and beyond 8.5·v_zero (w < 2e-22) the moving rate is
  /// returned as is.
  T FilmRate(const T& v, const T& h, const T& h_ss) const {
    using std::exp;
    using std::expm1;
    const bool thickening = h <= h_ss;
    if (std::abs(ValueOf(v)) > blend_cutoff_) return thickening ? rate_p_ : rate_n_;
    const T one_minus_w = -expm1(-blend_scale_ * v * v);
    return rate_0_ * exp(one_minus_w * (thickening ? log_ratio_p_ : log_ratio_n_));
  }

  /// Instantaneous friction force σ0·z + σ1·ż + σ2·v with ż from the bristle ODE [N].
  T Force(const FrictionState<T>& s, const T& v) const {
    const T abs_v = AbsV(v);
    const T zdot = v - p_.sigma0 * abs_v * s.z / G(abs_v, s.h);
    return p_.sigma0 * s.z + p_.sigma1 * zdot + p_.sigma2 * v;
  }

  /// Steady sliding force at constant v: σ2·v + g(v, h_ss(v))·sign(v) (the Stribeck curve).
  T SteadyForce(const T& v) const {
    const T abs_v = AbsV(v);
    const T g = G(abs_v, FilmSteadyState(abs_v));
    return p_.sigma2 * v + g * v / abs_v;
  }

  /// Constants of a step of length dt [s], for the Step overloads below.
  FrictionStepCoefficients<T> Coefficients(double dt) const {
    FrictionStepCoefficients<T> c;
    c.dt = dt;
    c.sigma0_dt = p_.sigma0 * dt;
    c.inv_sigma0_dt = T(1.0) / c.sigma0_dt;
    c.film_half_p = ExpNearZero(rate_p_ * (-0.5 * dt));
    c.film_half_n = ExpNearZero(rate_n_ * (-0.5 * dt));
    return c;
  }

  /// Advances z and h over dt with the velocity held at v_m (the step's midpoint velocity).
  /// Both updates are the exact solutions of their linear ODEs at frozen v, so the bristle
  /// stiffness σ0·|v|/g (up to ~3e4 1/s) never limits the step.
  FrictionStep<T> Step(const FrictionState<T>& s, const T& v_m, double dt) const {
    return Step(s, v_m, Terms(AbsV(v_m)), Coefficients(dt));
  }

  /// Same, with the velocity terms at v_m (`at_v_m`, e.g. from TermsNear) and the step
  /// constants supplied by the caller.
  FrictionStep<T> Step(const FrictionState<T>& s, const T& v_m, const VelocityTerms<T>& at_v_m,
                       const FrictionStepCoefficients<T>& c) const {
    const double dt = c.dt;
    const T& h_ss = at_v_m.h_ss;
    T e_half;
    if (std::abs(ValueOf(v_m)) > blend_cutoff_) {
      e_half = s.h <= h_ss ? c.film_half_p : c.film_half_n;
    } else {
      e_half = ExpNearZero(FilmRate(v_m, s.h, h_ss) * (-0.5 * dt));
    }
    const T dh = (s.h - h_ss) * e_half;
    const T h_mid = h_ss + dh;
    FrictionStep<T> out;
    out.next.h = h_ss + dh * e_half;

    // z' = v − λ·z, λ = σ0|v|/g at (v_m, h_mid):  z1 = z·e^(−q) + v·dt·φ(q), q = λ·dt;
    // mean ż = (z1 − z)/dt = φ·(v − λ·z);  mean z = z·φ(q) + v·dt·ψ(q).
    const T g = G(at_v_m, h_mid);
    const T lambda = p_.sigma0 * at_v_m.abs_v / g;
    const T q = lambda * dt;
    T decay, phi, psi;
    LagCoefficients(q, g * c.inv_sigma0_dt * at_v_m.inv_abs_v, decay, phi, psi);
    const T v_dt = v_m * dt;
    out.next.z = s.z * decay + v_dt * phi;
    const T zdot_mean = phi * (v_m - lambda * s.z);
    const T z_mean = s.z * phi + v_dt * psi;
    out.force_avg = p_.sigma0 * z_mean + p_.sigma1 * zdot_mean + p_.sigma2 * v_m;
    return out;
  }

 private:
  static constexpr double kLn2 = 0.69314718055994530942;
  static constexpr double kBlendCutoff = 8.5;          // ln2·8.5² = 50: w < 2e-22
  static constexpr double kAbsShortcut = 134217728.0;  // 2^27: (ε/v)² < 2^−54
  static constexpr double kNearDelta = 1e-6;           // TermsNear's Taylor range

  // (|v|/vs)^n.
  T StribeckExponent(const T& abs_v) const {
    using std::exp;
    using std::log;
    using std::sqrt;
    const T x = abs_v * inv_vs_;
    return n_is_half_ ? sqrt(x) : exp(p_.n * log(x));
  }

  static T Log(const T& x) {
    using std::log;
    return log(x);
  }

  FrictionParams<T> p_;
  T eps2_;    // ε² [m²/s²]
  T h_max_;   // 1 − Fc/Fs
  T dF_;      // Fs − Fc [N]
  T inv_vs_;  // 1/vs [s/m]
  T inv_vb_;  // 1/vb [s/m]
  T b2_;      // n·(n − 1)/2, the δ² coefficient of (1 + δ)^n
  bool n_is_half_;
  T rate_p_, rate_n_, rate_0_;   // 1/τ_hp, 1/τ_hn, 1/τ_h0 [1/s]
  T log_ratio_p_, log_ratio_n_;  // ln(τ_h0/τ_hp), ln(τ_h0/τ_hn)
  T blend_scale_;                // ln2/v_zero² [s²/m²]
  double blend_cutoff_;          // 8.5·v_zero [m/s]
  double abs_shortcut_;          // 2^27·ε [m/s]
};

}  // namespace pneutune
