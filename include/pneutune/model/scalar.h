// SPDX-License-Identifier: MIT
#pragma once
// Scalar helpers shared by every model template. They work for double and for any
// autodiff scalar with a value member `a` (ceres::Jet) without including Ceres here.

#include <cmath>
#include <type_traits>

namespace pneutune {

/// The plain value of a scalar: itself for double, the value part for a Jet.
inline double ValueOf(double x) { return x; }
template <typename J, typename = std::enable_if_t<!std::is_arithmetic_v<J>>>
double ValueOf(const J& j) {
  return ValueOf(j.a);
}

/// True if x carries no derivative: always for double; for a Jet (member `v`, indexable with
/// size()), if every derivative component is zero.
inline bool HasZeroDerivative(double) { return true; }
template <typename J, typename = std::enable_if_t<!std::is_arithmetic_v<J>>>
bool HasZeroDerivative(const J& j) {
  for (int i = 0; i < static_cast<int>(j.v.size()); ++i) {
    if (j.v[i] != 0.0) return false;
  }
  return true;
}

/// |x| smoothed as sqrt(x² + eps²). The plain |x| has an undefined derivative at 0 and
/// |x|^n (n < 1) an infinite one; this form is analytic everywhere. eps is *not*
/// subtracted: with n ≤ 0.5 that would bring the infinite slope back at 0.
template <typename T>
T SmoothAbs(const T& x, double eps) {
  using std::sqrt;
  return sqrt(x * x + T(eps * eps));
}

/// φ(q) = (1 − e^(−q))/q and ψ(q) = (q − 1 + e^(−q))/q², the averages that the exact
/// solution of a first-order lag over one step needs. Series below q = 0.01, where the closed
/// forms lose digits to cancellation (truncation error < q^6/5040 ≈ 2e-16 there).
template <typename T>
void LagAverages(const T& q, T& phi, T& psi) {
  using std::expm1;
  if (ValueOf(q) < 1e-2) {
    phi = 1.0 + q * (-1.0 / 2 + q * (1.0 / 6 + q * (-1.0 / 24 + q * (1.0 / 120 + q * (-1.0 / 720)))));
    psi = 1.0 / 2 + q * (-1.0 / 6 + q * (1.0 / 24 + q * (-1.0 / 120 + q * (1.0 / 720 + q * (-1.0 / 5040)))));
  } else {
    phi = -expm1(-q) / q;
    psi = (T(1.0) - phi) / q;
  }
}

/// The three coefficients of the exact first-order lag over one step of normalised length
/// q = λ·dt ≥ 0, given q and 1/q: decay = e^(−q), φ(q) and ψ(q) as in LagAverages (same values
/// to rounding). exp replaces expm1 where 1 − e^(−q) has no cancellation (q ≥ 0.5:
/// 1 − e^(−q) ≥ 0.39, at most 1.3 ulp lost); the series of LagAverages serves q < 1e-2.
template <typename T>
void LagCoefficients(const T& q, const T& inv_q, T& decay, T& phi, T& psi) {
  using std::exp;
  using std::expm1;
  const double qv = ValueOf(q);
  if (qv < 1e-2) {
    LagAverages(q, phi, psi);
    decay = T(1.0) - q * phi;
    return;
  }
  if (qv < 0.5) {
    const T em1 = expm1(-q);
    decay = em1 + 1.0;
    phi = -em1 * inv_q;
  } else {
    decay = exp(-q);
    phi = (T(1.0) - decay) * inv_q;
  }
  psi = (T(1.0) - phi) * inv_q;
}

/// Same, computing 1/q itself.
template <typename T>
void LagCoefficients(const T& q, T& decay, T& phi, T& psi) {
  LagCoefficients(q, ValueOf(q) < 1e-2 ? T(0.0) : T(1.0) / q, decay, phi, psi);
}

}  // namespace pneutune
