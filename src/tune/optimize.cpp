// SPDX-License-Identifier: MIT
#include "pneutune/tune/optimize.h"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <mutex>
#include <sstream>

#include "pneutune/io/error.h"
#include "pneutune/tune/significant_digits.h"
#include "pneutune/tune/stop_signal.h"

namespace pneutune::tune {
namespace {

const std::vector<std::string> kGlobal = {
    "GN_CRS2_LM",     "GN_ISRES",         "GN_DIRECT", "GN_DIRECT_L", "GN_DIRECT_L_RAND",
    "GN_ORIG_DIRECT", "GN_ORIG_DIRECT_L", "GN_MLSL",   "GN_MLSL_LDS", "GN_ESCH",
    "GN_AGS"};
const std::vector<std::string> kLocal = {"LN_BOBYQA",     "LN_SBPLX",        "LN_COBYLA",
                                         "LN_NELDERMEAD", "LN_NEWUOA_BOUND", "LN_PRAXIS"};

bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

nlopt_algorithm AlgorithmOf(const std::string& name) {
  const nlopt_algorithm a = nlopt_algorithm_from_string(name.c_str());
  return a;
}

// NLopt's RNG (CRS2, ISRES, MLSL, ESCH, PRAXIS) is a process global: one run at a time.
std::mutex& NloptMutex() {
  static std::mutex m;
  return m;
}

// RAII owner of an nlopt_opt.
struct NloptHandle {
  nlopt_opt o = nullptr;
  explicit NloptHandle(nlopt_opt x) : o(x) {}
  ~NloptHandle() {
    if (o) nlopt_destroy(o);
  }
  NloptHandle(const NloptHandle&) = delete;
  NloptHandle& operator=(const NloptHandle&) = delete;
};

double Sanitize(double v) { return std::isfinite(v) ? v : kNonFinitePenalty; }

// g up to a multiple of `res` (a violation stays a violation).
double RoundUp(double g, double res) { return res > 0.0 ? std::ceil(g / res) * res : g; }

// A feasible evaluated point, for tie-breaking and the flatness report.
struct Visited {
  std::vector<double> x;
  Evaluation eval;
};

// The state of one optimization across its stages: every evaluation NLopt asks for, the best
// point, the stop conditions, progress and checkpoints.
class OptimizationRun {
 public:
  OptimizationRun(const Problem& problem, const OptimizeOptions& options)
      : problem_(problem), options_(options), start_(Clock::now()), last_progress_(start_) {}

  using Clock = std::chrono::steady_clock;

  double Elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  // --- called through NLopt ---------------------------------------------------------------
  // Evaluates x outside NLopt (the start point); no stage is running.
  void EvaluateOutside(const std::vector<double>& x) {
    stage_ = "start";
    opt_ = nullptr;
    have_last_ = false;
    Evaluate(x.data());
  }

  double Objective(const double* x) {
    const Evaluation* e = Evaluate(x);
    if (!e) return best_valid_ ? best_penalized_ : kNonFinitePenalty;
    return use_nlopt_constraints_ ? e->cost : Penalized(*e);
  }

  void Constraints(unsigned m, double* result, const double* x) {
    const Evaluation* e = Evaluate(x);
    for (unsigned i = 0; i < m; ++i) result[i] = e ? e->constraints[i] : 0.0;
  }

  // --- stage control ------------------------------------------------------------------------
  void BeginStage(const std::string& name, nlopt_opt opt, bool nlopt_constraints) {
    stage_ = name;
    opt_ = opt;
    stage_evals_ = 0;
    use_nlopt_constraints_ = nlopt_constraints;
    have_last_ = false;
  }
  std::size_t stage_evaluations() const { return stage_evals_; }
  bool interrupted() const { return interrupted_; }
  std::exception_ptr error() const { return error_; }

  // Answers the first evaluations from a checkpoint's journal (see OptimizeOptions::resume).
  void Resume(const CheckpointState& s) { replay_ = &s.journal; }
  std::size_t replayed() const { return replay_pos_; }
  const std::vector<double>& min_constraints() const { return min_constraints_; }
  std::size_t early_stops() const { return early_stops_; }
  double work_saved_fraction() const {
    return evaluations_ > 0 ? 1.0 - work_sum_ / static_cast<double>(evaluations_) : 0.0;
  }

