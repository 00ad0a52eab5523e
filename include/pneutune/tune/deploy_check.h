// SPDX-License-Identifier: MIT
#pragma once
// check-deploy: does a log recorded on the stage show the controller that was tuned, behaving as
// tuned? Three checks on one log (columns t, r, u, y):
//  (a) the controller: the gains' controller is replayed along the log (deploy_replay.h) and its u
//      compared with the logged u within a derived tolerance; the first sample where they part is
//      named;
//  (b) the sample period: the log's against the one the controller was built for (the gains'
//      tuning.experiment.dt_s, else the experiment default): 2e-4 s against 1e-4 s is the classic
//      deployment mistake, and the log is then also replayed at its own period to say whether the
//      firmware is the tuned controller discretized for the wrong rate;
//  (c) the behaviour: the closed loop on the plant with the same step, scored like the log (on the
//      measured y), against the log's own scores, with stated tolerances.
//
// The reference the controller saw: r from the log; ṙ and r̈ as the experiment defines the
// reference: 0 for a step (the simulator's step has no derivative), and for a smooth step the
// simulator's quintic (sim/experiment.h) of the logged step, from the step time over the rise
// time. A trajectory reference is refused (its derivatives are not recoverable from r).

#include <cstddef>
#include <optional>
#include <string>

#include "pneutune/io/gains_json.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/metrics/metrics.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/experiment.h"
#include "pneutune/tune/deploy_replay.h"

namespace pneutune::tune {

/// How far the log's behaviour may be from the prediction and still count as "as tuned". The
/// prediction runs the nominal plant; a stage differs from it by its identification error and
/// its noise, so these are tolerances on a plant-model match, not on rounding.
struct BehaviourTolerances {
  /// Settling time: 10 % of the predicted, at least 10 ms (noise crossing the band edge moves the
  /// last entry into the band by a few ms).
  double settling_rel = 0.10, settling_abs_s = 0.01;
  /// Steady-state error: 50 % of the predicted, at least a tenth of the settling band (µm-level
  /// errors are noise and limit cycles).
  double steady_rel = 0.50, steady_band_fraction = 0.10;
  /// ITAE: 20 % of the predicted.
  double itae_rel = 0.20;
};

/// Fraction of max |u| beyond which a float bound is reported as too coarse to check much.
inline constexpr double kCoarseFloatBound = 0.1;

struct DeployCheckOptions {
  FirmwarePrecision precision = FirmwarePrecision::kDouble;
  std::optional<double> dt;                 ///< period the controller was built for [s]; default: tuned
  std::optional<ReferenceShape> reference;  ///< default: the tuned experiment's (step)
  std::optional<double> rise_time;          ///< smooth-step [s]; default: the tuned experiment's
  std::optional<double> step_time;          ///< in the log's time [s]; default: found in the logged r
  double u_quantization = 0.0;              ///< DAC step of the logged u [V]; 0 = not stated
  /// Where the controller is reset at rest: the log's first y (false: what a firmware that resets
  /// on its first measurement does) or the logged r_0 (true: what the simulator does, whose stage
  /// starts at rest exactly at the reference and whose first measured y carries noise).
  bool reset_at_reference = false;
  /// Relative difference of the log's median sample period from the controller's beyond which the
  /// rate is wrong (a DSP clock is good to ~1e-4; a wrong rate is off by tens of percent).
  double rate_tolerance = 0.005;
  BehaviourTolerances behaviour;
};

/// The experiment the gains were tuned on: tuning.experiment of the gains file, else the
/// defaults (sim/experiment.h). Throws InputError naming the file and key for a bad section.
struct TunedExperiment {
  Experiment experiment;
  std::string source;  ///< "<gains>: tuning.experiment" or "the experiment defaults"
};
TunedExperiment TunedExperimentOf(const GainsFile& gains);

/// One behaviour score, logged against predicted.
struct ScoreCheck {
  std::string name, unit;
  double logged = 0.0, predicted = 0.0, tolerance = 0.0;
  bool ok = true;
};

enum class DeployVerdict {
  kAgrees,              ///< the controller matches and the stage behaves as tuned
  kControllerDiffers,   ///< the logged u is not the tuned controller's (or the rate is wrong)
  kPredictionFailed,    ///< the controller matches, but the prediction on the plant diverged
  kBehavesDifferently,  ///< the controller matches, the response does not
};

struct DeployCheckResult {
  // What was checked.
  std::string log_path;
  std::size_t samples = 0;
  std::string controller;      ///< "ppc-smc", ...
  TunedExperiment tuned;       ///< where the controller's period came from
  double controller_dt = 0.0;  ///< period the controller was replayed at [s]
  std::string dt_source;       ///< "--dt", "<gains>: tuning.experiment.dt_s", "the experiment default"
  ReferenceShape reference = ReferenceShape::kStep;
  double rise_time = 0.0;           ///< smooth-step [s]
  double t0 = 0.0;                  ///< the log's first time stamp [s]
  double step_time = 0.0;           ///< in the log's time [s]
  double step = 0.0;                ///< [m]
  double r0 = 0.0;                  ///< [m]
  bool reset_at_reference = false;  ///< reset at r0 instead of the first y
  FirmwarePrecision precision = FirmwarePrecision::kDouble;
  // (a) the controller.
  UTolerance tolerance;
  double max_abs_u = 0.0;  ///< largest logged |u| [V]
  /// The float bound exceeds kCoarseFloatBound × max |u|: replayed in single precision the controller
  /// drifts from the double one along the log (fed the logged y, the inner loop's model copy
  /// amplifies the difference of the two precisions' y_n through w = g_d·(r* − y + y_n), growing
  /// fast for a large g_d), so the float check is that coarse.
  bool float_bound_coarse = false;
  UComparison u;
  std::string replay_message;  ///< non-empty when the replay stopped
  // (b) the sample period.
  double log_dt = 0.0;  ///< median [s]
  bool irregular = false;
  bool rate_mismatch = false;
  bool matches_at_log_rate = false;     ///< with rate_mismatch: the replay at log_dt matches
  double max_abs_du_at_log_rate = 0.0;  ///< [V]
  // (c) the behaviour.
  Metrics logged, predicted;
  bool prediction_diverged = false;
  std::string prediction_message;
  ScoreCheck settling, steady, itae;
  bool envelope_defined = false, envelope_ok = true;
  bool behaves = true;
  DeployVerdict verdict = DeployVerdict::kAgrees;
};

/// Runs the three checks. `plant` is what the prediction simulates, `model` the controller's copy.
/// Throws InputError for a log without r, a log whose r has no step, a trajectory reference, or
/// impossible options (naming the flag-like option: dt, rise_time, step_time, u_quantization).
DeployCheckResult CheckDeploy(const LogData& log, const GainsFile& gains, const PlantParams<double>& plant,
                              const PlantParams<double>& model, const DeployCheckOptions& options);

}  // namespace pneutune::tune
