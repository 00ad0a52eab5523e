// SPDX-License-Identifier: MIT
#pragma once
// Outer loop of paper §2.3/§4.2, eqs. (23)–(41): prescribed-performance sliding-mode control acting on
// the closed inner loop of eq. (22), ÿ = −a1·ẏ − a2·y + f(t)·r*.
//
//   p(t) = (p0 − p∞)·e^(−λτ) + p∞  (τ = time since the envelope starts, the reference step)
//   h = e/p ∈ (−σ_L, σ_R),   ẽ = ½·ln((h + σ_L)/(σ_R − h))                       (eq. 23)
//   s = ė̃ + K·ẽ                                                                   (eq. 24)
//   r* = sat(s/b0)/g_s·(r̈_max + a1|ẏ| + a2|y| + 1 + K·p·|ḣ|) + (Ẽ/Ã)/f(t)          (eq. 40)
//
// with re-derived derivatives (eqs. 27–31, checked against finite differences in the tests): the
// paper's printed C(t) drops one factor ḣ and its D(t) divides by p² instead of p³. In the
// cancellation-free forms used here:
//   B = (h + σ_L)(σ_R − h),  ė̃ = ½(σ_L + σ_R)·ḣ/B,  K|ė̃|/Ã = K·p·|ḣ|,
//   Ẽ/Ã = p·D + p·ḣ²·(2h + σ_L − σ_R)/B,  D = (2e·ṗ² − e·p·p̈ − 2ė·p·ṗ)/p³.
// ė = ṙ − ẏ_est with ẏ_est from the pseudo-differentiator (r is not differentiated through the
// filter: that would inject h_d·Δr at a step). r* is held at 0 until f(t) = g_d(1 − e^(−t/T_LPF))
// exceeds g_s, where Ẽ/(Ã·f) stops being 0/0. If noise or a disturbance pushes h to the edge of
// (−σ_L, σ_R), h is clamped just inside, the law keeps running and the step is flagged.

#include <cmath>

#include "pneutune/control/controller_output.h"
#include "pneutune/control/coprime_inner_loop.h"
#include "pneutune/control/gains.h"
#include "pneutune/control/pseudo_differentiator.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

/// The performance function p(t) of eq. (5) and its derivatives.
template <typename T>
struct EnvelopeValue {
  T p, pd, pdd;  ///< p [m], ṗ [m/s], p̈ [m/s²]
};

/// p(τ) = (p0 − p∞)·e^(−λτ) + p∞ for τ ≥ 0; held at p0 (ṗ = p̈ = 0) before the start τ < 0.
inline EnvelopeValue<double> Envelope(double p0, double p_inf, double lambda, double tau) {
  if (tau < 0.0) return {p0, 0.0, 0.0};
  const double d = (p0 - p_inf) * std::exp(-lambda * tau);
  return {d + p_inf, -lambda * d, lambda * lambda * d};
}

/// Every intermediate of the PPC transform at one instant (notation of eqs. 27–33).
template <typename T>
struct PpcTransform {
  T h, hd, hdd;     ///< h = e/p, ḣ, ḧ
  T et, etd, etdd;  ///< ẽ, ė̃, ë̃ (ë̃ = (ḧ·A + C)/(2B²), needs ë)
  T B, D;           ///< B = (h+σ_L)(σ_R−h), D = (2e·ṗ² − e·p·p̈ − 2ė·p·ṗ)/p³
  T A_tilde;        ///< Ã = (σ_L+σ_R)/(2B·p): ë̃ = Ã·ë + Ẽ
  T E_tilde;        ///< Ẽ = (A·D + C)/(2B²)
  T E_over_A;       ///< Ẽ/Ã = p·D + p·ḣ²·(2h + σ_L − σ_R)/B
  bool clamped;     ///< h was moved inside (−σ_L, σ_R)
};

/// Fraction of the interval (−σ_L, σ_R) kept free at each end when h is clamped.
inline constexpr double kPpcClampFraction = 1e-4;

/// The transform of e, ė, ë under the envelope `env`. ë only enters ḧ and ë̃ (diagnostics and
/// tests); the control law needs neither. Never produces NaN for finite inputs.
template <typename T>
PpcTransform<T> ComputePpcTransform(const T& e_in, const T& ed, const T& edd,
                                    const EnvelopeValue<double>& env, double sigma_L, double sigma_R) {
  using std::log;
  PpcTransform<T> o;
  const double p = env.p, pd = env.pd, pdd = env.pdd;
  const double margin = kPpcClampFraction * (sigma_L + sigma_R);
  T h = e_in / T(p);
  o.clamped = false;
  if (!(h > T(-sigma_L + margin))) {
    h = T(-sigma_L + margin);
    o.clamped = true;
  } else if (!(h < T(sigma_R - margin))) {
    h = T(sigma_R - margin);
    o.clamped = true;
  }
  const T e = h * T(p);
  o.h = h;
  o.hd = ed / T(p) - e * T(pd / (p * p));
  o.D = (T(2.0 * pd * pd) * e - T(p * pdd) * e - T(2.0 * p * pd) * ed) / T(p * p * p);
  o.hdd = edd / T(p) + o.D;
  const T lo = h + T(sigma_L), hi = T(sigma_R) - h;
  o.B = lo * hi;
  o.et = T(0.5) * log(lo / hi);
  const double sum = sigma_L + sigma_R;
  o.etd = T(0.5 * sum) * o.hd / o.B;
  const T A = T(sum) * o.B;
  const T C = T(sum) * o.hd * o.hd * (T(2.0) * h + T(sigma_L - sigma_R));
  o.etdd = (o.hdd * A + C) / (T(2.0) * o.B * o.B);
  o.A_tilde = T(sum) / (T(2.0) * o.B * T(p));
  o.E_tilde = (A * o.D + C) / (T(2.0) * o.B * o.B);
  o.E_over_A = T(p) * o.D + T(p) * o.hd * o.hd * (T(2.0) * h + T(sigma_L - sigma_R)) / o.B;
  return o;
}

