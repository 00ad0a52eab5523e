// SPDX-License-Identifier: MIT
#pragma once
// What a log says about itself before any model is fitted: the noise floor of its position
// signal and whether the stage is at rest at its first samples.
//
// Noise floor. For white measurement noise n of standard deviation σ, the second difference
// d_k = y_{k+1} − 2·y_k + y_{k−1} has variance 6·σ², while the motion contributes only
// ÿ·Δt² (10 nm at 1 m/s² and 10 kHz). The median of |d| is robust to the samples where the
// stage accelerates hard, so σ̂ = median|d| / (0.6745·√6). With quantization q and no other
// noise the median can be 0; then σ̂ = RMS(d)/√6, which is q/√12 for a signal that crosses
// quantization levels at random.
//
// Start at rest. A straight line through the first kStartWindow seconds of y: its slope is the
// start velocity, its standard error follows from σ̂. A slope beyond kStartSlopeSigmas standard
// errors (and above kStartSlopeFloor) means the log starts in motion: a rest start (v = 0, film
// squeezed, bristles carrying the piston force) would then be wrong by construction, and a fit
// from it moves the valve gain to explain a velocity the model never had.

#include <cstddef>
#include <string>

#include "pneutune/io/log_csv.h"

namespace pneutune {

/// Length of the start window [s] (at least kStartWindowSamples samples).
inline constexpr double kStartWindow = 5e-3;
inline constexpr std::size_t kStartWindowSamples = 20;
/// A start slope beyond this many standard errors is motion.
inline constexpr double kStartSlopeSigmas = 6.0;
/// ... and beyond this speed [m/s] (so that a noise-free log at rest is never "moving").
inline constexpr double kStartSlopeFloor = 1e-5;

struct LogCondition {
  double noise_floor = 0.0;        ///< σ̂ of the measurement noise on y [m]
  bool starts_at_rest = true;      ///< the first samples show no motion
  double start_velocity = 0.0;     ///< slope of y over the start window [m/s]
  double start_velocity_se = 0.0;  ///< its standard error [m/s]
  double start_window = 0.0;       ///< the window actually used [s]
  /// y at the first sample from the start window [m]: the window's mean at rest, the line's
  /// value at t_0 in motion (one sample would carry its full noise into every later residual).
  double start_position = 0.0;
};

/// The condition of a log (≥ 3 samples, strictly increasing time).
LogCondition AssessLog(const LogData& log);

/// "at rest" or "in motion at 0.0123 m/s (6.1 standard errors)".
std::string DescribeStart(const LogCondition& c);

}  // namespace pneutune
