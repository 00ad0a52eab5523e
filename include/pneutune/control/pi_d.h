// SPDX-License-Identifier: MIT
#pragma once
// Baseline 1 of the paper's comparison (Aoki et al. [20]): PI-D on the right coprime
// factorization inner loop. PI acts on the error, D on the measured output (no derivative kick):
//     r* = Kp·e + Ki·∫e dt − Kd·ẏ_est,   w = g_d·(r* − y + y_n),   u = D(w).
// The inner loop is the one of coprime_inner_loop.h; T_LPF = 0 is the unfiltered factorization
// of [20] (the filter Q came later, [21]). With the model copy consistent with the clipped u,
// the integrator is frozen while the valve saturates in the direction the error pushes.

#include "pneutune/control/controller_output.h"
#include "pneutune/control/coprime_inner_loop.h"
#include "pneutune/control/gains.h"
#include "pneutune/control/pseudo_differentiator.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

template <typename T>
struct PiDState {
  typename PseudoDifferentiator<T>::State diff;
  InnerLoopState<T> inner;
  T integral = T(0.0);     ///< Ki·∫e dt [m]
  int saturated_sign = 0;  ///< sign of the clipped u at the previous sample, 0 if not clipped
};

template <typename T>
class PiD {
 public:
  PiD(const PiDGains& g, const PlantParams<T>& model, double dt)
      : g_(g),
        inner_(model, CoprimeOptions{g.g_d, g.f_s, g.T_LPF, g.anti_windup}, dt),
        diff_(g.h_d, dt),
        dt_(dt) {}

  const PiDGains& gains() const { return g_; }
  const CoprimeInnerLoop<T>& inner() const { return inner_; }
  const PseudoDifferentiator<T>& differentiator() const { return diff_; }
  double dt() const { return dt_; }

  PiDState<T> Rest(const T& y0) const {
    PiDState<T> s;
    s.diff = diff_.Rest(y0);
    s.inner = inner_.Rest(y0);
    return s;
  }

  ControllerOutput<T> Step(PiDState<T>& st, double /*t*/, const T& r, const T& /*rdot*/, const T& /*rddot*/,
                           const T& y_meas) const {
    const T ydot = diff_.Update(st.diff, y_meas);
    const T e = r - y_meas;
    // Conditional integration: no integration that would push further into the clip.
    const int e_sign = (e > T(0.0)) ? 1 : ((e < T(0.0)) ? -1 : 0);
    if (!(g_.anti_windup && st.saturated_sign != 0 && st.saturated_sign == e_sign)) {
      st.integral = st.integral + T(g_.Ki * dt_) * e;
    }
    ControllerOutput<T> out{};
    out.r_star = T(g_.Kp) * e + st.integral - T(g_.Kd) * ydot;
    out.y_n = st.inner.x;
    out.e_lo = T(-INFINITY);
    out.e_hi = T(INFINITY);
    const InnerLoopOutput<T> in = inner_.Step(st.inner, inner_.W(out.r_star, y_meas, st.inner));
    out.u = in.u;
    out.u_demand = in.u_demand;
    out.saturated = in.saturated;
    st.saturated_sign = in.saturated ? ((in.u_demand > T(0.0)) ? 1 : -1) : 0;
    return out;
  }

 private:
  PiDGains g_;
  CoprimeInnerLoop<T> inner_;
  PseudoDifferentiator<T> diff_;
  double dt_;
};

}  // namespace pneutune