/// sat(x) of eq. (41).
template <typename T>
T Sat(const T& x) {
  if (x > T(1.0)) return T(1.0);
  if (x < T(-1.0)) return T(-1.0);
  return x;
}

template <typename T>
struct PpcSmcState {
  typename PseudoDifferentiator<T>::State diff;
  InnerLoopState<T> inner;
};

template <typename T>
class PpcSmc {
 public:
  /// `model`: the plant the inner loop's copy assumes. `t_envelope` [s]: when p(t) starts
  /// decaying (the reference step). dt [s]: sample period.
  PpcSmc(const PpcSmcGains& g, const PlantParams<T>& model, double dt, double t_envelope)
      : g_(g),
        inner_(model, CoprimeOptions{g.g_d, g.f_s, g.T_LPF, g.anti_windup}, dt),
        diff_(g.HdRadPerS(), dt),
        t_env_(t_envelope),
        rdd_max_(g.RddMaxSi()),
        reach_(g.ReachSi()) {}

  const PpcSmcGains& gains() const { return g_; }
  const CoprimeInnerLoop<T>& inner() const { return inner_; }
  const PseudoDifferentiator<T>& differentiator() const { return diff_; }
  double t_envelope() const { return t_env_; }

  PpcSmcState<T> Rest(const T& y0) const { return {diff_.Rest(y0), inner_.Rest(y0)}; }

  EnvelopeValue<double> EnvelopeAt(double t) const {
    return Envelope(g_.p0, g_.p_inf, g_.lambda, t - t_env_);
  }

  /// f(t) = g_d·(1 − e^(−t/T_LPF)) of eq. (22), t from controller start [1/s²].
  double F(double t) const {
    const double x = t / g_.T_LPF;
    return x > 40.0 ? g_.g_d : g_.g_d * (-std::expm1(-x));  // e^(−40) = 4e-18 < ε/2
  }

  /// The control law (40) given the estimates; fills r_star, s, clamped of `out`.
  void Law(double t, const T& r, const T& rdot, const T& y, const T& ydot, ControllerOutput<T>& out) const {
    using std::abs;
    const EnvelopeValue<double> env = EnvelopeAt(t);
    const T e = r - y;
    const T ed = rdot - ydot;
    const PpcTransform<T> tr = ComputePpcTransform(e, ed, T(0.0), env, g_.sigma_L, g_.sigma_R);
    out.s = tr.etd + T(g_.K) * tr.et;
    out.clamped = tr.clamped;
    out.e_lo = T(-g_.sigma_L * env.p);
    out.e_hi = T(g_.sigma_R * env.p);
    const double f = F(t);
    if (!(f > g_.g_s)) {
      out.r_star = T(0.0);
      return;
    }
    const T gain = T(rdd_max_) + inner_.a1() * abs(ydot) + inner_.a2() * abs(y) + T(reach_) +
                   T(g_.K * env.p) * abs(tr.hd);
    out.r_star = Sat(out.s / T(g_.b0)) / T(g_.g_s) * gain + tr.E_over_A / T(f);
  }

  /// One sample: measured y at time t [s] with reference r, ṙ. Advances `st`. Never throws.
  /// r̈ is not used: the law bounds it by r̈_max.
  ControllerOutput<T> Step(PpcSmcState<T>& st, double t, const T& r, const T& rdot, const T& /*rddot*/,
                           const T& y_meas) const {
    ControllerOutput<T> out{};
    const T ydot = diff_.Update(st.diff, y_meas);
    Law(t, r, rdot, y_meas, ydot, out);
    out.y_n = st.inner.x;
    const T w = inner_.W(out.r_star, y_meas, st.inner);
    const InnerLoopOutput<T> in = inner_.Step(st.inner, w);
    out.u = in.u;
    out.u_demand = in.u_demand;
    out.saturated = in.saturated;
    return out;
  }

 private:
  PpcSmcGains g_;
  CoprimeInnerLoop<T> inner_;
  PseudoDifferentiator<T> diff_;
  double t_env_, rdd_max_, reach_;
};

}  // namespace pneutune