  bool has_best() const { return best_valid_; }
  const std::vector<double>& best_x() const { return best_x_; }
  const Evaluation& best() const { return best_; }
  double best_penalized() const { return best_penalized_; }
  bool best_feasible() const { return best_feasible_; }
  std::size_t evaluations() const { return evaluations_; }
  const std::string& stage() const { return stage_; }
  const std::vector<Visited>& visited() const { return visited_; }

  CheckpointState State(const std::string& stage) const {
    CheckpointState s;
    s.stage = stage;
    s.journal = journal_;
    s.evaluations = evaluations_;
    s.best_x = best_x_;
    s.best_cost = best_.cost;
    s.best_penalized = best_penalized_;
    s.best_feasible = best_feasible_;
    return s;
  }

  void ReportProgress() {
    if (!options_.progress) return;
    ProgressInfo p;
    p.stage = stage_;
    p.evaluations = evaluations_;
    p.stage_evaluations = stage_evals_;
    p.best_cost = best_.cost;
    p.best_feasible = best_feasible_;
    p.elapsed_s = Elapsed();
    p.rate = p.elapsed_s > 0 ? static_cast<double>(call_evals_) / p.elapsed_s : 0.0;
    options_.progress(p);
  }

  double Penalized(const Evaluation& e) const {
    double pen = 0.0;
    for (double g : e.constraints) pen += std::max(0.0, g);
    return e.cost + options_.penalty_weight * pen;
  }

 private:
  static bool Feasible(const Evaluation& e) {
    for (double g : e.constraints) {
      if (g > 0.0) return false;
    }
    return true;
  }

  // Returns the evaluation at x (cached if x repeats), or nullptr when stopping.
  const Evaluation* Evaluate(const double* x) {
    const std::size_t n = problem_.lower.size();
    if (have_last_ && std::equal(x, x + n, last_x_.begin())) return &last_;
    if (error_ || StopRequested()) {
      interrupted_ = interrupted_ || StopRequested();
      if (opt_) nlopt_force_stop(opt_);
      return nullptr;
    }
    last_x_.assign(x, x + n);
    const bool replaying = replay_ && replay_pos_ < replay_->size();
    if (replaying) {
      const JournalEntry& rec = (*replay_)[replay_pos_];
      if (rec.x != last_x_ || rec.eval.constraints.size() != problem_.num_constraints) {
        // Same problem, same seed, same answers: NLopt must ask for the same points. It did not,
        // so the journal is not this run's (or the NLopt library changed).
        error_ = std::make_exception_ptr(InputError(
            "checkpoint: evaluation " + std::to_string(replay_pos_ + 1) +
            " of this run asks for another point than the checkpoint recorded: it was written by another "
            "run (or another NLopt version); delete it or resume with --no-resume"));
        have_last_ = false;
        if (opt_) nlopt_force_stop(opt_);
        return nullptr;
      }
      last_ = rec.eval;  // already rounded as below
      ++replay_pos_;
    } else {
      try {
        // The incumbent: the best feasible cost before this evaluation (as the search saw it).
        const double incumbent =
            best_valid_ && best_feasible_ ? best_.cost : std::numeric_limits<double>::infinity();
        last_ = problem_.bounded_objective ? problem_.bounded_objective(last_x_, incumbent)
                                           : problem_.objective(last_x_);
      } catch (const EvaluationStopped&) {
        have_last_ = false;  // last_x_ no longer matches last_
        interrupted_ = true;
        if (opt_) nlopt_force_stop(opt_);
        return nullptr;
      } catch (...) {
        error_ = std::current_exception();
        if (opt_) nlopt_force_stop(opt_);
        return nullptr;
      }
      last_.cost = RoundToSignificantDigits(Sanitize(last_.cost), options_.cost_digits);
      last_.constraints.resize(problem_.num_constraints, 0.0);
      for (double& g : last_.constraints) g = RoundUp(Sanitize(g), options_.constraint_resolution);
      for (double& k : last_.tie_keys) k = RoundToSignificantDigits(Sanitize(k), options_.cost_digits);
      ++call_evals_;
    }
    journal_.push_back({last_x_, last_});
    // A stopped evaluation's constraints come from partial runs: they tell nothing of reach.
    if (!last_.stopped) {
      if (min_constraints_.empty()) min_constraints_ = last_.constraints;
      for (std::size_t i = 0; i < min_constraints_.size(); ++i) {
        min_constraints_[i] = std::min(min_constraints_[i], last_.constraints[i]);
      }
    }
    have_last_ = true;
    ++evaluations_;
    ++stage_evals_;

    const bool feasible = Feasible(last_);
    const double pen = Penalized(last_);
    if (last_.stopped) ++early_stops_;
    work_sum_ += last_.work;
    // A stopped evaluation is only a bound: never a tie or near-optimal candidate, never the best
    // (its cost exceeds the incumbent anyway; this makes "the best is fully evaluated" explicit).
    if (feasible && !last_.stopped) visited_.push_back({last_x_, last_});
    // Feasible points beat infeasible ones; among equals the lower (penalized) cost wins.
    const bool better =
        !best_valid_ ||
        (!last_.stopped &&
         ((feasible && !best_feasible_) ||
          (feasible == best_feasible_ && (feasible ? last_.cost < best_.cost : pen < best_penalized_))));
    if (better) {
      best_valid_ = true;
      best_x_ = last_x_;
      best_ = last_;
      best_penalized_ = pen;
      best_feasible_ = feasible;
    }

    // A replayed evaluation's checkpoint is already on disk.
    if (!replaying && options_.checkpoint && options_.checkpoint_every > 0 &&
        evaluations_ % options_.checkpoint_every == 0) {
      options_.checkpoint(State(stage_));
    }
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_progress_).count() >= options_.progress_interval_s) {
      last_progress_ = now;
      ReportProgress();
    }
    return &last_;
  }

