// SPDX-License-Identifier: MIT
#pragma once
// Fourth-order Butterworth low-pass, run forward and backward (zero phase), for the inverse-model
// fit's data preparation: the same processing as the EMPS reference identification (Janot et
// al. 2019: butter(4, fc) + filtfilt on the position, then a low-pass before decimation).
//
// Design: bilinear transform with prewarping, as two biquads (transposed direct form II) with
// Q = 1/(2·cos(π/8)) and 1/(2·cos(3π/8)); |H(fc)| = 1/√2 exactly, so the forward-backward pass
// has gain 1/2 at fc and 1 at DC. Each pass starts from the filter's steady state for the first
// sample of its direction (no start-up transient for a signal that begins flat); signals that
// begin in motion still have an edge transient of a few 1/fc, which the caller trims.
// Templated on the scalar so that parameter-dependent sequences (ceres::Jet) go through the
// same code as the data.

#include <array>
#include <cmath>
#include <span>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace pneutune {

/// One low-pass biquad: y = b0·x + s1; s1 ← b1·x − a1·y + s2; s2 ← b2·x − a2·y.
struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;
};

class ButterworthLowPass {
 public:
  /// cutoff_hz: −3 dB frequency of one pass; sample_rate_hz: 1/dt. Requires 0 < cutoff < rate/2.
  ButterworthLowPass(double cutoff_hz, double sample_rate_hz) {
    if (!(cutoff_hz > 0.0) || !(sample_rate_hz > 0.0) || !(cutoff_hz < 0.5 * sample_rate_hz)) {
      throw std::invalid_argument("ButterworthLowPass: expected 0 < cutoff < sample rate / 2");
    }
    constexpr double kPi = 3.14159265358979323846;
    const double K = std::tan(kPi * cutoff_hz / sample_rate_hz);
    const double q[2] = {1.0 / (2.0 * std::cos(kPi / 8.0)), 1.0 / (2.0 * std::cos(3.0 * kPi / 8.0))};
    for (int i = 0; i < 2; ++i) {
      const double norm = 1.0 / (1.0 + K / q[i] + K * K);
      Biquad& s = sections_[static_cast<std::size_t>(i)];
      s.b0 = K * K * norm;
      s.b1 = 2.0 * s.b0;
      s.b2 = s.b0;
      s.a1 = 2.0 * (K * K - 1.0) * norm;
      s.a2 = (1.0 - K / q[i] + K * K) * norm;
    }
  }

  const std::array<Biquad, 2>& sections() const { return sections_; }

  /// Magnitude of one pass at f [Hz] for the sample rate given at construction: for tests.
  double Magnitude(double f_hz, double sample_rate_hz) const {
    constexpr double kPi = 3.14159265358979323846;
    const double w = 2.0 * kPi * f_hz / sample_rate_hz;
    double mag = 1.0;
    for (const Biquad& s : sections_) {
      // |b0 + b1 e^{-jw} + b2 e^{-2jw}| / |1 + a1 e^{-jw} + a2 e^{-2jw}|
      const double nr = s.b0 + s.b1 * std::cos(w) + s.b2 * std::cos(2 * w);
      const double ni = -s.b1 * std::sin(w) - s.b2 * std::sin(2 * w);
      const double dr = 1.0 + s.a1 * std::cos(w) + s.a2 * std::cos(2 * w);
      const double di = -s.a1 * std::sin(w) - s.a2 * std::sin(2 * w);
      mag *= std::sqrt((nr * nr + ni * ni) / (dr * dr + di * di));
    }
    return mag;
  }

  /// Zero-phase filtering (forward, then backward) of x; the result has x's length.
  template <typename T>
  std::vector<T> FiltFilt(std::span<const T> x) const {
    std::vector<T> y(x.begin(), x.end());
    if (y.empty()) return y;
    Pass(y.begin(), y.end());
    Pass(y.rbegin(), y.rend());
    return y;
  }

 private:
  template <typename It>
  void Pass(It first, It last) const {
    using T = std::decay_t<decltype(*first)>;
    for (const Biquad& s : sections_) {
      // Steady state for a constant input x0 (DC gain 1): s2 = (b2 − a2)·x0, s1 = (b1 − a1)·x0 + s2.
      const T x0 = *first;
      T s2 = (s.b2 - s.a2) * x0;
      T s1 = (s.b1 - s.a1) * x0 + s2;
      for (It it = first; it != last; ++it) {
        const T x = *it;
        const T y = s.b0 * x + s1;
        s1 = s.b1 * x - s.a1 * y + s2;
        s2 = s.b2 * x - s.a2 * y;
        *it = y;
      }
    }
  }

  std::array<Biquad, 2> sections_{};
};

}  // namespace pneutune
