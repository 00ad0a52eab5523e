// SPDX-License-Identifier: MIT
#pragma once
// Exact zero-order-hold discretization of small linear systems x' = A·x + B·u:
// x_{k+1} = Φ·x_k + Γ·u_k with Φ = e^(A·dt), Γ = ∫₀^dt e^(A·s) ds·B, from the exponential of
// the augmented matrix [[A, B], [0, 0]]·dt (Van Loan). The controllers' nominal models are
// linear, so they are advanced exactly rather than by a second integration scheme.

#include <Eigen/Core>
#include <cmath>

#include "pneutune/model/scalar.h"

namespace pneutune {

/// e^M for a small fixed-size matrix: scaling and squaring with a Taylor series. After scaling,
/// ‖M‖∞ ≤ 0.25, where 20 terms leave a truncation error below 0.25^21/21! ≈ 1e-32.
template <typename T, int N>
Eigen::Matrix<T, N, N> ExpmSmall(const Eigen::Matrix<T, N, N>& m) {
  double norm = 0.0;
  for (int i = 0; i < N; ++i) {
    double row = 0.0;
    for (int j = 0; j < N; ++j) row += std::abs(ValueOf(m(i, j)));
    norm = std::max(norm, row);
  }
  int squarings = 0;
  while (norm > 0.25 && squarings < 60) {
    norm *= 0.5;
    ++squarings;
  }
  const Eigen::Matrix<T, N, N> a = m * T(std::ldexp(1.0, -squarings));
  Eigen::Matrix<T, N, N> term = Eigen::Matrix<T, N, N>::Identity();
  Eigen::Matrix<T, N, N> sum = term;
  for (int k = 1; k <= 20; ++k) {
    term = (term * a) * T(1.0 / k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = sum * sum;
  return sum;
}

template <typename T, int N>
struct DiscreteLti {
  Eigen::Matrix<T, N, N> phi;
  Eigen::Matrix<T, N, 1> gamma;
};

/// Φ and Γ of x' = A·x + B·u over dt with u held.
template <typename T, int N>
DiscreteLti<T, N> DiscretizeZoh(const Eigen::Matrix<T, N, N>& a, const Eigen::Matrix<T, N, 1>& b, double dt) {
  Eigen::Matrix<T, N + 1, N + 1> aug = Eigen::Matrix<T, N + 1, N + 1>::Zero();
  aug.template topLeftCorner<N, N>() = a * T(dt);
  aug.template topRightCorner<N, 1>() = b * T(dt);
  const Eigen::Matrix<T, N + 1, N + 1> e = ExpmSmall<T, N + 1>(aug);
  return {e.template topLeftCorner<N, N>(), e.template topRightCorner<N, 1>()};
}

}  // namespace pneutune
