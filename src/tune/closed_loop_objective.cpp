// SPDX-License-Identifier: MIT
#include "pneutune/tune/closed_loop_objective.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/sim/closed_loop.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/stop_signal.h"

namespace pneutune::tune {
namespace {
constexpr double kRefStep = 1e-3;  // [m] normalization step and envelope-depth scale
}

void ObjectiveOptions::Validate() const {
  if (!(failure_cost > 0.0) || !std::isfinite(failure_cost)) {
    throw InputError("objective: failure cost: expected a finite number > 0, got " +
                     FormatDouble(failure_cost));
  }
  if (!std::isfinite(max_saturation_s) || !std::isfinite(max_chattering_V_per_s)) {
    throw InputError("objective: constraint limits must be finite");
  }
  if (!(early_stop_margin > 0.0) || !std::isfinite(early_stop_margin)) {
    throw InputError("objective: early-stop margin: expected a finite number > 0, got " +
                     FormatDouble(early_stop_margin));
  }
}

std::vector<std::string> ConstraintNames(const ObjectiveOptions& options) {
  std::vector<std::string> names = {"envelope", "saturation", "chattering"};
  for (const std::string& r : options.requirements.Names()) names.push_back(r);
  return names;
}

ScenarioRunner ClosedLoopRunner(const ScenarioSet& set, const PlantParams<double>& model,
                                const Experiment& base) {
  return [&set, model, base](const ControllerSpec& spec, const Scenario& s, const EarlyStop& stop) {
    Experiment exp = base;
    exp.step = s.step;
    exp.seed = s.noise_seed;
    return RunClosedLoop(set.plants[s.plant], model, spec, exp, nullptr, {}, stop).metrics;
  };
}

ClosedLoopObjective::ClosedLoopObjective(const DecisionSpace& space, const ControllerSpec& base,
                                         const ScenarioSet& set, ScenarioRunner runner,
                                         const ObjectiveOptions& options, double run_duration_s,
                                         ThreadPool* pool)
    : space_(space),
      base_(base),
      set_(set),
      runner_(std::move(runner)),
      options_(options),
      duration_(run_duration_s),
      pool_(pool) {
  options_.Validate();
}

ControllerSpec ClosedLoopObjective::SpecAt(const std::vector<double>& u) const {
  return WithGains(base_, space_.Decode(u));
}

namespace {
double ScaleOf(const ObjectiveOptions& o, const Scenario& s) {
  return o.normalize_by_step ? kRefStep / std::abs(s.step) : 1.0;
}
// T = I·(1 + margin), or +inf when nothing may stop.
double StopThreshold(const ObjectiveOptions& o, double incumbent) {
  if (!o.early_stop || !std::isfinite(incumbent) || !(incumbent >= 0.0)) {
    return std::numeric_limits<double>::infinity();
  }
  return incumbent * (1.0 + o.early_stop_margin);
}
}  // namespace

std::vector<EarlyStop> ClosedLoopObjective::StopsFor(const ControllerSpec& spec, double incumbent) const {
  std::vector<EarlyStop> stops(set_.scenarios.size());
  const double t = StopThreshold(options_, incumbent);
  if (!std::isfinite(t)) return stops;
  const bool envelope =
      options_.early_stop_envelope && options_.envelope_constraint && spec.kind() == ControllerKind::kPpcSmc;
  for (std::size_t i = 0; i < stops.size(); ++i) {
    // c_s = ITAE_s·scale_s > T ⇔ ITAE_s > T/scale_s: the limit in the run's own unit.
    stops[i].itae_limit_m_s2 = t / ScaleOf(options_, set_.scenarios[i]);
    stops[i].on_envelope_violation = envelope;
  }
  return stops;
}

ClosedLoopObjective::Detail ClosedLoopObjective::EvaluateSpec(const ControllerSpec& spec, bool stoppable,
                                                              double incumbent) const {
  Detail d;
  d.spec = spec;
  const std::size_t n = set_.scenarios.size();
  d.metrics.resize(n);
  const std::vector<EarlyStop> stops = StopsFor(spec, incumbent);
  std::atomic<bool> stopped{false};
  auto run = [&](std::size_t i) {
    if (stoppable && StopRequested()) {
      stopped.store(true, std::memory_order_relaxed);
      return;
    }
    d.metrics[i] = runner_(d.spec, set_.scenarios[i], stops[i]);
  };
  if (dispatch_) {
    d.metrics = dispatch_(d.spec, stops);
    if (d.metrics.size() != n) {
      throw InputError("objective: scenario dispatch returned " + std::to_string(d.metrics.size()) +
                       " results, expected " + std::to_string(n));
    }
  } else if (pool_) {
    pool_->ParallelFor(n, run);
  } else {
    for (std::size_t i = 0; i < n; ++i) run(i);
  }
  if (stopped.load(std::memory_order_relaxed)) throw EvaluationStopped();

  const bool ppc = spec.kind() == ControllerKind::kPpcSmc;
  const double fail = 10.0 * options_.failure_cost;
  double cost = 0.0, env_count = 0.0, env_depth = 0.0, sat = 0.0, chat = 0.0;
  double chat_sum = 0.0, sat_sum = 0.0,
         env_count_bad = 0.0;  // tie keys: how aggressive the gains are, on average
  d.costs.resize(n);
  for (std::size_t i = 0; i < n; ++i) {  // fixed order: bit-identical for any thread count
    const Metrics& m = d.metrics[i];
    const double scale = ScaleOf(options_, set_.scenarios[i]);
    const bool bad = m.diverged || !std::isfinite(m.itae_m_s2) || !std::isfinite(m.time_in_saturation_s) ||
                     !std::isfinite(m.chattering_V) || !std::isfinite(m.envelope_min_margin_m);
    double c = bad ? fail : m.itae_m_s2 * scale;
    if (!(c <= fail)) c = fail;  // also catches a huge but finite ITAE
    d.costs[i] = c;
    cost = options_.aggregate == Aggregate::kSum ? cost + c : std::max(cost, c);
    if (bad) {
      env_count += 1.0;
      env_count_bad += 1.0;
      continue;
    }
    if (ppc && (m.envelope_violated || m.diverged)) {
      env_count += 1.0;
      env_depth += std::max(0.0, -m.envelope_min_margin_m) / kRefStep;
    }
    sat = std::max(sat, m.time_in_saturation_s);
    chat = std::max(chat, m.chattering_V / duration_);
    sat_sum += m.time_in_saturation_s;
    chat_sum += m.chattering_V / duration_;
  }
  // A failed scenario counts as the worst: the limit itself (or 1e6 when unlimited).
  const double chat_fail = options_.max_chattering_V_per_s > 0 ? options_.max_chattering_V_per_s : 1e6;
  const double sat_fail = duration_;
  d.eval.tie_keys = {(chat_sum + chat_fail * env_count_bad) / static_cast<double>(n),
                     (sat_sum + sat_fail * env_count_bad) / static_cast<double>(n)};
  // Early stop: a stopped run's cost is a lower bound; the evaluation scores at least T, so that
  // it ranks behind the incumbent even when only the envelope stopped it (see the header).
  std::size_t run_samples = 0, planned_samples = 0;
  for (const Metrics& m : d.metrics) {
    d.eval.stopped = d.eval.stopped || m.stopped_early;
    // Only what the early stop saved: a diverged run's short simulation is not its doing.
    run_samples += m.stopped_early ? m.samples_simulated : m.samples_planned;
    planned_samples += m.samples_planned;
  }
  if (d.eval.stopped) cost = std::max(cost, StopThreshold(options_, incumbent));
  d.eval.work =
      planned_samples > 0 ? static_cast<double>(run_samples) / static_cast<double>(planned_samples) : 1.0;
  d.eval.cost = cost;
  d.eval.constraints.assign(num_constraints(), -1.0);
  if (options_.envelope_constraint && (ppc || env_count > 0)) {
    // Diverged runs count for every controller; the envelope itself only exists for ppc-smc.
    d.eval.constraints[0] = env_count > 0 ? env_count / static_cast<double>(n) + env_depth : -1.0;
  }
  if (options_.max_saturation_s > 0) d.eval.constraints[1] = sat / options_.max_saturation_s - 1.0;
  if (options_.max_chattering_V_per_s > 0)
    d.eval.constraints[2] = chat / options_.max_chattering_V_per_s - 1.0;
  // Requirements: the worst scenario of each; a diverged run misses every one (g = the cap).
  if (options_.requirements.any()) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::vector<RequirementCheck> checks =
          CheckRequirements(options_.requirements, d.metrics[i], set_.scenarios[i].step);
      for (std::size_t j = 0; j < checks.size(); ++j) {
        double g = checks[j].g();
        if (!(g <= kRequirementCap)) g = kRequirementCap;
        double& slot = d.eval.constraints[3 + j];
        slot = i == 0 ? g : std::max(slot, g);
      }
    }
  }
  for (double& g : d.eval.constraints) g = std::min(g, 1e6);  // finite, bounded
  return d;
}

}  // namespace pneutune::tune
