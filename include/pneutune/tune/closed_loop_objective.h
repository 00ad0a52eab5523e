// SPDX-License-Identifier: MIT
#pragma once
// The tuning objective: a point of the decision space → gains → one closed-loop run per
// scenario (in parallel on a thread pool) → the ITAE cost and the constraint values.
//
// Cost. Each scenario scores c_s = ITAE_s [m·s²], normalized to a 1 mm step by default
// (c_s · 1 mm/|step_s|, so ±3 mm steps do not drown the ±1 mm ones); the cost is Σ_s c_s
// ("sum", summed in scenario order so any thread count gives the same bits) or max_s c_s ("max").
// Constraints, g <= 0 feasible, dimensionless:
//   envelope     g = (#scenarios violating the PPC envelope or diverging)/N
//                    + Σ_s max(0, −envelope_min_margin_s)/1 mm          (ppc-smc only)
//   saturation   g = max_s time_in_saturation_s / max_saturation_s − 1
//   chattering   g = max_s (chattering_V_s / duration) / max_chattering_V_per_s − 1
//   settle, band, overshoot (only those --require gives; requirements.h)
//                g = max_s value_s / limit − 1, capped at 10 (a diverged run: 10)
// In penalty mode the optimizer adds penalty_weight·Σ max(0, g) with penalty_weight =
// failure_cost (default 2e-3 m·s², the ITAE of a 1 mm error held for the 2 s after the step —
// no control at all), so a violation always costs more than any feasible ITAE improvement.
// Tie keys (flat optima, see OptimizeOptions::tie_tolerance_rel), lower = less aggressive:
//   1. mean over scenarios of the chattering index Σ|Δu| / duration [V/s]
//   2. mean over scenarios of the time in saturation [s]
// (a failed scenario counts as the chattering limit and the whole run in saturation).
// A diverged run (or any non-finite metric) scores c_s = 10·failure_cost and counts as an
// envelope violation: a finite penalty, never NaN.
//
// Early stop (ObjectiveOptions::early_stop). Told the incumbent I (the best feasible cost the
// optimizer has before this evaluation), each scenario's run stops once its own normalized ITAE
// so far exceeds T = I·(1 + early_stop_margin), and (ppc-smc with the envelope constraint) once
// it has left its envelope. Why that is sound and deterministic:
//   * c_s only grows along the run, and both aggregates are >= every c_s (sum: the other
//     scenarios add >= 0; max: trivially), so one scenario's bound above T already puts the
//     whole cost above T > I. The rule uses that scenario's own run and the fixed T only, never
//     the other scenarios' progress, so whichever thread or rank runs which scenario, and
//     whenever, every run stops at the same sample. (A sum could stop sooner by feeding each
//     scenario the partial sums of the others, but that is a race in parallel; running the
//     scenarios in a fixed sequence instead would give up the parallelism that pays more.)
//   * An envelope violation makes the candidate infeasible (g_envelope > 0), and the incumbent
//     is feasible, so it ranks behind the incumbent whatever its cost.
//   * I is the value at the start of the evaluation, passed in, never updated meanwhile.
// A stopped evaluation (Evaluation::stopped) scores cost = max(the aggregate of the runs as far
// as they went, T) — the stopped runs' partial metrics go through the rules above unchanged, so
// its constraints are what those give (saturation, chattering, overshoot and the envelope are
// lower bounds of the full run's; a violation found stays one) — and the optimizer never takes
// it as the best. The search does see other values than without early stop at those points (a
// bound >= 1.5·I instead of the full cost), so its path, and the tuned gains, may differ.
// Margin 0.5: far outside the 1 % tie and flatness windows and the 6-digit cost rounding, so a
// stopped point is never near the optimum; small enough that the ±3 mm steps, which pile up their
// ITAE early, stop well before the end; large enough that the search still sees a stopped point
// as at least 1.5× worse than the best, not as a slightly worse one it might step towards.

#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "pneutune/control/gains.h"
#include "pneutune/metrics/metrics.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/closed_loop.h"
#include "pneutune/sim/experiment.h"
#include "pneutune/tune/decision_vars.h"
#include "pneutune/tune/optimize.h"
#include "pneutune/tune/requirements.h"
#include "pneutune/tune/scenarios.h"
#include "pneutune/tune/thread_pool.h"