  const Problem& problem_;
  const OptimizeOptions& options_;
  Clock::time_point start_, last_progress_;
  std::string stage_;
  nlopt_opt opt_ = nullptr;
  bool use_nlopt_constraints_ = false;
  std::vector<double> last_x_;
  Evaluation last_;
  bool have_last_ = false;
  std::size_t evaluations_ = 0, stage_evals_ = 0, call_evals_ = 0;
  bool best_valid_ = false, best_feasible_ = false;
  std::vector<double> best_x_;
  Evaluation best_;
  double best_penalized_ = 0.0;
  bool interrupted_ = false;
  const std::vector<JournalEntry>* replay_ = nullptr;  // a resumed checkpoint's journal
  std::size_t replay_pos_ = 0;
  std::vector<JournalEntry> journal_;    // every evaluation so far, for checkpoints
  std::vector<double> min_constraints_;  // per constraint, the lowest value evaluated
  std::exception_ptr error_;
  std::vector<Visited> visited_;  // feasible evaluations, in order
  std::size_t early_stops_ = 0;
  double work_sum_ = 0.0;
};

// a < b lexicographically on the tie keys (a missing key counts as 0).
bool TieKeysLess(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = std::max(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const double x = i < a.size() ? a[i] : 0.0, y = i < b.size() ? b[i] : 0.0;
    if (x != y) return x < y;
  }
  return false;
}

// Breaks ties among the feasible points near the lowest cost and collects the flat region.
void ResolveFlatOptimum(const OptimizationRun& runner, const OptimizeOptions& options,
                        OptimizeResult& result) {
  result.lowest_x = result.x;
  result.lowest = result.best;
  if (!result.feasible) return;
  const double lowest = result.best.cost;
  const double flat_limit = lowest + options.flat_tolerance_rel * std::abs(lowest);
  const double tie_limit = lowest + options.tie_tolerance_rel * std::abs(lowest);
  const Visited* chosen = nullptr;
  for (const Visited& v : runner.visited()) {
    if (v.eval.cost <= flat_limit) result.near_optimal.push_back(v.x);
    if (options.tie_tolerance_rel <= 0.0 || v.eval.cost > tie_limit) continue;
    // Smallest tie keys; equal keys: lower cost; equal cost: the earlier point.
    if (!chosen || TieKeysLess(v.eval.tie_keys, chosen->eval.tie_keys) ||
        (!TieKeysLess(chosen->eval.tie_keys, v.eval.tie_keys) && v.eval.cost < chosen->eval.cost)) {
      chosen = &v;
    }
  }
  if (chosen && chosen->x != result.x) {
    result.x = chosen->x;
    result.best = chosen->eval;
    result.penalized = chosen->eval.cost;  // feasible: no penalty
    result.tie_broken = true;
  }
}

