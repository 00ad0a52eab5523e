// SPDX-License-Identifier: MIT
#pragma once
// Two-stage derivative-free minimization with NLopt: a global stage (GN_CRS2_LM, GN_ISRES,
// GN_DIRECT_L, GN_MLSL_LDS + local, ...) and a local polish (LN_BOBYQA, LN_SBPLX, LN_COBYLA, ...)
// started from the best point found. The objective is abstract, so the same driver tunes any
// controller (and is tested on analytic functions).
//
// Reproducibility: NLopt's random generator is process-global, so Optimize() holds a global
// lock for the whole run and reseeds it (nlopt_srand) before each stage. With evaluation budgets
// only, the same problem + options give bit-identical results; a time budget does not.
// Constraints: g_i(x) <= 0 is feasible. They go to NLopt as inequality constraints where the
// algorithm supports them (ConstraintMode::kNlopt / kAuto), else they become the penalty
// cost + penalty_weight·Σ max(0, g_i) (so the objective should scale g_i in cost units).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace pneutune::tune {

/// One objective evaluation. `cost` should be finite; constraint values g_i <= 0 are feasible.
/// A non-finite cost or constraint is replaced by kNonFinitePenalty before NLopt sees it.
struct Evaluation {
  double cost = 0.0;
  std::vector<double> constraints;
  /// Secondary criteria, lower is better, compared in order among points whose costs tie within
  /// OptimizeOptions::tie_tolerance_rel (e.g. how aggressive the gains are). May be empty.
  std::vector<double> tie_keys;
  /// The objective stopped this evaluation early (see Problem::bounded_objective): `cost` is a
  /// deterministic lower bound known to exceed the incumbent, so the point is never the best, a
  /// tie or near-optimal.
  bool stopped = false;
  double work = 1.0;  ///< fraction of a full evaluation's simulation it ran (for the report)
};

/// The value that replaces NaN/inf so that no NaN ever reaches NLopt.
inline constexpr double kNonFinitePenalty = 1e30;

/// The objective. It must not throw (return a penalty at infeasible points); it is called from
/// one thread at a time (it may use a thread pool inside).
using Objective = std::function<Evaluation(const std::vector<double>& x)>;

/// A box-bounded problem with `num_constraints` inequality constraints.
struct Problem {
  std::vector<double> lower, upper;  ///< finite box, lower < upper
  std::vector<double> x0;            ///< start (inside the box); the local stage starts here if
                                     ///< there is no global stage
  std::size_t num_constraints = 0;
  Objective objective;
  /// Optional, used instead of `objective` when set: also told the incumbent, the raw cost of the
  /// best feasible point evaluated before this one (+inf while there is none). It may then stop a
  /// hopeless evaluation early and return Evaluation::stopped with a cost > incumbent. The
  /// incumbent is a function of the evaluations before, in order, so a resumed run that replays
  /// its journal hands every later evaluation the same incumbent as an uninterrupted run.
  std::function<Evaluation(const std::vector<double>& x, double incumbent)> bounded_objective;
  /// Throws InputError for mismatched sizes, an empty or inverted box, x0 outside it.
  void Validate() const;
};

enum class ConstraintMode {
  kAuto,     ///< NLopt constraints where the algorithm supports them, penalty elsewhere
  kPenalty,  ///< always the penalty
  kNlopt,    ///< NLopt constraints; an algorithm without support is an InputError
};

/// Progress report (stderr printing is the caller's business).
struct ProgressInfo {
  std::string stage;            ///< "global" or "local"
  std::size_t evaluations = 0;  ///< total, including a resumed run's earlier ones
  std::size_t stage_evaluations = 0;
  double best_cost = 0.0;  ///< raw cost of the best point
  bool best_feasible = false;
  double elapsed_s = 0.0;  ///< since this Optimize() call started
  double rate = 0.0;       ///< evaluations per second in this call
};

/// One evaluation of a run as the search saw it (cost and constraints already rounded).
struct JournalEntry {
  std::vector<double> x;
  Evaluation eval;
};

/// What a checkpoint stores and a resumed run starts from. The journal holds every evaluation of
/// the run so far, in order: a resumed run replays it (NLopt asks for the same points and gets the
/// same answers, its random generator being reseeded per stage) and so continues the very stage it
/// stopped in, with the result an uninterrupted run would have given, bit for bit.
struct CheckpointState {
  std::string stage;  ///< stage running when written: "start", "global", "local" or "done"
  std::size_t evaluations = 0;
  std::vector<double> best_x;
  double best_cost = 0.0;       ///< raw cost at best_x
  double best_penalized = 0.0;  ///< cost + penalty at best_x
  bool best_feasible = false;
  std::vector<JournalEntry> journal;  ///< evaluations 1 … evaluations, in order
};

