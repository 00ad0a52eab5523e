// SPDX-License-Identifier: MIT
#pragma once
// How a closed-loop run is scored: the settling band, the steady-state window and which position
// (true or measured) the error is taken from. Read by the metrics; carried by an experiment.

namespace pneutune {

/// Which position the metrics score: the plant's true y or the noisy measurement.
enum class MetricsSignal { kTrue, kMeasured };

/// How a run is scored (metrics.h).
struct MetricsOptions {
  double settling_band = 0.02;   ///< settling band as a fraction of |Δr| [-] (2 %)
  double settling_band_m = 0.0;  ///< absolute settling band [m]; > 0 overrides settling_band
  double steady_window =
      0.5;  ///< steady-state error = mean |e| over the last steady_window [s] (at most t_end − t_step)
  MetricsSignal signal = MetricsSignal::kTrue;
};

}  // namespace pneutune