extern "C" double ObjectiveThunk(unsigned, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free algorithms only (Validate rejects the others)
  return static_cast<OptimizationRun*>(data)->Objective(x);
}

extern "C" void ConstraintThunk(unsigned m, double* result, unsigned, const double* x, double* grad,
                                void* data) {
  (void)grad;
  static_cast<OptimizationRun*>(data)->Constraints(m, result, x);
}

bool UseNloptConstraints(const std::string& algorithm, const Problem& problem, ConstraintMode mode) {
  if (problem.num_constraints == 0 || mode == ConstraintMode::kPenalty) return false;
  return SupportsInequalityConstraints(algorithm);
}

void ValidateAlgorithm(const std::string& what, const std::string& name,
                       const std::vector<std::string>& allowed) {
  if (!Contains(allowed, name)) {
    throw InputError(what + ": expected one of " + Join(allowed) + " or none, got '" + name + "'");
  }
}

// Runs one NLopt stage from x (in/out). Returns NLopt's result.
nlopt_result RunStage(OptimizationRun& runner, const Problem& problem, const OptimizeOptions& options,
                      const std::string& stage, const std::string& algorithm, std::size_t budget,
                      double time_left, std::vector<double>& x, bool& nlopt_constraints) {
  const unsigned n = static_cast<unsigned>(problem.lower.size());
  NloptHandle opt(nlopt_create(AlgorithmOf(algorithm), n));
  if (!opt.o) throw InputError(stage + " algorithm " + algorithm + ": NLopt could not create it");
  nlopt_set_lower_bounds(opt.o, problem.lower.data());
  nlopt_set_upper_bounds(opt.o, problem.upper.data());
  nlopt_set_maxeval(opt.o, static_cast<int>(budget));
  if (time_left > 0.0) nlopt_set_maxtime(opt.o, time_left);
  nlopt_set_min_objective(opt.o, ObjectiveThunk, &runner);
  nlopt_constraints = UseNloptConstraints(algorithm, problem, options.constraints);
  if (nlopt_constraints) {
    const std::vector<double> tol(problem.num_constraints, 0.0);
    nlopt_add_inequality_mconstraint(opt.o, static_cast<unsigned>(problem.num_constraints), ConstraintThunk,
                                     &runner, tol.data());
  }
  if (options.population > 0) nlopt_set_population(opt.o, static_cast<unsigned>(options.population));

  NloptHandle local(nullptr);
  if (stage == "local") {
    std::vector<double> dx(n);
    for (unsigned i = 0; i < n; ++i)
      dx[i] = options.local_initial_step * (problem.upper[i] - problem.lower[i]);
    nlopt_set_initial_step(opt.o, dx.data());
    if (options.local_xtol_rel > 0) nlopt_set_xtol_rel(opt.o, options.local_xtol_rel);
    if (options.local_ftol_rel > 0) nlopt_set_ftol_rel(opt.o, options.local_ftol_rel);
  } else if (algorithm == "GN_MLSL" || algorithm == "GN_MLSL_LDS") {
    local.o = nlopt_create(AlgorithmOf(options.mlsl_local_algorithm), n);
    nlopt_set_xtol_rel(local.o, 1e-4);
    nlopt_set_maxeval(local.o, static_cast<int>(std::max<std::size_t>(20, budget / 10)));
    nlopt_set_local_optimizer(opt.o, local.o);
  }

  for (unsigned i = 0; i < n; ++i) x[i] = std::clamp(x[i], problem.lower[i], problem.upper[i]);
  runner.BeginStage(stage, opt.o, nlopt_constraints);
  double f = 0.0;
  return nlopt_optimize(opt.o, x.data(), &f);
}

