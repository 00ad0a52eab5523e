// SPDX-License-Identifier: MIT
// ExpNearZero against the long-double exponential (series range) and std::exp (outside it), and
// its Jet derivative.

#include "pneutune/model/exp_near_zero.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace pneutune {
namespace {

// In the series range the result is 1 + (x + x²·Q) with x + x²·Q ≈ x: the last addition rounds
// once (0.5 ulp), and x + x²·Q, at most 1.02·|x| ≤ 0.032 of the result, carries at most ~2 ulp of
// its own size (its roundings, each damped by the powers of x that follow), i.e. ≤ 0.064 ulp of
// the result; the truncated x^9/9! is 7e-4 ulp. So 0.57 ulp. Where long double is double, the
// reference's own rounding adds 1 ulp.
TEST(ExpNearZero, WithinHalfAnUlpAndABitOfTheExactExponential) {
  const bool extended = std::numeric_limits<long double>::digits > std::numeric_limits<double>::digits;
  const double bound = extended ? 0.57 : 1.57;
  std::mt19937_64 gen(20261218);
  double worst = 0.0;
  for (double range : {5e-3, kExpSeriesRange}) {  // the film's half-step decays, then the whole range
    std::uniform_real_distribution<double> d(-range, range);
    for (int i = 0; i < 1000000; ++i) {
      const double x = i < 4 ? std::array<double, 4>{0.0, -0.0, range, -range}[i] : d(gen);
      const long double exact = std::exp(static_cast<long double>(x));
      const double ulp = std::nextafter(static_cast<double>(exact), INFINITY) - static_cast<double>(exact);
      worst = std::max(worst, static_cast<double>(std::fabs(ExpNearZero(x) - exact) / ulp));
    }
  }
  EXPECT_LE(worst, bound);
  EXPECT_GT(worst, 0.0);
  EXPECT_EQ(ExpNearZero(0.0), 1.0);
}

TEST(ExpNearZero, ArgumentsOutsideTheSeriesRangeAreTheLibrarys) {
  const double inf = std::numeric_limits<double>::infinity();
  for (double x : {std::nextafter(kExpSeriesRange, 1.0), -std::nextafter(kExpSeriesRange, 1.0), 0.5, -7.6,
                   700.0, -745.0, inf, -inf}) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(ExpNearZero(x)), std::bit_cast<std::uint64_t>(std::exp(x))) << x;
  }
  EXPECT_TRUE(std::isnan(ExpNearZero(std::numeric_limits<double>::quiet_NaN())));
}

TEST(ExpNearZero, JetValueAndDerivative) {
  using Jet = ceres::Jet<double, 2>;
  for (double a : {-0.03, -2.5e-6, 0.0, 0.004, 0.5}) {
    Jet x(a, 0);
    x.v[1] = -2.5;
    const Jet e = ExpNearZero(x);
    EXPECT_EQ(e.a, ExpNearZero(a)) << a;
    EXPECT_EQ(e.v[0], e.a) << a;  // d e^x/dx = e^x
    EXPECT_EQ(e.v[1], -2.5 * e.a) << a;
    EXPECT_NEAR(e.a, std::exp(a), 1.2e-16 * std::exp(a)) << a;
  }
}

}  // namespace
}  // namespace pneutune