namespace pneutune::tune {

enum class Aggregate { kSum, kMax };

struct ObjectiveOptions {
  Aggregate aggregate = Aggregate::kSum;
  bool normalize_by_step = true;  ///< scale each ITAE to a 1 mm step
  double max_saturation_s = 0.1;  ///< per-run limit on the time the demand is clipped [s]; <= 0 = off
  double max_chattering_V_per_s = 1000.0;  ///< limit on Σ|Δu| per second of run [V/s]; <= 0 = off
  bool envelope_constraint = true;         ///< ppc-smc: the envelope must hold in every scenario
  double failure_cost = 2e-3;              ///< [m·s²] see above
  Requirements requirements;               ///< step-response requirements, each a constraint
  bool early_stop = false;                 ///< stop hopeless candidates' runs early (see above)
  double early_stop_margin = 0.5;          ///< stop when a scenario's cost so far > I·(1 + margin)
  bool early_stop_envelope = true;         ///< ppc-smc: also stop a run that left its envelope
  void Validate() const;
};

/// Runs one scenario: metrics of the closed loop with `spec` (thread-safe, non-throwing), stopped
/// early as `stop` says (an inactive EarlyStop{} runs it in full).
using ScenarioRunner =
    std::function<Metrics(const ControllerSpec& spec, const Scenario& s, const EarlyStop& stop)>;

/// Runs every scenario of one evaluation (scenario i with stops[i]) and returns the metrics in
/// scenario order (the MPI dispatch spreads them over ranks); the objective then reduces them
/// exactly as its own loop.
using ScenarioDispatch =
    std::function<std::vector<Metrics>(const ControllerSpec& spec, const std::vector<EarlyStop>& stops)>;

/// The production runner: RunClosedLoop on set.plants[s.plant] with the controller's copy on
/// `model`, the experiment `base` with step = s.step and seed = s.noise_seed.
ScenarioRunner ClosedLoopRunner(const ScenarioSet& set, const PlantParams<double>& model,
                                const Experiment& base);

/// Names of the constraints, in order: "envelope", "saturation", "chattering", then the
/// requirements given (Requirements::Names).
std::vector<std::string> ConstraintNames(const ObjectiveOptions& options);

class ClosedLoopObjective {
 public:
  /// `base` holds the non-free gains and settings; `pool` may be null (serial). All references
  /// must outlive the objective.
  ClosedLoopObjective(const DecisionSpace& space, const ControllerSpec& base, const ScenarioSet& set,
                      ScenarioRunner runner, const ObjectiveOptions& options, double run_duration_s,
                      ThreadPool* pool);

  struct Detail {
    ControllerSpec spec;
    std::vector<Metrics> metrics;  ///< per scenario
    std::vector<double> costs;     ///< c_s per scenario
    Evaluation eval;
  };

  /// Cost and constraints at the unit-box point u.
  /// What the optimizer calls: throws EvaluationStopped (stop_signal.h) if a stop is requested
  /// before the last scenario has run, so that a stop does not wait for a whole evaluation.
  Evaluation operator()(const std::vector<double>& u) const { return EvaluateSpec(SpecAt(u), true).eval; }
  /// The same, told the incumbent (Problem::bounded_objective): with early_stop on, may stop it.
  Evaluation Bounded(const std::vector<double>& u, double incumbent) const {
    return EvaluateSpec(SpecAt(u), true, incumbent).eval;
  }
  /// The per-scenario stops for an incumbent (inactive ones when early_stop is off or there is no
  /// finite incumbent).
  std::vector<EarlyStop> StopsFor(const ControllerSpec& spec, double incumbent) const;
  /// Everything about one point (for the report of the best one).
  Detail Evaluate(const std::vector<double>& u) const { return EvaluateSpec(SpecAt(u)); }
  /// Everything about a given gain set (e.g. the start gains).
  /// `incumbent` (+inf = none) enables the early stop (ObjectiveOptions::early_stop).
  Detail EvaluateSpec(const ControllerSpec& spec, bool stoppable = false,
                      double incumbent = std::numeric_limits<double>::infinity()) const;

  ControllerSpec SpecAt(const std::vector<double>& u) const;
  /// Replaces the local scenario loop (pool or serial) by `dispatch`; an empty one restores it.
  void SetDispatch(ScenarioDispatch dispatch) { dispatch_ = std::move(dispatch); }
  std::size_t num_constraints() const { return ConstraintNames(options_).size(); }
  const ObjectiveOptions& options() const { return options_; }
  /// The penalty weight to give the optimizer (failure_cost).
  double penalty_weight() const { return options_.failure_cost; }

 private:
  const DecisionSpace& space_;
  ControllerSpec base_;
  const ScenarioSet& set_;
  ScenarioRunner runner_;
  ObjectiveOptions options_;
  double duration_;
  ThreadPool* pool_;
  ScenarioDispatch dispatch_;
};

}  // namespace pneutune::tune
