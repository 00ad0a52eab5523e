// SPDX-License-Identifier: MIT
#include "pneutune/tune/tuner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <limits>
#include <sstream>

#include "pneutune/io/error.h"
#include "pneutune/io/experiment_json.h"
#include "pneutune/io/fit_uncertainty.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/tune/checkpoint.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/significant_digits.h"
#include "pneutune/tune/thread_pool.h"

namespace pneutune::tune {
namespace {

const char* AggregateName(Aggregate a) { return a == Aggregate::kSum ? "sum" : "max"; }

const char* ConstraintModeName(ConstraintMode m) {
  switch (m) {
    case ConstraintMode::kAuto:
      return "auto";
    case ConstraintMode::kPenalty:
      return "penalty";
    case ConstraintMode::kNlopt:
      return "nlopt";
  }
  return "?";
}

nlohmann::json GainsJson(const ControllerSpec& spec) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : NumericGains(spec)) j[k] = v;
  return j;
}

nlohmann::json ObjectiveJson(const ObjectiveOptions& o) {
  nlohmann::json j = {{"metric", "itae"},
                      {"unit", o.normalize_by_step ? "m*s^2 per 1 mm of step" : "m*s^2"},
                      {"aggregate", AggregateName(o.aggregate)},
                      {"normalize_by_step", o.normalize_by_step},
                      {"max_saturation_s", o.max_saturation_s},
                      {"max_chattering_V_per_s", o.max_chattering_V_per_s},
                      {"envelope_constraint", o.envelope_constraint},
                      {"failure_cost_m_s2", o.failure_cost},
                      {"early_stop", o.early_stop}};
  // Part of the problem (the checkpoint compares it): a stopped evaluation's value differs.
  if (o.early_stop) {
    j["early_stop_margin"] = o.early_stop_margin;
    j["early_stop_envelope"] = o.early_stop_envelope;
  }
  if (o.requirements.any()) j["requirements"] = o.requirements.ToText();
  return j;
}

// Each requirement at the best point: its limit, the worst scenario's value, and whether every
// scenario held it.
nlohmann::json RequirementsJson(const Requirements& req, const ScenarioSet& set,
                                const ClosedLoopObjective::Detail& best,
                                const std::vector<std::pair<std::string, std::optional<double>>>& tightest) {
  std::vector<double> steps;
  for (const Scenario& s : set.scenarios) steps.push_back(s.step);
  nlohmann::json j = nlohmann::json::object();
  j["text"] = req.ToText();
  bool all = true;
  for (const RequirementVerdict& v : JudgeRequirements(req, best.metrics, steps)) {
    j[v.name] = {{"limit", v.limit},
                 {"worst", std::isfinite(v.worst) ? nlohmann::json(v.worst) : nlohmann::json(nullptr)},
                 {"runs", v.runs},
                 {"held_runs", v.held_runs},
                 {"held", v.held()}};
    for (const auto& [name, value] : tightest) {
      if (name == v.name)
        j[v.name]["tightest_held_by_any_evaluation"] = value ? nlohmann::json(*value) : nlohmann::json();
    }
    all = all && v.held();
  }
  j["held"] = all;
  return j;
}

nlohmann::json OptimizerJson(const OptimizeOptions& o) {
  return {{"global", o.global_algorithm},
          {"local", o.local_algorithm},
          {"mlsl_local", o.mlsl_local_algorithm},
          {"global_evals", o.global_evals},
          {"local_evals", o.local_evals},
          {"max_time_s", o.max_time_s},
          {"population", o.population},
          {"constraints", ConstraintModeName(o.constraints)},
          {"local_initial_step", o.local_initial_step},
          {"local_xtol_rel", o.local_xtol_rel},
          {"cost_digits", o.cost_digits},
          {"constraint_resolution", o.constraint_resolution},
          {"tie_tolerance_rel", o.tie_tolerance_rel},
          {"seed", o.seed},
          {"library", NloptVersion()}};
}

// All parameter bits of a plant, for comparing two plants exactly.
std::string PlantText(const PlantParams<double>& p) {
  std::string out;
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    const double v = PlantParamRef(p, i);
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  return out;
}

