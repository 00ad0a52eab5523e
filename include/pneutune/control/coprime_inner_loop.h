// SPDX-License-Identifier: MIT
#pragma once
// Inner loop of paper §4.1, eqs. (14)–(21): filtered right coprime factorization P = N·D⁻¹ with the
// Bezout pair S(y) = y, M(w) = w/g_d, realized as
//     w = g_d·(r* − y + y_n),   u = D(w).
// N and D share one nominal filtered mass-spring-damper (eqs. 14–16):
//     w̃' = (−w̃ + w)/T_LPF,   ẍ_n = −a1·ẋ_n − a2·x_n + w̃,   y_n = x_n,   a1 = f_s/m, a2 = k/m,
// and D inverts the plant model along it: p_ref = ((m+T)·ẍ_n + F_r(ẋ_n) + k·x_n)/(4·S_d) (the
// force balance of eq. 13 solved for p, Plant::PressureFor), with F_r from the controller's own
// copy of the LuGre-film friction run on the nominal velocity.
//
// Discrete time (one sample dt, w held): the nominal model is linear and advanced exactly
// (ZOH), so y_n at t_{k+1} comes from w_0 … w_k only (N strictly proper, no algebraic loop). The
// valve is inverted for the *sampled* hold, not by differencing p_ref: the valve model gives
// p_{k+1} = a·p_k + (1 − a)·K_air·(u_k + u_bias), a = e^(−dt/T_air), so
//     u_k = (p_ref(t_{k+1}) − a·p_k)/((1 − a)·K_air) − u_bias,
// which makes a plant equal to the model hit p_ref exactly at every sample (a few nm of y − y_n
// instead of the 12 µm of the differenced continuous law).
//
// Saturation (anti-windup): when u_k leaves [u_min, u_max] the DAC clips it. The copy then
// re-advances with the w_eff < w for which D(w_eff) is the clipped u (found by Newton on the
// nearly affine map w → u), and its pressure p follows the clipped u through the valve model —
// so y_n stays what the plant can actually do and r* − y + y_n does not wind up.
// T_LPF = 0 gives the unfiltered factorization of Aoki et al.: w̃ ≡ w, and ẍ_n(t_{k+1}) is the
// left limit; the valve then cannot follow the jumps of p_ref between samples exactly.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "pneutune/control/lti_discretize.h"
#include "pneutune/model/plant.h"

namespace pneutune {

/// Design constants of the factorization.
struct CoprimeOptions {
  double g_d = 100.0;   ///< M(w) = w/g_d [1/s²]
  double f_s = 218.0;   ///< nominal damping [N·s/m]
  double T_LPF = 0.01;  ///< filter Q time constant [s]; 0 = unfiltered
  bool anti_windup = true;
};

/// State of N and D (shared nominal model) and of D's model copy.
template <typename T>
struct InnerLoopState {
  T w_f = T(0.0);             ///< filter state w̃ [m/s²]
  T x = T(0.0);               ///< nominal position x_n = y_n [m]
  T xd = T(0.0);              ///< nominal velocity ẋ_n [m/s]
  FrictionState<T> friction;  ///< friction copy (z [m], h [-]) on the nominal trajectory
  T p = T(0.0);               ///< model pressure, consistent with the applied u [Pa]
};

template <typename T>
struct InnerLoopOutput {
  T u;             ///< command sent to the DAC, within [u_min, u_max] [V]
  T u_demand;      ///< D(w) before the clip [V]
  T w_applied;     ///< w the nominal model was advanced with (w_eff when saturated) [m/s²]
  bool saturated;  ///< u_demand was clipped
};

template <typename T>
class CoprimeInnerLoop {
 public:
  /// `model` is the plant the controller's copy assumes; dt the sample period [s].
  CoprimeInnerLoop(const PlantParams<T>& model, const CoprimeOptions& opt, double dt)
      : opt_(opt), plant_(model), dt_(dt) {
    const T m = model.stage.m;
    a1_ = T(opt.f_s) / m;
    a2_ = model.stage.k / m;
    filtered_ = opt.T_LPF > 0.0;
    // States [w̃, x, ẋ]; input w.
    Eigen::Matrix<T, 3, 3> a = Eigen::Matrix<T, 3, 3>::Zero();
    Eigen::Matrix<T, 3, 1> b = Eigen::Matrix<T, 3, 1>::Zero();
    if (filtered_) {
      a(0, 0) = T(-1.0 / opt.T_LPF);
      b(0) = T(1.0 / opt.T_LPF);
      a(2, 0) = T(1.0);
    } else {
      b(2) = T(1.0);  // ẍ_n driven by w directly; w̃ is set to w after each step
    }
    a(1, 2) = T(1.0);
    a(2, 1) = -a2_;
    a(2, 2) = -a1_;
    full_ = DiscretizeZoh<T, 3>(a, b, dt);
    half_ = DiscretizeZoh<T, 3>(a, b, 0.5 * dt);
    if (!filtered_) {
      full_.phi.col(0).setZero();
      half_.phi.col(0).setZero();
      full_.gamma(0) = T(1.0);
      half_.gamma(0) = T(1.0);
    }
    valve_c_ = plant_.valve().Coefficients(dt);
    friction_c_ = plant_.friction().Coefficients(dt);
    // Sensitivity of u to w through the linear part of p_ref (friction's share is ~1e-3 of it).
    const T dacc = full_.gamma(0) - a2_ * full_.gamma(1) - a1_ * full_.gamma(2);
    const T dp = plant_.PressureFor(full_.gamma(1), dacc, T(0.0));
    du_dw_ = dp / InputGain();
  }

