// SPDX-License-Identifier: MIT
// Staged fitting, the design-start race and the pole-swap restart.
//
// Why staged fitting and the pole-swap restart (measured on the golden logs, Table 2 start):
// - With stiff continuity (weight 10) fitting the eight default parameters from Table 2 in two
//   stages (valve+viscous+Coulomb, then all friction) stalled: vs and ΔF are barely seen (Fs − Fc
//   moves friction by ~10 mN) and their first Gauss-Newton steps threw vs by e-folds to its bound,
//   into a valley where the film model (vb) imitates the Stribeck drop, at 4× the noise cost. The
//   stages are therefore: (1) valve, viscous and Coulomb; (2) + presliding stiffness σ0; (3) + ΔF;
//   (4) + vs, n; (5) + film dynamics. Coulomb friction belongs to stage 1 because it acts at the
//   mechanical node only: it is what tells the valve pole from the mechanical pole, which fit the
//   linear part equally well swapped. With the default weight 1, FitStrategy::kDirect (all at
//   once) also converged on all four golden/closed-loop test sets, in 2–3× fewer iterations; the
//   staged default is kept as the safer choice for starts farther away than 20–40 %.
// - With the Table 2 poles (0.080 s, 0.086 s) between the truth and its mirror, stage 1 lands in
//   either basin. After stage 1 the mirrored point (T_air ↔ (m+T)/σ2, forces scaled to keep the
//   velocity per volt) is fitted too and the lower cost continues; a mirror run that is still
//   > 1.5× the other's cost after 10 iterations, or whose T_air returns to the other's, is
//   stopped (SwapWatch). The contest is repeated on the full free set at the end, where a near
//   tie is reported as ambiguous.
// Both cost little next to the fit itself: early stages run on short Jets.

#include "pneutune/identify/fit_solve.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>

#include "pneutune/identify/multi_start.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Initial trust-region radius of the stages after the first (see FitStages).
constexpr double kLaterStageRadius = 1e4;
/// Iteration cap of a pole-swap run (a competitive mirror converges in ~20-40 on the golden logs).
constexpr int kMaxSwapIterations = 40;
/// Iterations each racer of the design-start race gets before the lower cost continues.
constexpr int kRaceIterations = 8;