// Everything that decides the run's evaluations, for the checkpoint: a checkpoint written for
// another problem is refused naming the first field that differs. The wall-time budget is left
// out (it changes where a run stops, not what it evaluates).
nlohmann::json ProblemJson(const std::string& controller, const ControllerSpec& base,
                           const DecisionSpace& space, const ScenarioSet& set, const Experiment& experiment,
                           const TuneOptions& o, const PlantParams<double>& plant,
                           const PlantParams<double>& model) {
  nlohmann::json j;
  j["controller"] = controller;
  j["start_gains"] = GainsJson(base);
  j["space"] = space.Describe();
  j["scenarios"] = set.ToJson();
  j["experiment"] = ExperimentToJson(experiment);
  j["objective"] = ObjectiveJson(o.objective);
  nlohmann::json opt = OptimizerJson(o.optimizer);
  opt.erase("max_time_s");
  opt["evaluate_start"] = o.optimizer.evaluate_start;
  j["optimizer"] = opt;
  nlohmann::json p = nlohmann::json::object(), m = nlohmann::json::object();
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    const std::string key(kPlantParamNames[i].key);
    p[key] = PlantParamRef(plant, i);
    m[key] = PlantParamRef(model, i);
  }
  j["plant"] = p;
  j["model"] = m;
  nlohmann::json sp = nlohmann::json::array();
  for (const auto& sc : set.plants) {
    nlohmann::json one = nlohmann::json::object();
    for (std::size_t i = 0; i < kNumPlantParams; ++i)
      one[std::string(kPlantParamNames[i].key)] = PlantParamRef(sc, i);
    sp.push_back(std::move(one));
  }
  j["scenario_plants"] = sp;
  return j;
}

// How flat the optimum is and how the tie was broken: per variable, the range of values among
// the feasible evaluated points within flat_tolerance_rel of the lowest cost.
nlohmann::json FlatnessJson(const TuneResult& r, const OptimizeOptions& o) {
  const OptimizeResult& opt = r.optimization;
  nlohmann::json f;
  f["tolerance_rel"] = o.flat_tolerance_rel;
  f["definition"] =
      "feasible evaluated points whose cost is within tolerance_rel of the lowest cost; per variable "
      "min, max and spread_rel = (max - min) / |chosen value|";
  f["points"] = opt.near_optimal.size();
  const std::vector<double> chosen = r.space.Values(opt.x);
  nlohmann::json vars = nlohmann::json::object();
  if (!opt.near_optimal.empty()) {
    std::vector<double> lo(chosen), hi(chosen);
    for (const auto& x : opt.near_optimal) {
      const std::vector<double> v = r.space.Values(x);
      for (std::size_t i = 0; i < v.size(); ++i) {
        lo[i] = std::min(lo[i], v[i]);
        hi[i] = std::max(hi[i], v[i]);
      }
    }
    for (std::size_t i = 0; i < chosen.size(); ++i) {
      vars[r.space.vars()[i].name] = {
          {"min", lo[i]},
          {"max", hi[i]},
          {"spread_rel", chosen[i] != 0.0 ? (hi[i] - lo[i]) / std::abs(chosen[i]) : 0.0}};
    }
  }
  f["variables"] = vars;
  nlohmann::json tie;
  tie["tolerance_rel"] = o.tie_tolerance_rel;
  tie["rule"] =
      "among feasible points within tolerance_rel of the lowest cost, the lowest mean chattering "
      "index [V/s], then the lowest mean time in saturation [s], then the lowest cost";
  tie["broken"] = opt.tie_broken;
  tie["lowest_cost"] = opt.lowest.cost;
  tie["chosen_cost"] = opt.best.cost;
  if (opt.lowest.tie_keys.size() >= 2 && opt.best.tie_keys.size() >= 2) {
    tie["lowest_cost_chattering_V_per_s"] = opt.lowest.tie_keys[0];
    tie["chosen_chattering_V_per_s"] = opt.best.tie_keys[0];
    tie["lowest_cost_saturation_s"] = opt.lowest.tie_keys[1];
    tie["chosen_saturation_s"] = opt.best.tie_keys[1];
  }
  if (opt.tie_broken && opt.lowest_x.size() == r.space.size()) {
    nlohmann::json g = nlohmann::json::object();
    const std::vector<double> v = r.space.Values(opt.lowest_x);
    for (std::size_t i = 0; i < v.size(); ++i) g[r.space.vars()[i].name] = v[i];
    tie["lowest_cost_values"] = g;
  }
  f["tie_break"] = tie;
  return f;
}

}  // namespace

