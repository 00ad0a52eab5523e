// SPDX-License-Identifier: MIT
#pragma once
// A closed-loop experiment (paper §5): sampling, duration, reference, sensor and valve
// noise, seed, and how the run is scored. Defaults: 0.1 ms, 3 s, +1 mm step at 1 s, 1 µm RMS
// LVDT noise.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "pneutune/metrics/metrics_options.h"

namespace pneutune {

enum class ReferenceShape {
  kStep,        ///< r = r_0 + step for t ≥ step_time
  kSmoothStep,  ///< minimum-jerk (quintic) ramp of `step` over rise_time from step_time
  kTrajectory,  ///< (t, r) samples from a CSV file, linearly interpolated, held at the ends
};

struct Experiment {
  double dt = 1e-4;       ///< sample period [s] (10 kHz, ZOH on u)
  double duration = 3.0;  ///< run length [s]; samples at t = 0, dt, …, duration
  ReferenceShape shape = ReferenceShape::kStep;
  double step_time = 1.0;            ///< reference step time; also when the envelope p(t) starts [s]
  double step = 1e-3;                ///< step amplitude [m]
  double rise_time = 0.05;           ///< kSmoothStep: duration of the quintic ramp [s]
  std::string trajectory_file;       ///< kTrajectory: where the samples came from
  std::vector<double> trajectory_t;  ///< kTrajectory: increasing times [s]
  std::vector<double> trajectory_r;  ///< kTrajectory: reference [m]
  double lvdt_noise_rms = 1e-6;      ///< Gaussian LVDT noise on the measured y, RMS [m]
  double lvdt_quantization = 0.0;    ///< LVDT/ADC resolution [m]; 0 = none
  double valve_noise_rms = 0.0;      ///< Gaussian noise added to the valve voltage, RMS [V]
  std::uint64_t seed = 1;            ///< seed of the run's noise stream (gaussian_noise.h)
  MetricsOptions metrics;

  /// Number of samples, round(duration/dt) + 1.
  std::size_t Samples() const;
};

/// A first impossible experiment setting: key, expectation, value. key empty = valid.
struct ExperimentProblem {
  std::string key, expected;
  double got = 0.0;
  bool ok() const { return key.empty(); }
};

/// dt > 0, duration ≥ dt, 0 ≤ step_time < duration, finite step, rise_time > 0, noise ≥ 0,
/// a trajectory of ≥ 2 strictly increasing finite samples, 0 < settling_band < 1,
/// steady_window > 0.
ExperimentProblem CheckExperiment(const Experiment& exp);

/// The reference r(t) and its derivatives.
struct ReferenceValue {
  double r = 0.0, rd = 0.0, rdd = 0.0;  ///< [m], [m/s], [m/s²]
};

class Reference {
 public:
  explicit Reference(const Experiment& exp);
  /// r at time t. `cursor` speeds up monotone trajectory look-ups (start at 0).
  ReferenceValue At(double t, std::size_t& cursor) const;
  ReferenceValue At(double t) const {
    std::size_t c = 0;
    return At(t, c);
  }
  double Initial() const { return initial_; }  ///< r before the step (t = 0) [m]
  double Final() const { return final_; }      ///< r at the end of the run [m]

 private:
  const Experiment& exp_;
  double initial_ = 0.0, final_ = 0.0;
};

}  // namespace pneutune
