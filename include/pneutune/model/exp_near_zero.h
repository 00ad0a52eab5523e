// SPDX-License-Identifier: MIT
#pragma once
// e^x for the friction's small exponents, inline.
//
// Why not std::exp: near rest, where 83 % of a closed-loop run's samples are, two of the friction
// step's exponentials have small arguments: the film's half-step decay e^(−dt/(2·τ_h)), |x| ≤
// 5e-3 at 0.1 ms, and the Stribeck factor e^(−√(|v|/vs)), |x| ≤ 1/32 below |v| = vs/1024. The
// plant and the controller's model copy take four of them per sample, each an out-of-line call
// through the C library's error-checking wrapper. For |x| ≤ 1/32 the Taylor series to x^8 leaves
// a remainder below |x|^9/9! = 8e-20 (relative, since e^x ≥ 0.97 there), far under half an ulp;
// evaluated as below it is within 0.57 ulp of e^x (0.52 measured; the GNU C library's exp is within 0.51).
// It is not the C library's function: the two differ, by one ulp, for 0.13 % of arguments with
// |x| ≤ 5e-3 and 0.8 % with |x| ≤ 1/32 (measured). In the friction those bits are absorbed
// (E scales Fs − Fc − h·Fs, a small part of g: 1/41 of it with Table 2; the decay scales h − h_ss):
// the shipped logs are still reproduced bit for bit. Larger arguments go to std::exp.

#include <cmath>
#include <type_traits>

namespace pneutune {

/// Largest |x| that ExpNearZero evaluates by its series.
inline constexpr double kExpSeriesRange = 1.0 / 32.0;

/// e^x: by the series to x^8 for |x| ≤ 1/32, else std::exp.
inline double ExpNearZero(double x) {
  if (!(std::abs(x) <= kExpSeriesRange)) return std::exp(x);
  // 1 + (x + x²·(b + x²·c + x⁴·d)) with b, c, d the pairs of coefficients: the pairs and the
  // powers are formed side by side (Estrin), so the result waits on 5 multiply-adds where Horner's
  // rule waits on 9 (the friction step is bound by its chain of dependent operations, not by
  // their number). The 1 is added last, so that the one large rounding is the final one.
  const double x2 = x * x;
  const double x4 = x2 * x2;
  const double b = 1.0 / 2 + x * (1.0 / 6);
  const double c = 1.0 / 24 + x * (1.0 / 120);
  const double d = 1.0 / 720 + x * (1.0 / 5040);
  return 1.0 + (x + x2 * ((b + x2 * c) + x4 * (d + x2 * (1.0 / 40320))));
}

/// e^x for an autodiff scalar (member a: value, v: derivatives): value ExpNearZero(a) and
/// derivative e^a·v, formed as ceres::Jet's exp forms it.
template <typename J, typename = std::enable_if_t<!std::is_arithmetic_v<J>>>
J ExpNearZero(const J& x) {
  J r = x;
  r.a = ExpNearZero(x.a);
  r.v = r.a * x.v;
  return r;
}

}  // namespace pneutune
