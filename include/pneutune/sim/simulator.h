// SPDX-License-Identifier: MIT
#pragma once
// The one place that steps time. Open-loop replay (identification) and the closed loop
// (tuning, simulate) both advance the plant through Simulator::Advance.

#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <utility>

#include "pneutune/model/plant.h"
#include "pneutune/sim/integrator.h"

namespace pneutune {

/// Numerical options of the simulator.
struct SimOptions {
  /// Longest internal step [s]. A sample interval longer than this is split into equal
  /// sub-steps (u held). At 0.1 ms the scheme errs by 7 nm over a 3 s ±1 V Table 2 run and by
  /// 29 nm at 5 V (second order: ×4 per doubling of the step; stable at 1 ms and top speed).
  double max_step = 1e-4;
  /// |v| above which a run counts as diverged [m/s] (a 5 V stage tops out near 1 m/s).
  double v_limit = 100.0;
  /// |y| above which a run counts as diverged [m].
  double y_limit = 100.0;
};

/// How many equal sub-steps an interval dt [s] is split into: ceil(dt/max_step), at least 1 (a
/// stamp a few ulp above max_step does not add a step). The one rule of the simulator's stepping,
/// used by Simulator::Advance and by anything that steps the model along logged data.
inline std::size_t SubSteps(double dt, double max_step) {
  if (!(dt > max_step)) return 1;
  return static_cast<std::size_t>(std::ceil(dt / max_step - 1e-9));
}

/// Sub-steps a replay over the stamps `t` takes (SubSteps of every interval), as a double so that
/// an absurd --max-step cannot overflow the count.
inline double TotalSubSteps(std::span<const double> t, double max_step) {
  double total = 0.0;
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    const double dt = t[k + 1] - t[k];
    total += dt > max_step ? std::ceil(dt / max_step - 1e-9) : 1.0;
  }
  return total;
}

/// The most sub-steps a command lets one replay of one log take: 1e9 steps are about two minutes
/// of a double replay here (100 ns a step) and hours of a fit, which replays every iteration.
inline constexpr double kMaxReplaySubSteps = 1e9;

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

  /// Relative difference of sub-step lengths under which the cached step constants are reused.
  /// Stamps t_k = k·dt give intervals that differ from dt by a few ulp of t (1e-12 relative at
  /// 3 s, 3e-10 at 100 s); recomputing the exponentials for each would double the cost. The step
  /// then spans the cached length, a clock error below 1e-9 (1 ns per second of log).
  static constexpr double kReuseTolerance = 1e-9;

  /// Advances x over dt [s] with u [V] held, in ceil(dt/max_step) equal sub-steps. `cache`
  /// keeps the step constants between calls with the same sub-step length (within
  /// kReuseTolerance). Returns false if
  /// the state became non-finite or left the divergence limits. dt = 0 leaves x unchanged;
  /// a negative or non-finite dt returns false without touching x.
  bool Advance(PlantState<T>& x, const T& u, double dt, StepCoefficients<T>& cache) const {
    if (!(dt > 0.0) || !std::isfinite(dt)) return dt == 0.0 && Healthy(x);
    const std::size_t n = SubSteps(dt, options_.max_step);
    const double h = dt / static_cast<double>(n);
    if (!(std::abs(cache.dt - h) <= kReuseTolerance * h)) cache = MakeStepCoefficients(plant_, h);
    for (std::size_t i = 0; i < n; ++i) x = ExponentialMidpointStep(plant_, x, u, cache);
    return Healthy(x);
  }

  bool Advance(PlantState<T>& x, const T& u, double dt) const {
    StepCoefficients<T> cache;
    return Advance(x, u, dt, cache);
  }

  bool Healthy(const PlantState<T>& x) const {
    const double y = ValueOf(x.y), v = ValueOf(x.v), p = ValueOf(x.p), z = ValueOf(x.z), hh = ValueOf(x.h);
    return std::isfinite(y) && std::isfinite(v) && std::isfinite(p) && std::isfinite(z) &&
           std::isfinite(hh) && std::abs(v) <= options_.v_limit && std::abs(y) <= options_.y_limit;
  }

  /// Open-loop replay under the log's sample convention (docs/file-formats.md): the state reported at
  /// sample k depends on u_0 … u_{k−1}; u_k acts on [t_k, t_{k+1}); the last u is unused.
  /// `observe(k, state)` is called for every k = 0 … n−1. Stops at the first bad state, or at
  /// bad input: t not strictly increasing (sample = the later stamp), a non-finite u (sample =
  /// its row), or t and u of different lengths (sample 0, nothing observed). Never throws.
  template <typename Observer>
  SimStatus Replay(PlantState<T> x, std::span<const double> t, std::span<const double> u,
                   Observer&& observe) const {
    SimStatus status;
    StepCoefficients<T> cache;
    const std::size_t n = t.size();
    auto fail = [&status](std::size_t sample, double time, std::string message) {
      status.ok = false;
      status.sample = sample;
      status.t = time;
      status.message = std::move(message);
      return status;
    };
    if (u.size() != n) {
      return fail(0, n > 0 ? t[0] : 0.0,
                  "t and u differ in length (" + std::to_string(n) + " vs " + std::to_string(u.size()) + ")");
    }
    for (std::size_t k = 0; k < n; ++k) {
      observe(k, x);
      if (k + 1 == n) break;
      const double dt = t[k + 1] - t[k];
      if (!(dt > 0.0) || !std::isfinite(dt)) {
        return fail(k + 1, t[k + 1],
                    "time stamps must increase: t[" + std::to_string(k + 1) +
                        "] = " + std::to_string(t[k + 1]) + " s after t[" + std::to_string(k) +
                        "] = " + std::to_string(t[k]) + " s");
      }
      if (!std::isfinite(u[k])) return fail(k, t[k], "u is not finite at sample " + std::to_string(k));
      if (!Advance(x, T(u[k]), dt, cache)) {
        return fail(k + 1, t[k + 1],
                    "simulation diverged at t = " + std::to_string(t[k + 1]) + " s (y = " +
                        std::to_string(ValueOf(x.y)) + " m, v = " + std::to_string(ValueOf(x.v)) +
                        " m/s, p = " + std::to_string(ValueOf(x.p)) + " Pa)");
      }
    }
    return status;
  }

 private:
  Plant<T> plant_;
  SimOptions options_;
};

}  // namespace pneutune
