// CubeRoot against the C library's cube root (the same algorithm: equal bit for bit on glibc)
// and against the long-double cube root (within one ulp anywhere), and its Jet derivative
// against ceres::Jet's cbrt.

#include "pneutune/model/cube_root.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

namespace pneutune {
namespace {

// glibc up to 2.40 computes cbrt with the algorithm CubeRoot copies (later versions may not).
#if defined(__GLIBC__) && __GLIBC__ == 2 && __GLIBC_MINOR__ <= 40
constexpr bool kLibraryIsGlibcCbrt = true;
#else
constexpr bool kLibraryIsGlibcCbrt = false;
#endif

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

TEST(CubeRoot, EqualsGlibcCbrtBitForBit) {
  if (!kLibraryIsGlibcCbrt) GTEST_SKIP() << "holds for glibc's cube root up to 2.40; this C library differs";
  int differ = 0;
  for (double x : Arguments()) {
    if (std::bit_cast<std::uint64_t>(CubeRoot(x)) != std::bit_cast<std::uint64_t>(std::cbrt(x))) ++differ;
  }
  EXPECT_EQ(differ, 0);
}

// glibc lists its double cbrt as within 4 ulp on x86-64 (libm-test-ulps; 3.2 ulp is the worst of
// these arguments). The exact cube root is taken in long double (64-bit mantissa on x86, 11 bits
// beyond double); where long double is double, its own rounding adds 1 ulp to the bound.
TEST(CubeRoot, WithinFourUlpOfTheExactCubeRoot) {
  const bool extended = std::numeric_limits<long double>::digits > std::numeric_limits<double>::digits;
  const double bound = extended ? 4.0 : 5.0;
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
    if (kLibraryIsGlibcCbrt) {  // then a fit's Jets carry exactly what ceres::cbrt gave them
      const Jet ceres_cbrt = ceres::cbrt(x);
      EXPECT_EQ(mine.a, ceres_cbrt.a) << a;
      EXPECT_EQ(mine.v[0], ceres_cbrt.v[0]) << a;
      EXPECT_EQ(mine.v[1], ceres_cbrt.v[1]) << a;
    }
  }
}

}  // namespace
}  // namespace pneutune