PlantParams<double> ResolvedPlant(const PlantParams<double>& plant,
                                  const std::vector<std::pair<std::string, double>>& se, double se_fraction,
                                  int digits) {
  PlantParams<double> out = plant;
  std::vector<double> quantum(kNumPlantParams, 0.0);
  for (const auto& [key, s] : se) {
    const std::size_t i = PlantParamIndex(key == "dF" ? "Fs" : key);
    if (i < kNumPlantParams && std::isfinite(s) && s > 0.0 && se_fraction > 0.0) {
      // A power of ten, so that two fits whose standard errors differ in the 10th digit share
      // the grid (between 0.1 and 1 times se_fraction·se).
      char buf[16];
      std::snprintf(buf, sizeof buf, "1e%d", static_cast<int>(std::floor(std::log10(se_fraction * s))));
      quantum[i] = std::strtod(buf, nullptr);
    }
  }
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    double& v = PlantParamRef(out, i);
    const double q = quantum[i] > 0.0 ? std::round(v / quantum[i]) * quantum[i] : 0.0;
    // A value within half a quantum of 0 keeps its sign (and stays > 0 where it must).
    v = quantum[i] > 0.0 && (q > 0.0) == (v > 0.0) && q != 0.0 ? q : RoundToSignificantDigits(v, digits);
  }
  if (plant.friction.Fs >= plant.friction.Fc && out.friction.Fs < out.friction.Fc)
    out.friction.Fs = out.friction.Fc;
  return out;
}

OptimizeOptions TunerOptimizerDefaults() {
  OptimizeOptions o;
  o.cost_digits = 6;
  o.constraint_resolution = 1e-6;
  o.tie_tolerance_rel = 0.01;
  o.flat_tolerance_rel = 0.01;
  return o;
}