class ProgressCallback : public ceres::IterationCallback {
 public:
  ProgressCallback(std::ostream* out, std::string stage) : out_(out), stage_(std::move(stage)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (out_ != nullptr) {
      std::ostringstream line;
      line.precision(6);
      line << "fit: [" << stage_ << "] iter " << s.iteration << "  cost " << s.cost << "  |g| "
           << s.gradient_max_norm << "  "
           << (s.iteration == 0       ? "start"
               : s.step_is_successful ? "step ok"
                                      : "rejected")
           << "  " << s.cumulative_time_in_seconds << " s\n";
      *out_ << line.str() << std::flush;
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  std::ostream* out_;
  std::string stage_;
};

ceres::Solver::Options SolverOptions(const FitOptions& opt) {
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  // Dogleg rather than Levenberg–Marquardt: on the output-error problems LM's first stage crawled
  // along the σ2–T_air–K_air valley and stopped on the function tolerance far above the valley
  // floor (the fit of docs/identification.md: 59 iterations to a cost of 1.53e6, dogleg 22 to 2.30e5), and
  // the whole fit took 129 iterations against dogleg's 70.
  so.trust_region_strategy_type = ceres::DOGLEG;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
#if !defined(CERES_NO_SUITESPARSE)
  so.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
#else
  so.sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
#endif
  so.max_num_iterations = opt.max_iterations;
  so.function_tolerance = opt.function_tolerance;
  so.gradient_tolerance = opt.gradient_tolerance;
  so.parameter_tolerance = opt.parameter_tolerance;
  so.num_threads = opt.num_threads;
  // With bounds Ceres runs a projected Armijo line search on every step; with polynomial
  // interpolation it evaluates the full Jacobian there too, doubling the cost of an iteration.
  // Bisection needs function values only.
  so.line_search_interpolation_type = ceres::BISECTION;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  return so;
}

/// Stops a pole-swap run that cannot win: after a few iterations its cost is still well above the
/// solution it competes with, or its T_air has come back to that solution's (one basin only).
class SwapWatch : public ceres::IterationCallback {
 public:
  SwapWatch(const IdentificationProblem& b, double rival_cost, double rival_T_air)
      : b_(b), cost_(rival_cost), T_air_(rival_T_air) {
    for (std::size_t i = 0; i < b.set.size(); ++i) {
      if (b.set[i].key == "T_air") i_T_ = static_cast<int>(i);
    }
  }
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration >= 10 && s.cost > 1.5 * cost_) return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    if (s.iteration >= 3 && i_T_ >= 0) {
      const double T = b_.set[static_cast<std::size_t>(i_T_)].Value(b_.theta[static_cast<std::size_t>(i_T_)]);
      if (std::abs(T / T_air_ - 1.0) < 5e-3) return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const IdentificationProblem& b_;
  double cost_, T_air_;
  int i_T_ = -1;
};

std::vector<FreeParameter> Select(const std::vector<FreeParameter>& all, const std::set<std::string>& keys) {
  std::vector<FreeParameter> out;
  for (const auto& f : all) {
    if (keys.count(f.key)) out.push_back(f);
  }
  return out;
}

}  // namespace

StageSummary Solve(IdentificationProblem& b, const FitOptions& opt, const std::string& name,
                   ceres::IterationCallback* watch, double initial_radius) {
  ceres::Solver::Options so = SolverOptions(opt);
  so.initial_trust_region_radius = initial_radius;
  ProgressCallback cb(opt.progress, name);
  so.callbacks.push_back(&cb);
  if (watch != nullptr) {
    so.callbacks.push_back(watch);
    so.update_state_every_iteration = true;
  }
  ceres::Solver::Summary sum;
  ceres::Solve(so, b.problem.get(), &sum);
  StageSummary st;
  st.name = name;
  for (const auto& f : b.set) st.keys.push_back(f.key);
  st.iterations = static_cast<int>(sum.iterations.size()) - 1;
  st.initial_cost = sum.initial_cost;
  st.final_cost = sum.final_cost;
  st.seconds = sum.total_time_in_seconds;
  st.termination = ceres::TerminationTypeToString(sum.termination_type) + std::string(": ") + sum.message;
  if (sum.termination_type == ceres::FAILURE) st.final_cost = kNaN;
  return st;
}

std::vector<StagePlan> PlanStages(const std::vector<std::string>& keys, FitStrategy strategy) {
  const std::set<std::string> all(keys.begin(), keys.end());
  if (strategy == FitStrategy::kDirect) return {{"all", all}};
  // Coulomb friction joins the valve and viscous stage: it acts at the mechanical node only, so it
  // is what tells the valve pole from the mechanical pole (without it a swapped pair fits the
  // linear part exactly as well). Presliding stiffness next, then the small Stribeck bump.
  static const std::set<std::string> kLinear = {"T_air", "K_air", "sigma2", "u_bias", "m",
                                                "S_d",   "k",     "T",      "sigma1", "Fc"};
  static const std::set<std::string> kPresliding = {"sigma0"};
  static const std::set<std::string> kStribeck = {"dF"};
  static const std::set<std::string> kStribeckShape = {"vs", "n"};
  std::vector<StagePlan> plan;
  std::set<std::string> cum;
  auto add = [&](const std::string& name, const std::set<std::string>& group) {
    bool grew = false;
    for (const auto& k : all) {
      if (group.count(k) && cum.insert(k).second) grew = true;
    }
    if (grew) plan.push_back({name, cum});
  };
  add("valve+viscous+Coulomb", kLinear);
  add("+presliding", kPresliding);
  add("+Stribeck", kStribeck);
  add("+Stribeck velocity", kStribeckShape);
  std::set<std::string> rest;
  for (const auto& k : all) {
    if (!cum.count(k)) rest.insert(k);
  }
  add("+film", rest);
  for (std::size_t i = 0; i < plan.size(); ++i) {
    plan[i].name = std::to_string(i + 1) + "/" + std::to_string(plan.size()) + " " + plan[i].name;
  }
  return plan;
}

StagedEstimate FitStages(ResidualModel& model, const std::vector<FreeParameter>& full,
                         const PlantParams<double>& start, const FitOptions& options, FitResult& result) {
  PlantParams<double> cur = start;
  // `radius`: initial trust region. The later stages use kLaterStageRadius; a small one (1) was
  // tried against vs running off to its bound and did not help (the remedy is the staging), it
  // only cost iterations.
  auto run_stage = [&](const std::vector<FreeParameter>& set, const std::string& name, PlantParams<double>& p,
                       const PlantParams<double>* rival = nullptr, double rival_cost = 0.0,
                       double radius = 1e4, int max_iterations = 0) {
    IdentificationProblem b = model.Build(p, Recenter(set, p));
    std::unique_ptr<SwapWatch> watch;
    FitOptions stage_options = options;
    if (max_iterations > 0) stage_options.max_iterations = std::min(options.max_iterations, max_iterations);
    if (rival != nullptr) {
      watch = std::make_unique<SwapWatch>(b, rival_cost, rival->valve.T_air);
      stage_options.max_iterations = std::min(options.max_iterations, kMaxSwapIterations);
    }
    StageSummary st = Solve(b, stage_options, name, watch.get(), radius);
    if (std::isfinite(st.final_cost)) p = ApplyFree(p, b.set, b.theta);
    return st;
  };
  // Pole-swap restart: re-runs `set` from the mirrored point; keeps the lower cost.
  PlantParams<double> other = cur;  // the losing point of the last swap
  std::string cur_termination;      // how the solve that produced `cur` ended
  bool swap_on_full = false;        // the last swap compared fits of the whole free set
  auto try_swap = [&](const std::vector<FreeParameter>& set, double primary_cost, const std::string& name) {
    PlantParams<double> m;
    if (!PoleSwapped(cur, set, m)) return false;
    result.pole_swap_tried = true;
    result.primary_cost = primary_cost;
    swap_on_full = set.size() == full.size();
    const std::vector<double> saved = model.SavedStarts();
    model.ResetStarts(m);
    const std::string mirror_failure = model.FirstFailure(m);
    StageSummary st = mirror_failure.empty()
                          ? run_stage(set, name, m, &cur, primary_cost)
                          : StageSummary{name, {}, 0, kNaN, kNaN, 0.0, "mirror point cannot be evaluated"};
    result.stages.push_back(st);
    result.pole_swap_cost = st.final_cost;
    result.pole_swap_taken = std::isfinite(st.final_cost) && st.final_cost < primary_cost;
    if (result.pole_swap_taken) {
      other = cur;
      cur = m;
      cur_termination = st.termination;
      if (st.termination.rfind("NO_CONVERGENCE", 0) == 0 ||
          st.termination.find("User callback") != std::string::npos) {
        // Won while still descending (stopped by kMaxSwapIterations or SwapWatch): finish it.
        result.stages.push_back(run_stage(set, name + " (continued)", cur));
        cur_termination = result.stages.back().termination;
      }
    } else {
      other = m;
      model.RestoreStarts(saved);
    }
    return true;
  };

  const std::vector<StagePlan> plan = model.Stages(result.free, options.strategy);
  // Design starts (multi_start.h): the best one that beats the user's start is raced against it
  // in the first stage below.
  std::optional<PlantParams<double>> design_best;
  if (model.ScreensDesignStarts() && options.design_starts > 0) {
    design_best = ScreenDesignStarts(model, cur, full, options.design_starts, result.start_screen);
  }
  bool early_swap_done = false;
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const std::vector<FreeParameter> set = Select(full, plan[i].keys);
    if (i > 0) model.RefreshStarts(cur);
    if (i == 0 && design_best) {
      // Race: the start and the best design start each get kRaceIterations of this stage; the
      // lower cost continues (below), the other is dropped.
      const std::vector<double> start_states = model.SavedStarts();
      PlantParams<double> a = cur, q = *design_best;
      const StageSummary sa =
          run_stage(set, plan[i].name + " (race: start)", a, nullptr, 0.0, 1e4, kRaceIterations);
      const std::vector<double> a_states = model.SavedStarts();
      model.ResetStarts(q);
      const StageSummary sq =
          model.FirstFailure(q).empty()
              ? run_stage(set, plan[i].name + " (race: design start)", q, nullptr, 0.0, 1e4, kRaceIterations)
              : StageSummary{"design start", {}, 0, kNaN, kNaN, 0.0, "cannot be evaluated"};
      result.stages.push_back(sa);
      result.stages.push_back(sq);
      result.start_screen.raced = true;
      result.start_screen.raced_cost = sq.final_cost;
      if (std::isfinite(sq.final_cost) && !(sq.final_cost >= sa.final_cost)) {
        result.start_screen.taken = true;
        cur = q;
      } else if (std::isfinite(sa.final_cost)) {
        cur = a;
        model.RestoreStarts(a_states);
      } else {
        model.RestoreStarts(start_states);
      }
    }
    StageSummary st = run_stage(set, plan[i].name, cur, nullptr, 0.0, i == 0 ? 1e4 : kLaterStageRadius);
    result.stages.push_back(st);
    cur_termination = st.termination;
    if (!std::isfinite(st.final_cost)) {
      result.ok = false;
      result.params = cur;
      result.message = "stage " + st.name + " failed: " + st.termination;
      result.termination = st.termination;
      return {false, cur, other, swap_on_full};
    }
    // The swap is tried early, in the first stage that frees both poles, while the Jets are
    // short, and again after the last stage: an early contest decided clearly can still be one
    // between two wrong basins (generalization plant t1-14 with the dogleg step: 136,835 against
    // 87,842 after stage 1, the truth's basin at 45,413 reached only from the final mirror), and
    // the friction still at its starting values can tilt an early comparison.
    const bool last = i + 1 == plan.size();
    if (!options.pole_swap_restart) continue;
    if (!early_swap_done && try_swap(set, st.final_cost, "pole swap after " + plan[i].name)) {
      early_swap_done = true;
      continue;
    }
    if (last && early_swap_done) try_swap(set, st.final_cost, "pole swap (final)");
  }
  result.termination = cur_termination;
  return {true, cur, other, swap_on_full};
}

void NotePoleSwapTie(const StagedEstimate& staged, double s2, FitResult& result) {
  if (!result.pole_swap_tried || !staged.swap_on_full || !std::isfinite(result.pole_swap_cost)) return;
  const double c_min = std::min(result.primary_cost, result.pole_swap_cost);
  const double c_max = std::max(result.primary_cost, result.pole_swap_cost);
  const double dchi2 = 2.0 * (c_max - c_min) / std::max(s2, 1e-300);
  const double other_T = staged.rival.valve.T_air;
  const bool distinct = std::abs(other_T / staged.params.valve.T_air - 1.0) > 0.01;
  if (distinct && dchi2 < 4.0) {
    result.pole_swap_ambiguous = true;
    result.warnings.push_back("valve and mechanical poles: the swapped solution (T_air = " +
                              FormatDouble(other_T) + " s) fits within delta-chi2 = " + FormatDouble(dchi2) +
                              " < 4 of the chosen one; these logs cannot tell them apart");
  }
}

}  // namespace pneutune