  const CoprimeOptions& options() const { return opt_; }
  const PlantParams<T>& model() const { return plant_.params(); }
  T a1() const { return a1_; }
  T a2() const { return a2_; }
  double dt() const { return dt_; }

  // The precomputed constants of Step, read by the C exporter (io/export_c_source.h) so that the
  // DSP code runs on exactly these values rather than on a recomputation of them.
  const Plant<T>& plant() const { return plant_; }
  const DiscreteLti<T, 3>& full() const { return full_; }  ///< ZOH over dt
  const DiscreteLti<T, 3>& half() const { return half_; }  ///< ZOH over dt/2 (midpoint velocity)
  const ValveCoefficients<T>& valve_coefficients() const { return valve_c_; }
  const FrictionStepCoefficients<T>& friction_coefficients() const { return friction_c_; }
  T du_dw() const { return du_dw_; }  ///< Newton slope of the anti-windup search [V·s²/m]

  /// The model copy at rest at position y0 with the plant's friction at rest.
  InnerLoopState<T> Rest(const T& y0) const {
    InnerLoopState<T> s;
    s.x = y0;
    // Static pressure holding the spring at y0 (friction at rest carries no force).
    s.p = plant_.PressureFor(y0, T(0.0), T(0.0));
    s.w_f = a2_ * y0;
    return s;
  }

  /// w = g_d·(r* − y + y_n) with y_n = s.x (eq. 20).
  T W(const T& r_star, const T& y, const InnerLoopState<T>& s) const {
    return T(opt_.g_d) * (r_star - y + s.x);
  }

  /// u = D(w) for the sample starting now; advances s to the next sample. Never throws.
  InnerLoopOutput<T> Step(InnerLoopState<T>& s, const T& w) const {
    InnerLoopState<T> next;
    const T u_dem = Evaluate(s, w, next);
    const T u_min = model().valve.u_min, u_max = model().valve.u_max;
    InnerLoopOutput<T> out{u_dem, u_dem, w, false};
    if (!(u_dem >= u_min && u_dem <= u_max)) {
      out.saturated = true;
      out.u = (u_dem > u_max) ? u_max : u_min;
      const bool nan_demand = !(u_dem == u_dem);
      if (nan_demand) out.u = T(0.0);  // a NaN demand commands nothing; the copy restarts from w = 0
      if (opt_.anti_windup || nan_demand) {
        // Newton on w ↦ D(w) − u_clip with the constant linear slope: the friction copy's
        // dependence on w is ~1e-3 of the linear part, so three iterations reach ~1e-9 relative.
        T w_eff = nan_demand ? T(0.0) : w;
        T err = nan_demand ? Evaluate(s, w_eff, next) - out.u : u_dem - out.u;
        for (int it = 0; it < 4; ++it) {
          w_eff = w_eff - err / du_dw_;
          err = Evaluate(s, w_eff, next) - out.u;
          if (std::abs(ValueOf(err)) < 1e-12) break;
        }
        out.w_applied = w_eff;
        next.p = plant_.valve().Step(s.p, plant_.valve().EffectiveInput(out.u), valve_c_).p_next;
      }
    }
    s = next;
    return out;
  }