Budget BudgetPreset(const std::string& name) {
  if (name == "fast") return {900, 300};
  if (name == "default") return {1800, 600};
  if (name == "thorough") return {6000, 2000};
  throw InputError("budget '" + name + "': expected fast, default or thorough");
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

TuneResult Tune(const PlantParams<double>& plant, const PlantParams<double>& model,
                const TuneOptions& options, const nlohmann::json& fit, const std::string& fit_source) {
  const std::string controller(options.base.name());
  if (const GainsProblem gp = CheckGains(options.base); !gp.ok()) {
    throw InputError("start gains: " + gp.key + ": expected " + gp.expected + ", got " +
                     (gp.got_text.empty() ? FormatDouble(gp.got) : gp.got_text));
  }
  if (const ExperimentProblem ep = CheckExperiment(options.experiment); !ep.ok()) {
    throw InputError("experiment: " + ep.key + ": expected " + ep.expected + ", got " + FormatDouble(ep.got));
  }
  options.objective.Validate();

  // The plant to the resolution the fit determines (see ResolvedPlant); the model copy alike when
  // it is the same plant, else to significant digits.
  // Without standard errors (a hand-written plant) the resolution rounds to significant digits only.
  const auto se = ReadFitUncertainty(fit, fit_source, false).Determined();
  const PlantParams<double> resolved_plant =
      ResolvedPlant(plant, se, options.plant_se_fraction, options.plant_digits);
  const bool model_is_plant = PlantText(model) == PlantText(plant);
  const PlantParams<double> resolved_model = ResolvedPlant(model, model_is_plant ? se : decltype(se){},
                                                           options.plant_se_fraction, options.plant_digits);

  TuneResult r;
  r.scenarios = MakeScenarios(resolved_plant, options.scenarios, fit, fit_source);
  for (auto& p : r.scenarios.plants)
    p = ResolvedPlant(p, se, options.plant_se_fraction, options.plant_digits);
  DecisionOptions dopt = options.decision;
  dopt.step_pos_max = r.scenarios.StepPosMax();
  dopt.step_neg_max = r.scenarios.StepNegMax();
  // Requirements: the band is the settling band of every run, and PPC-SMC's funnel is set from them.
  const Requirements& req = options.objective.requirements;
  Experiment experiment = options.experiment;
  if (req.band_m) experiment.metrics.settling_band_m = *req.band_m;
  if (req.settle_s && !(*req.settle_s < experiment.duration - experiment.step_time)) {
    throw InputError("requirements: settle " + FormatDouble(*req.settle_s) +
                     " s: expected less than the run after the step (" +
                     FormatDouble(experiment.duration - experiment.step_time) + " s)");
  }
  if (req.band_m) {
    dopt.funnel_band_m = *req.band_m;
    dopt.funnel_settle_s = req.settle_s.value_or(0.0);
  }
  r.space = DecisionSpace::Make(controller, NumericGains(options.base), dopt);
  r.start = options.base;

  const std::size_t n_scen = r.scenarios.scenarios.size();
  const MpiWorld world = options.use_mpi ? CurrentMpiWorld() : MpiWorld{};
  r.mpi_ranks = world.size;
  // Threads inside this rank: no more than the scenarios it runs.
  const std::size_t local_scen = MpiScenarioDispatch::ScenariosOf(n_scen, world.rank, world.size).size();
  r.threads = options.threads == 0 ? HardwareThreads() : options.threads;
  r.threads = std::max<std::size_t>(1, std::min(r.threads, local_scen));
  ThreadPool pool(r.threads);
  const ScenarioRunner runner = ClosedLoopRunner(r.scenarios, resolved_model, experiment);
  ClosedLoopObjective objective(r.space, options.base, r.scenarios, runner, options.objective,
                                options.experiment.duration, &pool);
  MpiScenarioDispatch dispatch(world, options.base, r.scenarios, runner, &pool);
  if (world.parallel()) {
    objective.SetDispatch([&dispatch](const ControllerSpec& spec, const std::vector<EarlyStop>& stops) {
      return dispatch.Run(spec, stops);
    });
  }
  if (!world.root()) {  // a worker: run rank 0's candidates until it is done
    dispatch.Serve();
    r.mpi_worker = true;
    r.mpi_stats = dispatch.stats();
    return r;
  }

  Problem problem;
  problem.lower.assign(r.space.size(), 0.0);
  problem.upper.assign(r.space.size(), 1.0);
  problem.x0 = r.space.Encode(NumericGains(options.base));
  problem.num_constraints = objective.num_constraints();
  problem.objective = [&objective](const std::vector<double>& u) { return objective(u); };
  if (options.objective.early_stop) {
    problem.bounded_objective = [&objective](const std::vector<double>& u, double incumbent) {
      return objective.Bounded(u, incumbent);
    };
  }

  OptimizeOptions opt = options.optimizer;
  opt.penalty_weight = objective.penalty_weight();
  const nlohmann::json problem_json = ProblemJson(controller, options.base, r.space, r.scenarios, experiment,
                                                  options, resolved_plant, resolved_model);
  r.fingerprint = Fingerprint(problem_json.dump());
  r.experiment = experiment;
  if (!options.checkpoint_path.empty()) {
    if (options.resume && std::filesystem::exists(options.checkpoint_path)) {
      Checkpoint c = ReadCheckpoint(options.checkpoint_path);
      const std::string diff = FirstDifference(c.problem, problem_json, "the checkpoint", "this run");
      if (!diff.empty()) {
        throw InputError(options.checkpoint_path + ": written for another run: problem." + diff +
                         ". Delete it, give another --checkpoint, or --no-resume to overwrite it");
      }
      if (c.state.best_x.size() != r.space.size()) {
        throw InputError(options.checkpoint_path + ": best_x: expected " + std::to_string(r.space.size()) +
                         " values, got " + std::to_string(c.state.best_x.size()));
      }
      r.resumed_from = c.state.stage;
      r.resumed_at = c.state.evaluations;
      if (options.notify) {
        options.notify("resuming " + options.checkpoint_path + ": stopped in the " + c.state.stage +
                       " stage after " + std::to_string(c.state.evaluations) + " evaluations (best cost " +
                       FormatDouble(c.state.best_cost) + "); replaying them, then continuing that stage");
      }
      opt.resume = std::move(c.state);
    }
    const std::string path = options.checkpoint_path;
    const std::string fp = r.fingerprint;
    const DecisionSpace& space = r.space;
    const ControllerSpec base = options.base;
    const std::uint64_t seed = opt.seed;
    opt.checkpoint = [path, fp, problem_json, &space, base, seed, controller](const CheckpointState& s) {
      Checkpoint c;
      c.fingerprint = fp;
      c.problem = problem_json;
      c.state = s;
      c.info = {{"controller", controller},
                {"seed", seed},
                {"best_gains", GainsJson(WithGains(base, space.Decode(s.best_x)))},
                {"written", UtcNow()}};
      WriteCheckpoint(path, c);
    };
    opt.checkpoint_every = options.checkpoint_every;
  }

  r.start_detail = objective.EvaluateSpec(options.base);
  if (controller == "ppc-smc" && dopt.funnel_band_m > 0.0) {
    // The search starts from the start gains with the funnel the requirements set (the start's own
    // funnel is not in the space): that is the start it is never worse than, so report it too.
    r.start_in_space_detail = objective.Evaluate(problem.x0);
  }
  r.optimization = Optimize(problem, opt);
  r.best_detail = objective.Evaluate(r.optimization.x);
  {
    const std::vector<std::string> names = ConstraintNames(options.objective);
    for (std::size_t i = 0; i < names.size() && i < r.optimization.min_constraints.size(); ++i) {
      if (i < 3) continue;  // envelope, saturation, chattering; the requirements follow
      r.tightest_reached.emplace_back(names[i], TightestReached(options.objective.requirements, names[i],
                                                                r.optimization.min_constraints[i]));
    }
  }
  r.best = r.best_detail.spec;
  dispatch.Finish();
  r.mpi_stats = dispatch.stats();
  return r;
}

nlohmann::json ScenarioMetricsJson(const ScenarioSet& set, const ClosedLoopObjective::Detail& d) {
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < set.scenarios.size(); ++i) {
    const Scenario& s = set.scenarios[i];
    const Metrics& m = d.metrics[i];
    rows.push_back({{"label", s.label},
                    {"step_m", s.step},
                    {"noise_seed", s.noise_seed},
                    {"plant", set.plant_labels[s.plant]},
                    {"cost", d.costs[i]},
                    {"itae_m_s2", m.itae_m_s2},
                    {"settling_time_s", m.settling_time_s},
                    {"settled", m.settled},
                    {"steady_state_error_m", m.steady_state_error_m},
                    {"mae_m", m.mae_m},
                    {"overshoot_m", m.overshoot_m},
                    {"max_abs_u_V", m.max_abs_u_V},
                    {"time_in_saturation_s", m.time_in_saturation_s},
                    {"chattering_V", m.chattering_V},
                    {"envelope_violated", m.envelope_violated},
                    {"envelope_min_margin_m", m.envelope_min_margin_m},
                    {"diverged", m.diverged}});
  }
  return rows;
}

