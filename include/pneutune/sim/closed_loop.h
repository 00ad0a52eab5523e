// SPDX-License-Identifier: MIT
#pragma once
// The closed loop: a discrete controller at the sample rate, seeing only the sampled noisy y,
// commanding the true plant, which Simulator<double>::Advance steps over each sample with u
// held (zero-order hold). What `simulate`, the tuner and the benchmarks run.
//
// Sample k (t_k = k·dt): y_meas,k = Q(y(t_k) + n_k); the controller computes u_k from
// y_meas,0 … y_meas,k; the plant advances over [t_k, t_{k+1}) with u_k (+ valve noise). Row k
// of a trace therefore follows the log convention (docs/file-formats.md).

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "pneutune/control/gains.h"
#include "pneutune/metrics/metrics.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/experiment.h"
#include "pneutune/sim/simulator.h"

namespace pneutune {

/// One traced sample.
struct TraceRow {
  double t;         ///< [s]
  double r;         ///< reference [m]
  double y;         ///< true position [m]
  double y_meas;    ///< measured (noisy, quantized) position the controller saw [m]
  double u;         ///< command after the clip [V]
  double e;         ///< r − y (true) [m]
  double e_lo;      ///< envelope lower bound on e, −σ_L·p [m] (−inf without an envelope)
  double e_hi;      ///< envelope upper bound on e, σ_R·p [m] (+inf without an envelope)
  double s;         ///< switching surface [1/s]
  double r_star;    ///< virtual reference [m]
  double y_n;       ///< nominal output of the inner loop [m]
  double v;         ///< true velocity [m/s]
  double p;         ///< true chamber pressure [Pa]
  double u_demand;  ///< command before the clip [V]
};

/// Receives the trace of a run, one row per sample.
class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void Add(const TraceRow& row) = 0;
};

/// Keeps the trace in memory.
class VectorTrace : public TraceSink {
 public:
  void Add(const TraceRow& row) override { rows.push_back(row); }
  std::vector<TraceRow> rows;
};

/// Stops a run once it can no longer matter (the tuner's early stop): every `check_every` samples
/// the loop compares the ITAE so far — a lower bound of the final ITAE, which only grows — against
/// `itae_limit_m_s2`, and (when `on_envelope_violation`) whether the PPC envelope has been left,
/// which no later sample undoes. Checked every ~100 samples, not per sample, so the hot loop pays
/// one integer compare; the default (inactive) never checks, and the run's numerics are those of a
/// run without it. The stop depends only on this run's own samples: deterministic.
struct EarlyStop {
  double itae_limit_m_s2 = std::numeric_limits<double>::infinity();
  bool on_envelope_violation = false;
  std::size_t check_every = 100;
  bool active() const {
    return check_every > 0 &&
           (itae_limit_m_s2 < std::numeric_limits<double>::infinity() || on_envelope_violation);
  }
};

struct ClosedLoopResult {
  Metrics metrics;
  bool diverged = false;       ///< plant state non-finite / beyond SimOptions limits, or bad inputs
  std::string message;         ///< why, when diverged
  std::size_t samples = 0;     ///< samples simulated before the end (or the divergence, or the stop)
  bool stopped_early = false;  ///< EarlyStop ended the run: metrics cover the samples run only
};

/// Runs one closed-loop experiment. `plant` is simulated; `model` is what the controller's copy
/// assumes (friction copy, valve inverse, DAC limits). Never throws on numerics: an invalid gain
/// set or experiment, a NaN or a blow-up returns diverged = true with finite penalty metrics
/// (remaining samples scored at |e| = kDivergedError). Thread-safe (no globals; noise from a
/// local GaussianNoise seeded with exp.seed). Allocates nothing per sample unless traced. `stop`
/// may end the run early (metrics.stopped_early; see EarlyStop).
ClosedLoopResult RunClosedLoop(const PlantParams<double>& plant, const PlantParams<double>& model,
                               const ControllerSpec& spec, const Experiment& exp, TraceSink* trace = nullptr,
                               const SimOptions& sim = {}, const EarlyStop& stop = {});

}  // namespace pneutune
