// SPDX-License-Identifier: MIT
#pragma once
// Baseline 2 of the paper's comparison (Ishii et al. [18, 19]): PDD2 on the valve voltage,
// designed on a linear mass-spring-damper-valve approximation of the stage,
//     y/u ≈ 4·S_d·K_air / ((m·s² + f_s·s + k)·(T_air·s + 1)),
// with no friction model and no inner loop:
//     u = Kp·e + Kd·ė + Kdd·ë,   ė = ṙ − ẏ_est,   ë = r̈ − ÿ_est,
// ẏ_est, ÿ_est from a critically damped second-order state-variable filter of the measured y
// (derivatives on the output, so a step in r does not kick u). Clipped to the DAC range.

#include <cmath>

#include "pneutune/control/controller_output.h"
#include "pneutune/control/gains.h"
#include "pneutune/control/pseudo_differentiator.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/model/scalar.h"

namespace pneutune {

template <typename T>
struct PdD2State {
  typename StateVariableFilter2<T>::State filter;
};

/// Gains placing the three closed-loop poles of the linear model at −ω (triple pole):
/// T_air·s³ + (1 + a·T_air + b·Kdd)·s² + (a + b·Kd)·s + b·Kp = T_air·(s + ω)³ with a = f_s/m,
/// b = 4·S_d·K_air/m (k neglected). Returns Kp, Kd, Kdd; h_d left at its default.
template <typename T>
PdD2Gains PdD2PolePlacement(const PlantParams<T>& model, double f_s, double omega) {
  const double m = ValueOf(model.stage.m), ta = ValueOf(model.valve.T_air);
  const double a = f_s / m, b = 4.0 * ValueOf(model.stage.S_d) * ValueOf(model.valve.K_air) / m;
  PdD2Gains g;
  g.Kp = ta * omega * omega * omega / b;
  g.Kd = (3.0 * ta * omega * omega - a) / b;
  g.Kdd = (3.0 * ta * omega - 1.0 - a * ta) / b;
  return g;
}

template <typename T>
class PdD2 {
 public:
  PdD2(const PdD2Gains& g, const PlantParams<T>& model, double dt)
      : g_(g), filter_(g.h_d, dt), u_min_(model.valve.u_min), u_max_(model.valve.u_max) {}

  const PdD2Gains& gains() const { return g_; }
  const StateVariableFilter2<T>& filter() const { return filter_; }
  const T& u_min() const { return u_min_; }
  const T& u_max() const { return u_max_; }

  PdD2State<T> Rest(const T& y0) const { return {filter_.Rest(y0)}; }

  ControllerOutput<T> Step(PdD2State<T>& st, double /*t*/, const T& r, const T& rdot, const T& rddot,
                           const T& y_meas) const {
    const typename StateVariableFilter2<T>::Output d = filter_.Update(st.filter, y_meas);
    ControllerOutput<T> out{};
    out.u_demand = T(g_.Kp) * (r - y_meas) + T(g_.Kd) * (rdot - d.ydot) + T(g_.Kdd) * (rddot - d.yddot);
    out.u = out.u_demand;
    if (!(out.u >= u_min_)) out.u = u_min_;  // also catches NaN
    if (out.u > u_max_) out.u = u_max_;
    out.saturated = !(out.u == out.u_demand);
    out.r_star = T(0.0);
    out.s = T(0.0);
    out.y_n = y_meas;
    out.e_lo = T(-INFINITY);
    out.e_hi = T(INFINITY);
    return out;
  }

 private:
  PdD2Gains g_;
  StateVariableFilter2<T> filter_;
  T u_min_, u_max_;
};

}  // namespace pneutune