struct OptimizeOptions {
  /// NLopt name without "NLOPT_", or "none". GN_MLSL_LDS (Sobol starts + local searches) was the
  /// most reliable on the three controllers; GN_CRS2_LM is the usual alternative.
  std::string global_algorithm = "GN_MLSL_LDS";
  std::string local_algorithm = "LN_BOBYQA";       ///< polish; "none" skips it
  std::string mlsl_local_algorithm = "LN_BOBYQA";  ///< inner optimizer of GN_MLSL / GN_MLSL_LDS
  std::size_t global_evals = 1000;                 ///< evaluation budget of the global stage
  std::size_t local_evals = 300;                   ///< evaluation budget of the local stage
  double max_time_s = 0.0;                         ///< wall-time budget of the whole run; 0 = none
  std::uint64_t seed = 1;                          ///< nlopt_srand seed
  std::size_t population = 0;                      ///< CRS2/ISRES/MLSL population; 0 = NLopt's default
  /// Evaluate problem.x0 first (one evaluation), so the result is never worse than the start
  /// whatever the global algorithm samples.
  bool evaluate_start = true;
  ConstraintMode constraints = ConstraintMode::kAuto;
  double penalty_weight = 1.0;
  double local_initial_step = 0.05;  ///< local stage's first step, as a fraction of the box width
  double local_xtol_rel = 1e-6;      ///< local stage stops when x moves less than this (relative)
  double local_ftol_rel = 0.0;       ///< local stage's relative cost tolerance (0 = off)

  /// Resolution of what the search sees. The cost is rounded to `cost_digits` significant digits
  /// (0 = all) and each constraint value up to a multiple of `constraint_resolution` (0 = exact;
  /// rounding up never makes a violation feasible) before NLopt and the best-point bookkeeping see
  /// them. Digits below what the model determines then cannot steer the search: on a flat optimum
  /// a change of the plant in the 15th digit otherwise sends NLopt down another path.
  int cost_digits = 0;
  double constraint_resolution = 0.0;
  /// Flat optima: feasible evaluated points whose cost is within tie_tolerance_rel·|lowest| of
  /// the lowest cost are ties, and the result is the tie with the smallest tie_keys (compared in
  /// order), then the lowest cost, then the earliest. 0 = the lowest cost wins.
  double tie_tolerance_rel = 0.0;
  /// The flatness report (OptimizeResult::near_optimal) collects the feasible evaluated points
  /// within flat_tolerance_rel·|lowest| of the lowest cost.
  double flat_tolerance_rel = 0.01;

  std::function<void(const ProgressInfo&)> progress;  ///< called about every progress_interval_s
  double progress_interval_s = 1.0;
  std::function<void(const CheckpointState&)> checkpoint;  ///< called every checkpoint_every
  std::size_t checkpoint_every = 50;                       ///< evaluations, and at the end

  /// Resume: run from the start as usual, but answer the first resume->journal.size() evaluations
  /// from the journal instead of the objective (a point that differs from the journal's is an
  /// InputError: the checkpoint belongs to another problem). The run then continues in the stage
  /// it was stopped in, and ends as an uninterrupted run with evaluation budgets would.
  std::optional<CheckpointState> resume;

  /// Throws InputError for an unknown or unsuitable algorithm name (gradient-based ones are
  /// rejected), zero budgets of a stage that runs, bad tolerances, a resume point of the wrong size.
  void Validate(std::size_t dimension) const;
};

struct StageReport {
  std::string name;  ///< "global" or "local"
  std::string algorithm;
  std::size_t evaluations = 0;
  std::string status;              ///< NLopt's result code ("MAXEVAL_REACHED", "FORCED_STOP", ...)
  bool nlopt_constraints = false;  ///< constraints went to NLopt (else penalty)
  double best_cost = 0.0;          ///< raw cost of the overall best at the end of the stage
  double elapsed_s = 0.0;
};

struct OptimizeResult {
  std::vector<double> x;   ///< best point: feasible ones first, then the lowest cost; among ties
                           ///< of the cost (tie_tolerance_rel) the smallest tie_keys
  Evaluation best;         ///< the objective's evaluation at x
  double penalized = 0.0;  ///< cost + penalty at x
  bool feasible = false;
  std::size_t evaluations = 0;  ///< total, including a resumed run's earlier ones
  std::vector<StageReport> stages;
  std::vector<double> lowest_x;  ///< the point of the lowest cost (= x unless a tie was broken)
  Evaluation lowest;             ///< its evaluation (as the search saw it)
  bool tie_broken = false;       ///< x is a less aggressive tie of lowest_x
  /// Feasible evaluated points within flat_tolerance_rel of the lowest cost (x vectors, in the
  /// order evaluated, a resumed run's replayed ones included).
  std::vector<std::vector<double>> near_optimal;
  bool interrupted = false;  ///< a stop was requested (StopRequested()) before the end
  /// The lowest value each constraint took over all evaluations (as the search saw them): how
  /// close the search came to meeting it, when no point met them all.
  std::vector<double> min_constraints;
  bool resumed = false;
  std::size_t replayed = 0;     ///< evaluations answered from the resumed checkpoint's journal
  std::size_t early_stops = 0;  ///< evaluations stopped early (Evaluation::stopped), replayed ones included
  double work_saved_fraction = 0.0;  ///< 1 − mean Evaluation::work over all evaluations
  double elapsed_s = 0.0;
};

/// Minimizes problem.objective. Never throws for a stopped run (the best-so-far is returned with
/// interrupted = true); throws InputError for invalid problems/options, and rethrows an exception
/// that escaped the objective after stopping NLopt.
OptimizeResult Optimize(const Problem& problem, const OptimizeOptions& options);

/// Derivative-free NLopt algorithms accepted for each stage.
std::vector<std::string> GlobalAlgorithmNames();
std::vector<std::string> LocalAlgorithmNames();
/// True if NLopt handles inequality constraints for this algorithm (GN_ISRES, LN_COBYLA,
/// GN_ORIG_DIRECT, GN_ORIG_DIRECT_L).
bool SupportsInequalityConstraints(const std::string& algorithm);
/// "nlopt 2.7.1".
std::string NloptVersion();

}  // namespace pneutune::tune