std::string ResultName(nlopt_result r) {
  const char* s = nlopt_result_to_string(r);
  return s ? s : std::to_string(static_cast<int>(r));
}

}  // namespace

std::vector<std::string> GlobalAlgorithmNames() { return kGlobal; }
std::vector<std::string> LocalAlgorithmNames() { return kLocal; }

bool SupportsInequalityConstraints(const std::string& a) {
  return a == "GN_ISRES" || a == "LN_COBYLA" || a == "GN_ORIG_DIRECT" || a == "GN_ORIG_DIRECT_L";
}

std::string NloptVersion() {
  int major = 0, minor = 0, bugfix = 0;
  nlopt_version(&major, &minor, &bugfix);
  return "nlopt " + std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(bugfix);
}

void Problem::Validate() const {
  const std::size_t n = lower.size();
  if (n == 0) throw InputError("tuning problem: expected at least one decision variable, got none");
  if (upper.size() != n || x0.size() != n) {
    throw InputError("tuning problem: bounds and start point have different sizes (" + std::to_string(n) +
                     ", " + std::to_string(upper.size()) + ", " + std::to_string(x0.size()) + ")");
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || !(lower[i] < upper[i])) {
      throw InputError("tuning problem: variable " + std::to_string(i) +
                       ": expected finite bounds lower < upper, got [" + std::to_string(lower[i]) + ", " +
                       std::to_string(upper[i]) + "]");
    }
    if (!(x0[i] >= lower[i] && x0[i] <= upper[i])) {
      throw InputError("tuning problem: variable " + std::to_string(i) + ": start " + std::to_string(x0[i]) +
                       " outside [" + std::to_string(lower[i]) + ", " + std::to_string(upper[i]) + "]");
    }
  }
  if (!objective && !bounded_objective) throw InputError("tuning problem: no objective");
}

void OptimizeOptions::Validate(std::size_t dimension) const {
  if (global_algorithm != "none") ValidateAlgorithm("global algorithm", global_algorithm, kGlobal);
  if (local_algorithm != "none") ValidateAlgorithm("local algorithm", local_algorithm, kLocal);
  if (global_algorithm == "GN_MLSL" || global_algorithm == "GN_MLSL_LDS") {
    ValidateAlgorithm("MLSL local algorithm", mlsl_local_algorithm, kLocal);
  }
  if (global_algorithm == "none" && local_algorithm == "none") {
    throw InputError("optimizer: expected a global or a local algorithm, got none for both");
  }
  if (global_algorithm != "none" && global_evals == 0 && !resume) {
    throw InputError("optimizer: global stage " + global_algorithm +
                     ": expected an evaluation budget >= 1, got 0");
  }
  if (local_algorithm != "none" && local_evals == 0) {
    throw InputError("optimizer: local stage " + local_algorithm +
                     ": expected an evaluation budget >= 1, got 0");
  }
  if (global_evals > 1000000000 || local_evals > 1000000000) {
    throw InputError("optimizer: expected evaluation budgets <= 1e9");
  }
  if (!(max_time_s >= 0.0) || !std::isfinite(max_time_s)) {
    throw InputError("optimizer: max time: expected a finite number >= 0 s, got " +
                     std::to_string(max_time_s));
  }
  if (!(local_initial_step > 0.0 && local_initial_step <= 1.0)) {
    throw InputError("optimizer: local initial step: expected a fraction of the box in (0, 1], got " +
                     std::to_string(local_initial_step));
  }
  if (!(local_xtol_rel >= 0.0) || !(local_ftol_rel >= 0.0)) {
    throw InputError("optimizer: local tolerances: expected >= 0");
  }
  if (!(penalty_weight > 0.0) || !std::isfinite(penalty_weight)) {
    throw InputError("optimizer: penalty weight: expected a finite number > 0, got " +
                     std::to_string(penalty_weight));
  }
  if (cost_digits < 0 || cost_digits > 17) {
    throw InputError("optimizer: cost digits: expected 0 (all) to 17, got " + std::to_string(cost_digits));
  }
  if (!(constraint_resolution >= 0.0) || !std::isfinite(constraint_resolution)) {
    throw InputError("optimizer: constraint resolution: expected a finite number >= 0");
  }
  if (!(tie_tolerance_rel >= 0.0 && tie_tolerance_rel < 1.0) ||
      !(flat_tolerance_rel >= 0.0 && flat_tolerance_rel < 1.0)) {
    throw InputError("optimizer: tie and flatness tolerances: expected fractions in [0, 1), got " +
                     std::to_string(tie_tolerance_rel) + " and " + std::to_string(flat_tolerance_rel));
  }
  if (!(progress_interval_s >= 0.0)) throw InputError("optimizer: progress interval: expected >= 0 s");
  if (constraints == ConstraintMode::kNlopt) {
    for (const auto& a : {global_algorithm, local_algorithm}) {
      if (a != "none" && !SupportsInequalityConstraints(a)) {
        throw InputError(
            "optimizer: constraint mode nlopt: algorithm " + a +
            " does not support inequality constraints (use GN_ISRES, GN_ORIG_DIRECT(_L), LN_COBYLA or "
            "the penalty mode)");
      }
    }
  }
  if (resume && resume->best_x.size() != dimension) {
    throw InputError("checkpoint: expected a best point with " + std::to_string(dimension) +
                     " variables, got " + std::to_string(resume->best_x.size()));
  }
}

