// SPDX-License-Identifier: MIT
#pragma once
// Velocity (and acceleration) estimates from the sampled, noisy position: the controllers never
// read the true velocity. Both filters are discretized with the bilinear (Tustin) map, which keeps
// them stable for any cut-off·dt and, unlike a held-input discretization, adds no half-sample lag.

#include <cmath>

namespace pneutune {

/// First-order pseudo-differentiator ẏ ≈ h_d·s/(s + h_d)·y, realized as x' = h_d·(y − x),
/// ẏ_est = h_d·(y − x). State: x and the previous input.
template <typename T>
class PseudoDifferentiator {
 public:
  struct State {
    T x = T(0.0);       ///< low-passed y [m]
    T y_prev = T(0.0);  ///< previous input [m]
  };

  /// h_d [rad/s], dt [s].
  PseudoDifferentiator(double h_d, double dt)
      : h_d_(h_d),
        c_keep_((1.0 - 0.5 * h_d * dt) / (1.0 + 0.5 * h_d * dt)),
        c_in_(0.5 * h_d * dt / (1.0 + 0.5 * h_d * dt)) {}

  /// A filter at rest on y0 (ẏ_est = 0).
  State Rest(const T& y0) const { return {y0, y0}; }

  // Coefficients of Update, for the C exporter.
  double h_d() const { return h_d_; }
  double c_keep() const { return c_keep_; }
  double c_in() const { return c_in_; }

  /// Feeds the next sample; returns ẏ_est at that sample [m/s].
  T Update(State& s, const T& y) const {
    s.x = T(c_keep_) * s.x + T(c_in_) * (y + s.y_prev);
    s.y_prev = y;
    return T(h_d_) * (y - s.x);
  }

 private:
  double h_d_, c_keep_, c_in_;
};

/// Critically damped second-order state-variable filter: x1'' = ω²·(y − x1) − 2ω·x1',
/// ẏ_est = x1' (ω²·s/(s+ω)²) and ÿ_est = ω²·(y − x1) − 2ω·x1' (ω²·s²/(s+ω)²).
template <typename T>
class StateVariableFilter2 {
 public:
  struct State {
    T x1 = T(0.0), x2 = T(0.0);  ///< filtered y [m], its rate [m/s]
    T y_prev = T(0.0);
  };
  struct Output {
    T ydot, yddot;
  };

  /// ω [rad/s], dt [s]. Tustin: x_{k+1} = (I − A·dt/2)⁻¹[(I + A·dt/2)·x_k + B·dt/2·(y_k + y_{k+1})].
  StateVariableFilter2(double omega, double dt) : w_(omega) {
    const double h = 0.5 * dt;
    // A = [[0, 1], [−ω², −2ω]], B = [0, ω²].
    const double a11 = 1.0, a12 = -h, a21 = h * w_ * w_, a22 = 1.0 + 2.0 * h * w_;  // I − A·h
    const double det = a11 * a22 - a12 * a21;
    const double i11 = a22 / det, i12 = -a12 / det, i21 = -a21 / det, i22 = a11 / det;
    const double p11 = 1.0, p12 = h, p21 = -h * w_ * w_, p22 = 1.0 - 2.0 * h * w_;  // I + A·h
    m11_ = i11 * p11 + i12 * p21;
    m12_ = i11 * p12 + i12 * p22;
    m21_ = i21 * p11 + i22 * p21;
    m22_ = i21 * p12 + i22 * p22;
    g1_ = i12 * h * w_ * w_;
    g2_ = i22 * h * w_ * w_;
  }

  State Rest(const T& y0) const { return {y0, T(0.0), y0}; }

  // Coefficients of Update, for the C exporter: x_{k+1} = M·x_k + g·(y_k + y_{k+1}).
  double omega() const { return w_; }
  double m11() const { return m11_; }
  double m12() const { return m12_; }
  double m21() const { return m21_; }
  double m22() const { return m22_; }
  double g1() const { return g1_; }
  double g2() const { return g2_; }

  Output Update(State& s, const T& y) const {
    const T u = y + s.y_prev;
    const T x1 = T(m11_) * s.x1 + T(m12_) * s.x2 + T(g1_) * u;
    const T x2 = T(m21_) * s.x1 + T(m22_) * s.x2 + T(g2_) * u;
    s.x1 = x1;
    s.x2 = x2;
    s.y_prev = y;
    return {x2, T(w_ * w_) * (y - x1) - T(2.0 * w_) * x2};
  }

 private:
  double w_;
  double m11_, m12_, m21_, m22_, g1_, g2_;
};

}  // namespace pneutune
