// SPDX-License-Identifier: MIT
#pragma once
// Seeded Gaussian noise whose stream is fixed by this file, not by the standard library: the
// LVDT and valve noise of the closed loop (closed_loop.h), and so the shipped synthetic logs.
//
// std::normal_distribution cannot serve: the standard fixes the engines' output sequences
// ([rand.predef]: std::mt19937_64's 10000th output from the default seed is 9981545732273789042)
// but not the distributions' algorithms, and libstdc++ and libc++ turn the same engine output
// into different normal draws. Here the engine is std::mt19937_64 (output specified), the
// uniforms are its top 53 bits (exact in a double) and the normals come from the Marsaglia polar
// method written out below, so every step is either integer arithmetic, an IEEE-exact double
// operation (+, ·, /, sqrt) or std::log — the C library's logarithm, the same one for either
// C++ standard library on a given system.

#include <cmath>
#include <cstdint>
#include <random>

namespace pneutune {

/// Standard normal draws N(0, 1) from std::mt19937_64 by the polar method (two per accepted
/// pair: the second is kept for the next call). Not thread-safe; one per run.
class GaussianNoise {
 public:
  explicit GaussianNoise(std::uint64_t seed) : engine_(seed) {}

  /// Uniform on [0, 1): the top 53 bits of one engine output times 2^−53 (exact).
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  /// One N(0, 1) draw.
  double Next() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    // (a, b) uniform on the square (−1, 1)² (2·U − 1 is exact), kept if inside the unit disc
    // and not at its centre (probability π/4); then a·f and b·f with f = √(−2·ln s / s) are
    // two independent standard normals (Marsaglia & Bray 1964).
    double a = 0.0, b = 0.0, s = 0.0;
    do {
      a = 2.0 * Uniform() - 1.0;
      b = 2.0 * Uniform() - 1.0;
      s = a * a + b * b;
    } while (!(s < 1.0) || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = b * f;
    have_spare_ = true;
    return a * f;
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool have_spare_ = false;
};

}  // namespace pneutune
