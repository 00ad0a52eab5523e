#pragma once
// The one place that steps time. Open-loop replay (identification) and the closed loop
// (tuning, simulate) both advance the plant through Simulator::Advance.

#include <cmath>
#include <cstddef>
#include <span>
#include <string>

#include "pneutune/model/plant.h"
#include "pneutune/sim/integrator.h"

namespace pneutune {

/// Numerical options of the simulator.
struct SimOptions {
  /// Longest internal step [s]. A sample interval longer than this is split into equal
  /// sub-steps (u held). 0.1 ms keeps the scheme's error below 10 nm on Table 2 steps.
  double max_step = 1e-4;
  /// |v| above which a run counts as diverged [m/s] (a 5 V stage tops out near 1 m/s).
  double v_limit = 100.0;
  /// |y| above which a run counts as diverged [m].
  double y_limit = 100.0;
};

/// Why a run stopped early, with where it happened.
struct SimStatus {
  bool ok = true;
  std::size_t sample = 0;  ///< index of the sample at which the state went bad
  double t = 0.0;          ///< time of that sample [s]
  std::string message;
};

template <typename T>
class Simulator {
 public:
  Simulator(const Plant<T>& plant, SimOptions options = {}) : plant_(plant), options_(options) {}

  const Plant<T>& plant() const { return plant_; }
  const SimOptions& options() const { return options_; }

  /// Advances x over dt [s] with u [V] held, in ceil(dt/max_step) equal sub-steps. `cache`
  /// keeps the step constants between calls with the same sub-step length. Returns false if
  /// the state became non-finite or left the divergence limits.
  bool Advance(PlantState<T>& x, const T& u, double dt, StepCoefficients<T>& cache) const {
    std::size_t n = 1;
    if (dt > options_.max_step) n = static_cast<std::size_t>(std::ceil(dt / options_.max_step - 1e-9));
    const double h = dt / static_cast<double>(n);
    if (cache.dt != h) cache = MakeStepCoefficients(plant_, h);
    for (std::size_t i = 0; i < n; ++i) x = ExponentialMidpointStep(plant_, x, u, cache);
    return Healthy(x);
  }

  bool Advance(PlantState<T>& x, const T& u, double dt) const {
    StepCoefficients<T> cache;
    return Advance(x, u, dt, cache);
  }

  bool Healthy(const PlantState<T>& x) const {
    const double y = ValueOf(x.y), v = ValueOf(x.v), p = ValueOf(x.p), z = ValueOf(x.z), hh = ValueOf(x.h);
    return std::isfinite(y) && std::isfinite(v) && std::isfinite(p) && std::isfinite(z) && std::isfinite(hh) &&
           std::abs(v) <= options_.v_limit && std::abs(y) <= options_.y_limit;
  }

  /// Open-loop replay under the log's sample convention (SPEC §5): the state reported at
  /// sample k depends on u_0 … u_{k−1}; u_k acts on [t_k, t_{k+1}); the last u is unused.
  /// `observe(k, state)` is called for every k = 0 … n−1. Stops at the first bad state.
  template <typename Observer>
  SimStatus Replay(PlantState<T> x, std::span<const double> t, std::span<const double> u,
                   Observer&& observe) const {
    SimStatus status;
    StepCoefficients<T> cache;
    const std::size_t n = t.size();
    for (std::size_t k = 0; k < n; ++k) {
      observe(k, x);
      if (k + 1 == n) break;
      if (!Advance(x, T(u[k]), t[k + 1] - t[k], cache)) {
        status.ok = false;
        status.sample = k + 1;
        status.t = t[k + 1];
        status.message = "simulation diverged at t = " + std::to_string(t[k + 1]) +
                         " s (y = " + std::to_string(ValueOf(x.y)) + " m, v = " + std::to_string(ValueOf(x.v)) +
                         " m/s, p = " + std::to_string(ValueOf(x.p)) + " Pa)";
        return status;
      }
    }
    return status;
  }

 private:
  Plant<T> plant_;
  SimOptions options_;
};

}  // namespace pneutune
