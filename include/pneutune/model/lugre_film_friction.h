#pragma once
// LuGre friction with lubricant-film dynamics (paper eq. 13, Yanada-type film model).

#include <cmath>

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

/// The friction model: const, parameters only; its state lives in FrictionState.
template <typename T>
class LuGreFilmFriction {
 public:
  /// Relative smoothing of |v|: eps = kAbsEpsFraction · v_zero. At 1e-9 m/s the bristles relax
  /// at rest with rate σ0·eps/Fs ≈ 4e-5 1/s (Table 2), far below anything a 3 s log sees.
  static constexpr double kAbsEpsFraction = 1e-3;

  explicit LuGreFilmFriction(const FrictionParams<T>& p) : p_(p) {}
  const FrictionParams<T>& params() const { return p_; }

  double abs_eps() const { return kAbsEpsFraction * ValueOf(p_.v_zero); }
  T AbsV(const T& v) const { return SmoothAbs(v, abs_eps()); }

  /// Stribeck function with film: g(v,h) = Fc + ((1−h)·Fs − Fc)·exp(−(|v|/vs)^n) [N].
  T G(const T& abs_v, const T& h) const {
    using std::exp;
    using std::pow;
    return p_.Fc + ((T(1.0) - h) * p_.Fs - p_.Fc) * exp(-pow(abs_v / p_.vs, p_.n));
  }

  /// Steady-state film thickness h_ss(v) = (1 − Fc/Fs)·min(|v|/vb, 1)^(2/3)
  /// (the spec's K_f·|v|^(2/3) with K_f = (1 − Fc/Fs)·vb^(−2/3)).
  T FilmSteadyState(const T& abs_v) const {
    using std::cbrt;
    const T h_max = T(1.0) - p_.Fc / p_.Fs;
    if (abs_v >= p_.vb) return h_max;
    const T r = abs_v / p_.vb;
    return h_max * cbrt(r * r);
  }

  /// Film relaxation rate 1/τ_h. τ_hp/τ_hn switch on the sign of h_ss − h (a kink: h − h_ss
  /// vanishes there). The τ_h0 branch at rest is a ×100 jump, so it is blended with the
  /// weight exp(−(v/v_zero)²) to keep the rate and its Jet derivatives finite and continuous.
  T FilmRate(const T& v, const T& h, const T& h_ss) const {
    using std::exp;
    const T moving_rate = (h <= h_ss) ? T(1.0) / p_.tau_hp : T(1.0) / p_.tau_hn;
    const double x = ValueOf(v) / ValueOf(p_.v_zero);
    if (x * x > 50.0) return moving_rate;  // weight < 2e-22
    const T r = v / p_.v_zero;
    const T w_rest = exp(-r * r);
    return w_rest / p_.tau_h0 + (T(1.0) - w_rest) * moving_rate;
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

  /// Advances z and h over dt with the velocity held at v_m (the step's midpoint velocity).
  /// Both updates are the exact solutions of their linear ODEs at frozen v, so the bristle
  /// stiffness σ0·|v|/g (up to ~3e4 1/s) never limits the step.
  FrictionStep<T> Step(const FrictionState<T>& s, const T& v_m, double dt) const {
    using std::exp;
    const T abs_v = AbsV(v_m);
    const T h_ss = FilmSteadyState(abs_v);
    const T e_half = exp(T(-0.5 * dt) * FilmRate(v_m, s.h, h_ss));
    const T h_mid = h_ss + (s.h - h_ss) * e_half;
    FrictionStep<T> out;
    out.next.h = h_ss + (s.h - h_ss) * e_half * e_half;

    const T g = G(abs_v, h_mid);
    const T q = p_.sigma0 * abs_v * T(dt) / g;
    T phi, psi;
    LagAverages(q, phi, psi);
    // z' = v − (σ0|v|/g)·z:  z1 = z·e^(−q) + v·dt·φ(q),  mean z = z·φ(q) + v·dt·ψ(q).
    out.next.z = s.z * (T(1.0) - q * phi) + v_m * T(dt) * phi;
    const T z_mean = s.z * phi + v_m * T(dt) * psi;
    out.force_avg = p_.sigma0 * z_mean + p_.sigma1 * (out.next.z - s.z) / T(dt) + p_.sigma2 * v_m;
    return out;
  }

 private:
  FrictionParams<T> p_;
};

}  // namespace pneutune
