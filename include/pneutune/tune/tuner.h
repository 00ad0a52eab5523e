// SPDX-License-Identifier: MIT
#pragma once
// The tuner: decision space + scenarios + closed-loop objective + two-stage NLopt run, for any of
// the three controllers (so PPC-SMC, PI-D and PDD2 are tuned alike and compared fairly), with
// checkpoint/resume and the "tuning" section of the gains file.

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "pneutune/control/gains.h"
#include "pneutune/io/fit_sampling.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/experiment.h"
#include "pneutune/tune/closed_loop_objective.h"
#include "pneutune/tune/decision_vars.h"
#include "pneutune/tune/mpi_evaluator.h"
#include "pneutune/tune/mpi_session.h"
#include "pneutune/tune/optimize.h"
#include "pneutune/tune/scenarios.h"

namespace pneutune::tune {

/// Evaluation budgets of the presets (--budget): fast 900 + 300, default 1800 + 600, thorough
/// 6000 + 2000 (global + local). With the default ±1/±3 mm scenarios on the default experiment a
/// ppc-smc evaluation costs ~37 ms of CPU (4 runs of 30,001 samples), so fast ≈ 25 s and default
/// ≈ 45 s of wall time on 2 idle cores; pi-d is similar, pdd2 ~40 % cheaper.
struct Budget {
  std::size_t global_evals = 0, local_evals = 0;
};
/// Throws InputError for an unknown name (expected fast, default, thorough).
Budget BudgetPreset(const std::string& name);

/// The optimizer settings of the tuner: OptimizeOptions' defaults, plus a search that sees the
/// cost to 6 significant digits and the constraints to 1e-6, and ties within 1 % of the lowest
/// cost resolved toward the less aggressive gains (lower mean chattering, then saturation); the
/// flatness report covers the points within 1 %. The ITAE of one noise realization is not
/// determined to better than that, and a flat optimum otherwise turns a change of the plant in
/// the 15th digit into gains 16 % apart.
OptimizeOptions TunerOptimizerDefaults();

/// The plant the tuner works on: each parameter with a standard error in the fit section (`se`,
/// as FitUncertainty::Determined gives them; "dF" is Fs's) rounded to a multiple of the power of ten just
/// below se_fraction·se, every other one to `digits` significant digits (0 = unchanged). Fits of the same
/// logs in another order agree to 11-15 digits, far below what they determine (1e-4 to 1e-1 relative):
/// without this, such a difference changes the search's path on a flat optimum and the tuned gains by tens of
/// %; with it both fits give the same plant, bit for bit.
PlantParams<double> ResolvedPlant(const PlantParams<double>& plant,
                                  const std::vector<std::pair<std::string, double>>& se, double se_fraction,
                                  int digits);

struct TuneOptions {
  ControllerSpec base;       ///< start gains and the settings that are not tuned
  DecisionOptions decision;  ///< --free/--fix/--bound (the step sizes are filled in from the scenarios)
  ScenarioOptions scenarios;
  Experiment experiment;               ///< the base experiment of every scenario (dt, duration, noise...)
  ExperimentOrigin experiment_origin;  ///< where experiment.dt and its noise came from (gains file)
  ObjectiveOptions objective;
  OptimizeOptions optimizer = TunerOptimizerDefaults();  ///< algorithms, budgets, seed; progress
  std::size_t threads = 0;                               ///< scenario threads; 0 = all cores
  std::string checkpoint_path;                           ///< "" = no checkpoint
  std::size_t checkpoint_every = 50;                     ///< evaluations between checkpoint writes
  bool resume = true;  ///< resume from checkpoint_path if it exists (it must match the run)
  /// Told what the run does that the user should know at once (a resumed checkpoint). May be empty.
  std::function<void(const std::string&)> notify;
  /// Spread each evaluation's scenarios over the ranks of CurrentMpiWorld() (mpirun); every rank
  /// must call Tune with the same inputs. Rank 0 drives the search; see mpi_evaluator.h.
  bool use_mpi = true;
  /// ResolvedPlant's resolution for the plant, the model copy and every scenario plant.
  double plant_se_fraction = 1e-3;
  int plant_digits = 10;
};

struct TuneResult {
  DecisionSpace space;
  ScenarioSet scenarios;
  ControllerSpec start, best;
  ClosedLoopObjective::Detail start_detail, best_detail;
  /// ppc-smc under --require band: the start gains with the funnel the requirements set, the point
  /// the search starts from (start_detail keeps the start's own funnel).
  std::optional<ClosedLoopObjective::Detail> start_in_space_detail;
  /// Per requirement (Requirements::Names order): the tightest value some evaluated gain set held
  /// over every scenario (TightestReached), nullopt where none did.
  std::vector<std::pair<std::string, std::optional<double>>> tightest_reached;
  OptimizeResult optimization;
  std::size_t threads = 1;  ///< scenario threads of this rank
  std::string fingerprint;
  Experiment experiment;       ///< the experiment every scenario ran (requirements' band applied)
  std::string resumed_from;    ///< stage the resumed checkpoint was written in ("" = not resumed)
  std::size_t resumed_at = 0;  ///< its evaluation count
  int mpi_ranks = 1;           ///< ranks the scenarios were spread over
  /// True on MPI ranks other than 0: they only served rank 0's evaluations, and nothing but
  /// `space`, `scenarios`, `threads` and `mpi_stats` is filled in (write no outputs).
  bool mpi_worker = false;
  MpiRoundStats mpi_stats;  ///< this rank's time in evaluation rounds
};

/// Tunes `options.base` on `plant` (simulated) with the controller's copy on `model`. `fit` is the
/// plant file's fit section (for --robust fit). Throws InputError for invalid options (before any
/// simulation) or a checkpoint of another problem. A stop request (SIGINT/SIGTERM) ends the run
/// early with interrupted = true and the best-so-far.
TuneResult Tune(const PlantParams<double>& plant, const PlantParams<double>& model,
                const TuneOptions& options, const nlohmann::json& fit = nullptr,
                const std::string& fit_source = "plant file");

/// Where the inputs came from, for the tuning section.
struct Provenance {
  std::string plant_path, plant_sha256, model_path, model_sha256, init_path, tool_version, date;
};

/// The gains file's "tuning" section: objective, scenarios, algorithm, evaluations, seed, best and
/// start cost, per-scenario metrics, decision variables, provenance.
nlohmann::json TuningSection(const TuneResult& r, const TuneOptions& options, const Provenance& provenance);

/// Per-scenario metrics as JSON rows (label, step, seed, plant, cost, itae, settling, ...).
nlohmann::json ScenarioMetricsJson(const ScenarioSet& set, const ClosedLoopObjective::Detail& d);

/// Current UTC time, ISO 8601 ("2025-01-31T12:00:00Z").
std::string UtcNow();

}  // namespace pneutune::tune
