// SPDX-License-Identifier: MIT
#pragma once
// ∛x for the film's steady state h_ss ∝ (|v|/vb)^(2/3), inline.
//
// Why not std::cbrt: the C library's cube root is an out-of-line call, and the closed loop takes
// two per sample (plant and controller copy). This one is branch-light straight-line arithmetic
// that also has a C twin in the exported DSP controller, so the firmware and the simulator get the
// same bits from any C library.
//
// Method (the textbook argument reduction plus Halley's iteration):
//   x = m·2^e, m ∈ [1, 2) taken apart by bit arithmetic; e = 3q + r with r ∈ {0, 1, 2};
//   w = m·2^r ∈ [1, 8) (exact), so ∛x = ∛w·2^q and the scale 2^q is exact for normal x.
//   y0 = P(m)·2^(r/3), P the degree-5 Chebyshev interpolant of ∛m on [1, 2] (relative error
//   1.8e-6; tests/model/cube_root_test.cpp recomputes the coefficients in long double and checks
//   these), then one Halley step on y³ = w, y1 = y0 − y0·(y0³ − w)/(2·y0³ + w): cubic
//   convergence takes 1.8e-6 to ~1e-17, below the rounding of the step itself, which is written
//   as a small correction to y0 so that the rounding of y0³ enters only one third-weighted.
// Measured against long double: within 0.95 ulp of the exact cube root.
// Zero, subnormal, negative and non-finite arguments go to std::cbrt.

#include <bit>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "pneutune/model/scalar.h"

namespace pneutune {

/// Coefficients c0 … c5 of P(m) = Σ c_i·m^i ≈ ∛m on [1, 2] (Chebyshev interpolant, degree 5).
inline constexpr double kCubeRootPolynomial[6] = {0.47514693623890175,  0.83174314424793372,
                                                  -0.46029772676962477, 0.19665479701360342,
                                                  -0.04831832068166203, 0.0050729533252776111};

/// 2^(r/3) for r = 0, 1, 2: the cube root of the reduction's power of two.
inline constexpr double kCubeRootOfPow2[3] = {1.0, 1.2599210498948731648, 1.5874010519681994748};

/// ∛x within one ulp of the exact cube root.
inline double CubeRoot(double x) {
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  const int biased = static_cast<int>(bits >> 52);  // sign bit included: negative x fails below
  if (biased < 1 || biased > 2046) return std::cbrt(x);
  const int e = biased - 1023;         // x = m·2^e, m in [1, 2)
  const int q = (e + 1026) / 3 - 342;  // ⌊e/3⌋ (e + 1026 > 0, so / truncates downwards)
  const int r = e - 3 * q;             // 0, 1 or 2
  const double m = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL);
  constexpr double kPow2[3] = {1.0, 2.0, 4.0};
  const double w = m * kPow2[r];
  const double* c = kCubeRootPolynomial;
  const double p = c[0] + m * (c[1] + m * (c[2] + m * (c[3] + m * (c[4] + m * c[5]))));
  const double y0 = p * kCubeRootOfPow2[r];
  const double t = y0 * y0 * y0;
  const double y1 = y0 - y0 * (t - w) / (2.0 * t + w);
  // |q| ≤ 341 keeps 2^q normal, so the product is exact.
  const double scale = std::bit_cast<double>(static_cast<std::uint64_t>(1023 + q) << 52);
  return y1 * scale;
}

/// ∛x for an autodiff scalar (member a: value, v: derivatives): the value of CubeRoot and the
/// derivative 1/(3·∛(x²)).
template <typename J, typename = std::enable_if_t<!std::is_arithmetic_v<J>>>
J CubeRoot(const J& x) {
  J r = x;
  r.a = CubeRoot(x.a);
  r.v = x.v * (1.0 / (3.0 * CubeRoot(x.a * x.a)));
  return r;
}

}  // namespace pneutune
