// SPDX-License-Identifier: MIT
// The portable noise stream: the engine is the one the standard specifies, the stream for seed 1
// is the golden one, the draws are standard normal, and the closed loop's LVDT noise is this
// stream.
//
// Golden values: derived once by an independent implementation of MT19937-64 after Matsumoto &
// Nishimura's reference mt19937-64.c (init_genrand64(1), genrand64_int64) and the polar method
// as gaussian_noise.h writes it, in Python (IEEE doubles, the C library's log). The fourth
// engine output of seed 1 gives a pair outside the unit disc, so draws 2 and 3 come from
// outputs 5 and 6.

#include "pneutune/sim/gaussian_noise.h"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <random>

#include "pneutune/control/gains.h"
#include "pneutune/sim/closed_loop.h"

namespace pneutune {
namespace {

TEST(GaussianNoise, EngineIsTheStandardsMt19937_64) {
  // [rand.predef]: the 10000th invocation of a default-constructed mt19937_64 yields this.
  std::mt19937_64 e;
  e.discard(9999);
  EXPECT_EQ(e(), 9981545732273789042ull);
}

TEST(GaussianNoise, UniformsAreTheTop53BitsOfTheEngine) {
  // First engine outputs of seed 1 (reference implementation); 2^−53·(x >> 11) is exact.
  const std::uint64_t raw[] = {2469588189546311528ull, 2516265689700432462ull, 8323445853463659930ull,
                               387828560950575246ull};
  GaussianNoise g(1);
  for (std::uint64_t x : raw) EXPECT_EQ(g.Uniform(), std::ldexp(static_cast<double>(x >> 11), -53));
}

TEST(GaussianNoise, GoldenStreamForSeed1) {
  const double golden[] = {-0x1.42c3b2b722171p-5, -0x1.8c1da014dda09p-2, -0x1.fdd85e535a47ap-3,
                           0x1.5fa75918ca312p-1,  -0x1.bfaac17196978p-5, -0x1.971d689089fdbp-1,
                           0x1.003e6b2410a3cp+0,  0x1.f01d3e119ca68p+0};
  GaussianNoise g(1);
  for (double want : golden) {
    const double got = g.Next();
    // Everything but std::log is integer or IEEE-exact arithmetic; a log within 1 ulp moves
    // f = √(−2·ln s/s) by at most ~1 ulp, plus the roundings of /, √ and ·: 4 ulp covers any
    // faithful C library (with the GNU C library, the one the shipped logs were made with, it is exact).
    EXPECT_NEAR(got, want, 4.0 * DBL_EPSILON * std::abs(want));
  }
}

TEST(GaussianNoise, SeedsGiveDifferentStreams) {
  GaussianNoise a(1), b(2);
  EXPECT_NE(a.Next(), b.Next());
}

TEST(GaussianNoise, MomentsOfAStandardNormal) {
  // n = 10^6 draws: the sample mean has standard error 1/√n = 1e-3, the sample variance
  // √(2/n) = 1.4e-3, the fourth moment √(96/n) ≈ 1e-2 (E x⁴ = 3, Var x⁴ = 105 − 9); 5σ bounds.
  GaussianNoise g(12345);
  const int n = 1000000;
  double s1 = 0.0, s2 = 0.0, s4 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = g.Next();
    s1 += x;
    s2 += x * x;
    s4 += x * x * x * x;
  }
  EXPECT_NEAR(s1 / n, 0.0, 5e-3);
  EXPECT_NEAR(s2 / n, 1.0, 7.1e-3);
  EXPECT_NEAR(s4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));
}

TEST(GaussianNoise, ClosedLoopLvdtNoiseIsThisStream) {
  // The controller sees y_meas,k = y_k + rms·n_k (no quantization, no valve noise): the first
  // samples' y_meas − y are the stream for the experiment's seed, scaled by the RMS.
  Experiment x;
  x.duration = 0.01;
  x.step_time = 0.005;
  x.seed = 1;
  x.lvdt_noise_rms = 1e-6;
  VectorTrace trace;
  const ClosedLoopResult r =
      RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, ControllerSpec{PpcSmcGains{}}, x, &trace);
  ASSERT_FALSE(r.diverged) << r.message;
  GaussianNoise g(1);
  for (int k = 0; k < 8; ++k) {
    const TraceRow& row = trace.rows[static_cast<std::size_t>(k)];
    // y_meas = y + rms·n is one rounding away from exact: |y| < 1 mm gives an ulp below 2e-19.
    EXPECT_NEAR(row.y_meas - row.y, 1e-6 * g.Next(), 1e-18) << "sample " << k;
  }
}

}  // namespace
}  // namespace pneutune
