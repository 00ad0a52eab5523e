#pragma once
// ∛x for the film's steady state h_ss ∝ (|v|/vb)^(2/3), inline.
//
// Why not std::cbrt: the C library's cube root is an out-of-line call that itself calls frexp and
// ldexp, and the closed loop takes two per sample (plant and controller copy): 24 ns each, 8 % of a
// PPC-SMC run. This is the same algorithm (glibc's sysdeps/ieee754/dbl-64/s_cbrt.c by D. Alboth and
// U. Drepper, 1997, LGPL-2.1-or-later; the polynomial and factors are theirs: a degree-6 polynomial for the
// mantissa in [0.5, 1), one Halley step, a factor 2^(e mod 3)/3 and the exponent e/3), written
// with the same operations in the same order, but with the exponent taken apart and put back by
// bit arithmetic, which is exact for normal numbers. So it returns glibc's values bit for bit
// (tested on glibc) and is within glibc's stated 4 ulp of the exact root (3.2 ulp at worst in the
// test, against long double). Zero,
// subnormal, negative and non-finite arguments go to std::cbrt.

#include <bit>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "pneutune/model/scalar.h"

namespace pneutune {

/// ∛x; bit-identical to glibc's cbrt (≤ 4 ulp from the exact cube root).
inline double CubeRoot(double x) {
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  const int biased = static_cast<int>(bits >> 52);  // sign bit included: negative x fails below
  if (biased < 1 || biased > 2046) return std::cbrt(x);
  const int xe = biased - 1022;  // x = xm·2^xe with xm in [0.5, 1)
  const double xm = std::bit_cast<double>((bits & 0x000fffffffffffffULL) | 0x3fe0000000000000ULL);
  constexpr double kCbrt2 = 1.2599210498948731648;     // 2^(1/3)
  constexpr double kSqrCbrt2 = 1.5874010519681994748;  // 2^(2/3)
  constexpr double kFactor[5] = {1.0 / kSqrCbrt2, 1.0 / kCbrt2, 1.0, kCbrt2, kSqrCbrt2};
  const double u = 0.354895765043919860 +
                   (1.50819193781584896 +
                    (-2.11499494167371287 +
                     (2.44693122563534430 +
                      (-1.83469277483613086 + (0.784932344976639262 - 0.145263899385486377 * xm) * xm) * xm) *
                         xm) *
                        xm) *
                       xm;
  const double t2 = u * u * u;
  const double ym = u * (t2 + 2.0 * xm) / (2.0 * t2 + xm) * kFactor[2 + xe % 3];
  // ym·2^(xe/3): |xe/3| ≤ 341 keeps the scale and the result normal, so the product is exact.
  const double scale = std::bit_cast<double>(static_cast<std::uint64_t>(1023 + xe / 3) << 52);
  return ym * scale;
}

/// ∛x for an autodiff scalar (member a: value, v: derivatives): the value of CubeRoot and the
/// derivative 1/(3·∛(x²)) formed as ceres::Jet's cbrt forms it, so fits see the same numbers.
template <typename J, typename = std::enable_if_t<!std::is_arithmetic_v<J>>>
J CubeRoot(const J& x) {
  J r = x;
  r.a = CubeRoot(x.a);
  r.v = x.v * (1.0 / (3.0 * CubeRoot(x.a * x.a)));
  return r;
}

}  // namespace pneutune
