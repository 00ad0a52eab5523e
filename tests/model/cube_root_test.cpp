// SPDX-License-Identifier: MIT
// CubeRoot against the long-double cube root (within one ulp anywhere), its polynomial against
// the Chebyshev interpolant recomputed here, and its Jet derivative against the exact one.

#include "pneutune/model/cube_root.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <iterator>
#include <limits>
#include <random>
#include <vector>

namespace pneutune {
namespace {

// Positive normal doubles with uniformly random bits (every exponent equally likely), then the
// range the film model feeds it, (|v|/vb)² for 1e-9 m/s ≤ |v| ≤ vb = 5 mm/s.
std::vector<double> Arguments() {
  std::mt19937_64 gen(20261218);
  std::vector<double> xs;
  while (xs.size() < 400000) {
    const double x = std::bit_cast<double>(gen() & 0x7fffffffffffffffULL);
    if (std::isnormal(x)) xs.push_back(x);
  }
  std::uniform_real_distribution<double> log_speed(std::log(1e-9), std::log(5e-3));
  for (int i = 0; i < 400000; ++i) {
    const double r = std::exp(log_speed(gen)) / 5e-3;
    xs.push_back(r * r);
  }
  for (double x : {1.0, 0.5, 2.0, 8.0, 0.125, 27.0, 1e-300, 1e300, std::numeric_limits<double>::min(),
                   std::numeric_limits<double>::max()}) {
    xs.push_back(x);
  }
  return xs;
}

// The header's coefficients are the degree-5 Chebyshev interpolant of ∛m on [1, 2]: interpolate
// at the 6 Chebyshev nodes, convert Σ a_j·T_j(2m − 3) to powers of m, all in long double. The
// conversion multiplies by up to 3^5 = 243 with alternating signs, so the long-double result
// carries ~243·6 ulp(long double) ≈ 1.5e-16 of absolute error; compared after rounding to double,
// each coefficient must agree within that plus half an ulp of the coefficient.
std::vector<long double> ChebyshevCubeRootInterpolant(int degree) {
  const int n = degree + 1;
  const long double pi = 3.141592653589793238462643383279502884L;
  std::vector<long double> a(n, 0.0L);  // Chebyshev coefficients in t = 2m − 3 ∈ [−1, 1]
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < n; ++k) {
      const long double theta = pi * (k + 0.5L) / n;
      a[j] += std::cbrt(1.5L + 0.5L * std::cos(theta)) * std::cos(j * theta);
    }
    a[j] *= (j == 0 ? 1.0L : 2.0L) / n;
  }
  std::vector<std::vector<long double>> T(n, std::vector<long double>(n, 0.0L));  // T_j in powers of t
  T[0][0] = 1.0L;
  if (n > 1) T[1][1] = 1.0L;
  for (int j = 2; j < n; ++j) {
    for (int i = 0; i < n; ++i) T[j][i] = 2.0L * (i > 0 ? T[j - 1][i - 1] : 0.0L) - T[j - 2][i];
  }
  std::vector<long double> in_t(n, 0.0L), in_m(n, 0.0L);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) in_t[i] += a[j] * T[j][i];
  }
  for (int i = 0; i < n; ++i) {  // (2m − 3)^i = Σ_k C(i,k)·2^k·(−3)^(i−k)·m^k
    long double binom = 1.0L;
    for (int k = 0; k <= i; ++k) {
      in_m[k] += in_t[i] * binom * std::pow(2.0L, k) * std::pow(-3.0L, i - k);
      binom = binom * (i - k) / (k + 1);
    }
  }
  return in_m;
}

TEST(CubeRoot, PolynomialIsTheChebyshevInterpolant) {
  const std::vector<long double> c = ChebyshevCubeRootInterpolant(5);
  ASSERT_EQ(c.size(), std::size(kCubeRootPolynomial));
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double mine = kCubeRootPolynomial[i];
    const double half_ulp = 0.5 * (std::nextafter(std::fabs(mine), INFINITY) - std::fabs(mine));
    EXPECT_NEAR(mine, static_cast<double>(c[i]), half_ulp + 1.5e-16)
        << "c" << i << " recomputed: " << std::setprecision(17) << static_cast<double>(c[i]);
  }
  // The interpolant's own error is what the Halley step must absorb: 1.8e-6 relative.
  double worst = 0.0;
  for (int k = 0; k <= 10000; ++k) {
    const long double m = 1.0L + k / 10000.0L;
    long double p = 0.0L;
    for (std::size_t i = c.size(); i-- > 0;) p = p * m + c[i];
    worst = std::max(worst, static_cast<double>(std::fabs(p / std::cbrt(m) - 1.0L)));
  }
  EXPECT_LT(worst, 2e-6);
  EXPECT_GT(worst, 1e-6);  // and the check is live: a lower degree or a typo would move it
}

// One Halley step from 1.8e-6 leaves ~(1.8e-6)³ = 6e-18 of truncation; the step's own rounding is
// ~0.5 ulp in the final subtraction plus a third of y0³'s ≤ 1.5 ulp, so within 1 ulp overall
// (0.95 measured). The exact cube root is taken in long double (64-bit mantissa on x86, 11 bits
// beyond double); where long double is double, its own rounding adds 1 ulp to the bound.
TEST(CubeRoot, WithinOneUlpOfTheExactCubeRoot) {
  const bool extended = std::numeric_limits<long double>::digits > std::numeric_limits<double>::digits;
  const double bound = extended ? 1.0 : 2.0;
  double worst = 0.0;
  for (double x : Arguments()) {
    const long double exact = std::cbrt(static_cast<long double>(x));
    const double got = CubeRoot(x);
    const double ulp = std::nextafter(static_cast<double>(exact), INFINITY) - static_cast<double>(exact);
    worst = std::max(worst, static_cast<double>(std::fabs(static_cast<long double>(got) - exact) / ulp));
  }
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst, 0.0);  // the comparison itself is live: the polynomial is not exact
}

TEST(CubeRoot, ArgumentsOutsideTheNormalRangeAreTheLibrarys) {
  const double denorm = std::numeric_limits<double>::denorm_min();
  for (double x : {0.0, -0.0, -8.0, -1e-300, denorm, 3.0 * denorm, std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity()}) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(CubeRoot(x)), std::bit_cast<std::uint64_t>(std::cbrt(x))) << x;
  }
  EXPECT_TRUE(std::isnan(CubeRoot(std::numeric_limits<double>::quiet_NaN())));
}

TEST(CubeRoot, JetValueAndDerivative) {
  using Jet = ceres::Jet<double, 2>;
  for (double a : {1e-12, 3.7e-5, 0.5, 1.0, 7.0}) {
    Jet x(a, 0);
    x.v[1] = -2.5;
    const Jet mine = CubeRoot(x);
    EXPECT_EQ(mine.a, CubeRoot(a)) << a;
    // d∛x/dx = 1/(3·x^(2/3)), to the rounding of the three operations that form it.
    const double exact = 1.0 / (3.0 * std::pow(static_cast<long double>(a), 2.0L / 3.0L));
    EXPECT_NEAR(mine.v[0], exact, 4e-16 * exact) << a;
    EXPECT_EQ(mine.v[1], -2.5 * mine.v[0]) << a;
  }
}

}  // namespace
}  // namespace pneutune