  /// Pressure gain of one sample: ∂p_{k+1}/∂u_k = (1 − a)·K_air [Pa/V].
  T InputGain() const {
    if (valve_c_.ideal) return model().valve.K_air;
    return (T(1.0) - valve_c_.decay) * model().valve.K_air;
  }

  /// p_ref = ((m+T)·ẍ + F_r + k·x)/(4·S_d) at a nominal state, F_r with the instantaneous ż of
  /// the bristle ODE [Pa]. (Step uses the ż of the exponential update instead; see Evaluate.)
  T ReferencePressure(const T& x, const T& xd, const T& xdd, const FrictionState<T>& fr) const {
    return plant_.PressureFor(x, xdd, plant_.friction().Force(fr, xd));
  }

 private:
  // Advances the nominal model and the friction copy over one sample with w held, writes the
  // state at t_{k+1} to `next` (pressure = p_ref(t_{k+1})) and returns the u that gets there.
  T Evaluate(const InnerLoopState<T>& s, const T& w, InnerLoopState<T>& next) const {
    Eigen::Matrix<T, 3, 1> x0(s.w_f, s.x, s.xd);
    const Eigen::Matrix<T, 3, 1> x1 = full_.phi * x0 + full_.gamma * w;
    const T v_mid = half_.phi.row(2).dot(x0) + half_.gamma(2) * w;
    next.w_f = x1(0);
    next.x = x1(1);
    next.xd = x1(2);
    const VelocityTerms<T> at_mid = plant_.friction().Terms(plant_.friction().AbsV(v_mid));
    next.friction = plant_.friction().Step(s.friction, v_mid, at_mid, friction_c_).next;
    const T xdd = -a1_ * next.xd - a2_ * next.x + next.w_f;
    // F_r(t_{k+1}) = σ0·z + σ1·ż + σ2·v at the step end. ż there is taken from the exponential
    // update the copy was just advanced with (λ frozen at the midpoint: ż_end = v_m − λ·z_{k+1}),
    // not re-evaluated at (v_{k+1}, h_{k+1}): that would cost a second set of velocity terms per
    // sample and changes only σ1·ż by O(dt) (σ1 = 0.01 N·s/m: < 1e-4 N even through stiction).
    const T h_mid = T(0.5) * (s.friction.h + next.friction.h);
    const T lambda = model().friction.sigma0 * at_mid.abs_v / plant_.friction().G(at_mid, h_mid);
    const T zdot_end = v_mid - lambda * next.friction.z;
    const T force = model().friction.sigma0 * next.friction.z + model().friction.sigma1 * zdot_end +
                    model().friction.sigma2 * next.xd;
    next.p = plant_.PressureFor(next.x, xdd, force);
    if (valve_c_.ideal) return next.p / model().valve.K_air - model().valve.u_bias;
    return (next.p - valve_c_.decay * s.p) / InputGain() - model().valve.u_bias;
  }

  CoprimeOptions opt_;
  Plant<T> plant_;  // the model copy: eq. (13) as the controller assumes it
  double dt_;
  T a1_, a2_, du_dw_;
  bool filtered_;
  DiscreteLti<T, 3> full_, half_;
  ValveCoefficients<T> valve_c_;
  FrictionStepCoefficients<T> friction_c_;
};

}  // namespace pneutune
