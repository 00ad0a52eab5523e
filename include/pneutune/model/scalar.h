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
    phi = T(1.0) + q * (T(-1.0 / 2) + q * (T(1.0 / 6) + q * (T(-1.0 / 24) + q * (T(1.0 / 120) + q * T(-1.0 / 720)))));
    psi = T(1.0 / 2) + q * (T(-1.0 / 6) + q * (T(1.0 / 24) + q * (T(-1.0 / 120) + q * (T(1.0 / 720) + q * T(-1.0 / 5040)))));
  } else {
    phi = -expm1(-q) / q;
    psi = (T(1.0) - phi) / q;
  }
}

}  // namespace pneutune