nlohmann::json TuningSection(const TuneResult& r, const TuneOptions& options, const Provenance& p) {
  nlohmann::json t;
  t["objective"] = ObjectiveJson(options.objective);
  nlohmann::json sc = r.scenarios.ToJson();
  sc["variation"] = options.scenarios.variation.kind == VariationKind::kNone  ? "none"
                    : options.scenarios.variation.kind == VariationKind::kBox ? "box"
                                                                              : "fit";
  if (options.scenarios.variation.kind == VariationKind::kBox) sc["box"] = options.scenarios.variation.box;
  if (options.scenarios.variation.kind == VariationKind::kFit)
    sc["fit_scale"] = options.scenarios.variation.fit_scale;
  if (options.scenarios.variation.kind != VariationKind::kNone) {
    sc["varied"] = options.scenarios.variation.params;
    sc["plant_seed"] = options.scenarios.variation.seed;
  }
  t["scenarios"] = sc;
  t["experiment"] = ExperimentToJson(r.experiment);
  t["experiment_origin"] = {{"dt_s", options.experiment_origin.dt},
                            {"lvdt_noise_rms_m", options.experiment_origin.noise}};
  t["optimizer"] = OptimizerJson(options.optimizer);
  t["seed"] = options.optimizer.seed;
  t["evaluations"] = r.optimization.evaluations;
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : r.optimization.stages) {
    stages.push_back({{"stage", s.name},
                      {"algorithm", s.algorithm},
                      {"evaluations", s.evaluations},
                      {"status", s.status},
                      {"nlopt_constraints", s.nlopt_constraints},
                      {"best_cost", s.best_cost}});
  }
  t["stages"] = stages;
  t["early_stops"] = {
      {"evaluations", r.optimization.early_stops},
      {"share", r.optimization.evaluations > 0 ? static_cast<double>(r.optimization.early_stops) /
                                                     static_cast<double>(r.optimization.evaluations)
                                               : 0.0},
      {"samples_saved_fraction", r.optimization.work_saved_fraction}};
  t["interrupted"] = r.optimization.interrupted;
  t["resumed"] = r.optimization.resumed;
  if (r.optimization.resumed) {
    t["resumed_from"] = {{"stage", r.resumed_from},
                         {"evaluations", r.resumed_at},
                         {"replayed", r.optimization.replayed},
                         {"checkpoint", options.checkpoint_path}};
  }
  t["best_cost"] = r.best_detail.eval.cost;
  t["feasible"] = r.optimization.feasible;
  t["start_cost"] = r.start_detail.eval.cost;
  if (r.start_in_space_detail) {
    t["start_cost_with_required_funnel"] = r.start_in_space_detail->eval.cost;
    const auto& g = r.start_in_space_detail->eval.constraints;
    t["start_feasible_with_required_funnel"] =
        std::all_of(g.begin(), g.end(), [](double v) { return v <= 0.0; });
  }
  t["start_gains"] = GainsJson(r.start);
  nlohmann::json cons = nlohmann::json::object();
  const auto names = ConstraintNames(options.objective);
  for (std::size_t i = 0; i < names.size(); ++i) cons[names[i]] = r.best_detail.eval.constraints[i];
  t["constraints"] = cons;
  if (options.objective.requirements.any()) {
    t["requirements"] =
        RequirementsJson(options.objective.requirements, r.scenarios, r.best_detail, r.tightest_reached);
  }
  nlohmann::json vars = nlohmann::json::array();
  const std::vector<double> values = r.space.Values(r.optimization.x);
  for (std::size_t i = 0; i < r.space.size(); ++i) {
    const VarSpec& v = r.space.vars()[i];
    vars.push_back({{"name", v.name},
                    {"lower", v.lower},
                    {"upper", v.upper},
                    {"scale", v.scale == VarScale::kLog ? "log" : "linear"},
                    {"unit", v.unit},
                    {"value", values[i]},
                    {"at_bound", r.optimization.x[i] <= 1e-6 || r.optimization.x[i] >= 1 - 1e-6}});
  }
  t["variables"] = vars;
  t["flatness"] = FlatnessJson(r, options.optimizer);
  t["per_scenario"] = ScenarioMetricsJson(r.scenarios, r.best_detail);
  t["fingerprint"] = r.fingerprint;
  t["plant_file"] = p.plant_path;
  t["plant_sha256"] = p.plant_sha256;
  t["model_file"] = p.model_path;
  t["model_sha256"] = p.model_sha256;
  if (!p.init_path.empty()) t["init_gains_file"] = p.init_path;
  t["tool_version"] = p.tool_version;
  t["date"] = p.date;
  t["plant_resolution"] = {
      {"fraction_of_standard_error", options.plant_se_fraction},
      {"significant_digits_otherwise", options.plant_digits},
      {"note", "the plant, its model copy and every scenario plant were rounded to this before tuning"}};
  t["run"] = {{"threads", r.threads}, {"mpi_ranks", r.mpi_ranks}, {"elapsed_s", r.optimization.elapsed_s}};
  return t;
}

}  // namespace pneutune::tune