OptimizeResult Optimize(const Problem& problem, const OptimizeOptions& options) {
  problem.Validate();
  options.Validate(problem.lower.size());
  std::lock_guard<std::mutex> lock(NloptMutex());

  OptimizationRun runner(problem, options);
  OptimizeResult result;
  std::vector<double> x = problem.x0;
  const auto time_left = [&]() -> double {
    if (options.max_time_s <= 0.0) return 0.0;
    return std::max(1e-3, options.max_time_s - runner.Elapsed());
  };
  const auto out_of_time = [&] { return options.max_time_s > 0.0 && runner.Elapsed() >= options.max_time_s; };

  auto run = [&](const std::string& stage, const std::string& algorithm, std::size_t budget,
                 std::uint64_t seed) {
    nlopt_srand(static_cast<unsigned long>(seed));
    const double t0 = runner.Elapsed();
    StageReport rep;
    rep.name = stage;
    rep.algorithm = algorithm;
    const nlopt_result r =
        RunStage(runner, problem, options, stage, algorithm, budget, time_left(), x, rep.nlopt_constraints);
    rep.status = ResultName(r);
    rep.evaluations = runner.stage_evaluations();
    rep.best_cost = runner.has_best() ? runner.best().cost : 0.0;
    rep.elapsed_s = runner.Elapsed() - t0;
    result.stages.push_back(rep);
    if (runner.error()) std::rethrow_exception(runner.error());
    if (runner.has_best()) x = runner.best_x();
  };

  if (options.resume) {
    runner.Resume(*options.resume);
    result.resumed = true;
  }
  if (options.evaluate_start) {
    runner.EvaluateOutside(x);
    if (runner.error()) std::rethrow_exception(runner.error());
  }
  if (options.global_algorithm != "none" && !runner.interrupted()) {
    run("global", options.global_algorithm, options.global_evals, options.seed);
  }
  if (options.local_algorithm != "none" && !runner.interrupted() && !out_of_time()) {
    run("local", options.local_algorithm, options.local_evals, options.seed + 1);
  }
  runner.ReportProgress();

  result.interrupted = runner.interrupted();
  result.x = runner.has_best() ? runner.best_x() : x;
  result.best = runner.best();
  result.penalized = runner.best_penalized();
  result.feasible = runner.best_feasible();
  result.evaluations = runner.evaluations();
  result.replayed = runner.replayed();
  result.min_constraints = runner.min_constraints();
  result.early_stops = runner.early_stops();
  result.work_saved_fraction = runner.work_saved_fraction();
  result.elapsed_s = runner.Elapsed();
  ResolveFlatOptimum(runner, options, result);
  if (options.checkpoint) options.checkpoint(runner.State(result.interrupted ? runner.stage() : "done"));
  return result;
}

}  // namespace pneutune::tune
