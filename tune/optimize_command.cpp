// SPDX-License-Identifier: MIT
// `pneutune-tune optimize`: tune a controller's gains on a plant model against ITAE over a set of
// scenarios (steps of several sizes and both signs, LVDT noise seeds, optional plant variations),
// with a global NLopt stage and a local polish. Writes a gains file with a "tuning" section.

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "experiment_flags.h"
#include "option_flags.h"
#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/experiment_json.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/output_path.h"
#include "pneutune/io/params_json.h"
#include "pneutune/io/sha256.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/mpi_session.h"
#include "pneutune/tune/requirements.h"
#include "pneutune/tune/stop_signal.h"
#include "pneutune/tune/tuner.h"
#include "pneutune/version.h"

namespace pneutune::app {
namespace {

struct OptimizeArgs {
  std::string plant, model, controller = "ppc-smc", out, init, experiment;
  std::string steps = "±1mm,±3mm";
  std::size_t noise_seeds = 1;
  std::uint64_t noise_seed = 1;
  std::string robust = "none", vary;
  std::optional<std::size_t> robust_samples;
  std::uint64_t plant_seed = 7;
  std::vector<std::string> free, fix, bounds;
  double envelope_margin = 1.1;
  std::string aggregate = "sum";
  bool no_normalize = false;
  double max_saturation = 0.1, max_chattering = 1000.0;
  bool no_envelope_constraint = false;
  std::string early_stop = "off";
  double early_stop_margin = 0.5;
  std::string require;
  std::string budget = "default";
  std::optional<std::size_t> global_evals, local_evals, population;
  double max_time = 0.0;
  std::string global = "GN_MLSL_LDS", local = "LN_BOBYQA", mlsl_local = "LN_BOBYQA", constraints = "auto";
  std::uint64_t seed = 1;
  double tie_tolerance = 0.01;
  int cost_digits = 6;
  std::size_t threads = 0;
  std::string checkpoint;
  std::size_t checkpoint_every = 50;
  bool no_resume = false;
  bool quiet = false;
  double progress_interval = 2.0;
  bool list_vars = false;
  std::optional<double> noise, duration, dt, step_time, steady_window;
};

std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= s.size()) {
    const auto pos = s.find(',', start);
    const std::string item = s.substr(start, pos == std::string::npos ? std::string::npos : pos - start);
    if (!item.empty()) out.push_back(item);
    if (pos == std::string::npos) break;
    start = pos + 1;
  }
  return out;
}

/// The built-in start gains: the library defaults (PPC-SMC: Table 2 with the working SI reading
/// b0 = 20, since the printed b0 = 0.6 keeps u clipped by noise alone in SI units).
ControllerSpec BuiltinStart(const std::string& controller) { return tune::DefaultSpec(controller); }

// The library options that optimize's flags set, for errors (option_flags.h).
constexpr OptionFlag kOptimizeFlags[] = {
    {"controller", "--controller"},
    {"budget", "--budget"},
    {"decision.bounds", "--bound"},
    {"decision.free", "--free"},
    {"decision.fixed", "--fix"},
    {"scenarios.steps", "--steps"},
    {"scenarios.variation.samples", "--robust-samples"},
    {"scenarios.variation.params", "--vary"},
    {"scenarios.variation", "--robust"},
    {"requirements", "--require"},
    {"command line (experiment flags): steady_window_s", "--steady-window"},
};

Experiment BuildExperiment(const OptimizeArgs& a) {
  Experiment x;
  if (!a.experiment.empty()) x = ReadExperimentFile(a.experiment);
  nlohmann::json j = nlohmann::json::object();
  if (a.noise) j["lvdt_noise_rms_m"] = *a.noise;
  if (a.duration) j["duration_s"] = *a.duration;
  if (a.dt) j["dt_s"] = *a.dt;
  if (a.step_time) j["step_time_s"] = *a.step_time;
  if (a.steady_window) j["steady_window_s"] = *a.steady_window;
  x = ExperimentFromJson(j, "command line (experiment flags)", "", x);
  if (x.shape != ReferenceShape::kStep && x.shape != ReferenceShape::kSmoothStep) {
    throw InputError(
        "--experiment: reference: the tuner's scenarios are steps; expected step or smooth-step");
  }
  return x;
}

tune::TuneOptions BuildOptions(const OptimizeArgs& a, const ControllerSpec& start) {
  tune::TuneOptions o;
  o.base = start;
  o.decision.free = a.free;
  o.decision.fixed = a.fix;
  for (const auto& b : a.bounds) o.decision.bounds.push_back(tune::ParseBound(b));
  if (!(a.envelope_margin >= 1.0) || !std::isfinite(a.envelope_margin)) {
    throw InputError("--envelope-margin: expected a number >= 1, got " + FormatDouble(a.envelope_margin));
  }
  o.decision.envelope_margin = a.envelope_margin;

  o.scenarios.steps = tune::ParseSteps(a.steps);
  o.scenarios.noise_seeds = a.noise_seeds;
  o.scenarios.noise_seed = a.noise_seed;
  tune::VariationOptions v;
  v.seed = a.plant_seed;
  if (!a.vary.empty()) {
    v.params = SplitList(a.vary);
    v.params_explicit = true;
  }
  o.scenarios.variation = tune::ParseVariation(a.robust, v);
  if (a.robust_samples) o.scenarios.variation.samples = *a.robust_samples;

  if (a.aggregate == "sum") {
    o.objective.aggregate = tune::Aggregate::kSum;
  } else if (a.aggregate == "max") {
    o.objective.aggregate = tune::Aggregate::kMax;
  } else {
    throw InputError("--aggregate: expected sum or max, got '" + a.aggregate + "'");
  }
  o.objective.normalize_by_step = !a.no_normalize;
  o.objective.max_saturation_s = a.max_saturation;
  o.objective.max_chattering_V_per_s = a.max_chattering;
  o.objective.envelope_constraint = !a.no_envelope_constraint;
  if (a.early_stop != "on" && a.early_stop != "off" && a.early_stop != "itae") {
    throw InputError("--early-stop: expected on, itae or off, got '" + a.early_stop + "'");
  }
  o.objective.early_stop = a.early_stop != "off";
  o.objective.early_stop_envelope = a.early_stop == "on";
  o.objective.early_stop_margin = a.early_stop_margin;
  if (!a.require.empty()) o.objective.requirements = tune::ParseRequirements(a.require);
  o.experiment = BuildExperiment(a);

  const tune::Budget budget = tune::BudgetPreset(a.budget);
  o.optimizer.global_algorithm = a.global;
  o.optimizer.local_algorithm = a.local;
  o.optimizer.mlsl_local_algorithm = a.mlsl_local;
  o.optimizer.global_evals = a.global_evals.value_or(budget.global_evals);
  o.optimizer.local_evals = a.local_evals.value_or(budget.local_evals);
  o.optimizer.population = a.population.value_or(0);
  o.optimizer.max_time_s = a.max_time;
  o.optimizer.seed = a.seed;
  o.optimizer.tie_tolerance_rel = a.tie_tolerance;
  o.optimizer.flat_tolerance_rel = 0.01;
  o.optimizer.cost_digits = a.cost_digits;
  o.optimizer.constraint_resolution = a.cost_digits > 0 ? 1e-6 : 0.0;
  if (a.constraints == "auto") {
    o.optimizer.constraints = tune::ConstraintMode::kAuto;
  } else if (a.constraints == "penalty") {
    o.optimizer.constraints = tune::ConstraintMode::kPenalty;
  } else if (a.constraints == "nlopt") {
    o.optimizer.constraints = tune::ConstraintMode::kNlopt;
  } else {
    throw InputError("--constraints: expected auto, penalty or nlopt, got '" + a.constraints + "'");
  }
  o.threads = a.threads;
  o.checkpoint_path = a.checkpoint;
  if (a.checkpoint_every == 0) throw InputError("--checkpoint-every: expected a count >= 1, got 0");
  o.checkpoint_every = a.checkpoint_every;
  o.resume = !a.no_resume;
  return o;
}

void ListVariables(const std::string& controller) {
  const tune::ControllerVariables v = tune::VariablesFor(controller);
  std::printf("decision variables of %s (free by default):\n", controller.c_str());
  for (const auto& s : v.default_free) {
    std::printf("  %-12s [%g, %g] %s %s  %s\n", s.name.c_str(), s.lower, s.upper, s.unit.c_str(),
                s.scale == tune::VarScale::kLog ? "log" : "lin", s.note.c_str());
  }
  std::printf("optional (--free NAME,...):\n");
  for (const auto& s : v.optional) {
    std::printf("  %-12s [%g, %g] %s %s  %s\n", s.name.c_str(), s.lower, s.upper, s.unit.c_str(),
                s.scale == tune::VarScale::kLog ? "log" : "lin", s.note.c_str());
  }
}

void PrintSummary(const tune::TuneResult& r, const tune::TuneOptions& o) {
  const auto& opt = r.optimization;
  std::printf("optimize: %s, %zu scenarios, %zu evaluations in %.1f s (%.1f eval/s, %zu threads)%s\n",
              std::string(r.best.name()).c_str(), r.scenarios.scenarios.size(), opt.evaluations,
              opt.elapsed_s, opt.elapsed_s > 0 ? static_cast<double>(opt.evaluations) / opt.elapsed_s : 0.0,
              r.threads, opt.interrupted ? " — INTERRUPTED, best so far" : "");
  if (o.objective.early_stop) {
    std::printf(
        "  early stop (margin %.3g): %zu of %zu evaluations stopped (%.1f %%), %.1f %% of the samples "
        "saved\n",
        o.objective.early_stop_margin, opt.early_stops, opt.evaluations,
        opt.evaluations > 0
            ? 100.0 * static_cast<double>(opt.early_stops) / static_cast<double>(opt.evaluations)
            : 0.0,
        100.0 * opt.work_saved_fraction);
  }
  for (const auto& s : opt.stages) {
    std::printf("  stage %-6s %-12s %6zu evaluations  %s\n", s.name.c_str(), s.algorithm.c_str(),
                s.evaluations, s.status.c_str());
  }
  const char* unit = o.objective.normalize_by_step ? "m·s² (ITAE per 1 mm step)" : "m·s²";
  std::printf("  cost: start %.5g → best %.5g %s, %s (x%.3g)\n", r.start_detail.eval.cost,
              r.best_detail.eval.cost, unit, opt.feasible ? "feasible" : "INFEASIBLE (constraints violated)",
              r.start_detail.eval.cost > 0 ? r.best_detail.eval.cost / r.start_detail.eval.cost : 0.0);
  if (r.start_in_space_detail) {
    // Under --require the funnel is the requirement: the search starts from the start gains with
    // the required funnel, and is never worse than that; the start's own, wider funnel prescribes
    // less, which is why its ITAE can be lower.
    const auto& g = r.start_in_space_detail->eval.constraints;
    const bool held = std::all_of(g.begin(), g.end(), [](double v) { return v <= 0.0; });
    std::printf(
        "  the start gains with the required funnel (the search's start): cost %.5g, %s; the start above is "
        "with its own funnel, which bounds nothing the requirements ask\n",
        r.start_in_space_detail->eval.cost, held ? "feasible" : "INFEASIBLE");
  }
  if (r.mpi_ranks > 1) {
    std::printf(
        "  MPI: %d ranks × %zu threads; rank 0: %zu rounds, %.1f s running its scenarios, %.1f s in "
        "broadcast + gather\n",
        r.mpi_ranks, r.threads, r.mpi_stats.rounds, r.mpi_stats.compute_s, r.mpi_stats.communicate_s);
  }
  if (opt.feasible) {
    std::printf("  flat optimum: %zu evaluated points within %g %% of the lowest cost (tuning.flatness)\n",
                opt.near_optimal.size(), 100.0 * o.optimizer.flat_tolerance_rel);
    if (opt.tie_broken && opt.lowest.tie_keys.size() >= 2 && opt.best.tie_keys.size() >= 2) {
      std::printf(
          "  tie within %g %% broken toward less aggressive gains: chattering %.4g -> %.4g V/s, "
          "saturation %.4g -> %.4g s, cost %+.2f %%\n",
          100.0 * o.optimizer.tie_tolerance_rel, opt.lowest.tie_keys[0], opt.best.tie_keys[0],
          opt.lowest.tie_keys[1], opt.best.tie_keys[1],
          opt.lowest.cost > 0 ? 100.0 * (opt.best.cost / opt.lowest.cost - 1.0) : 0.0);
    }
  }
  const auto values = r.space.Values(opt.x);
  for (std::size_t i = 0; i < r.space.size(); ++i) {
    const auto& v = r.space.vars()[i];
    const bool at_bound = opt.x[i] <= 1e-6 || opt.x[i] >= 1 - 1e-6;
    std::printf("  %-12s = %-12.6g [%g, %g]%s\n", v.name.c_str(), values[i], v.lower, v.upper,
                at_bound ? "  (at bound)" : "");
  }
  std::printf("  %-22s %10s %10s %9s %9s %9s %7s %8s %9s %-8s %s\n", "scenario", "ITAE m·s²", "start",
              "settle s", "sse um", "MAE um", "max|u|", "sat s", "chat V/s", "envelope", "settling band");
  for (std::size_t i = 0; i < r.scenarios.scenarios.size(); ++i) {
    const Metrics& m = r.best_detail.metrics[i];
    const Metrics& m0 = r.start_detail.metrics[i];
    // Each row names the band its settling time was measured in (a relative one differs per step).
    std::printf("  %-22s %10.4g %10.4g %9.4f %9.4g %9.4g %7.3f %8.4f %9.4g %-8s %s\n",
                r.scenarios.scenarios[i].label.c_str(), m.itae_m_s2, m0.itae_m_s2, m.settling_time_s,
                m.steady_state_error_m * 1e6, m.mae_m * 1e6, m.max_abs_u_V, m.time_in_saturation_s,
                m.chattering_V / o.experiment.duration,
                m.diverged           ? "DIVERGED"
                : m.envelope_defined ? (m.envelope_violated ? "VIOLATED" : "held")
                                     : "-",
                SettlingBandText(m).c_str());
  }
  if (o.objective.requirements.any()) {
    std::vector<double> steps;
    for (const auto& sc : r.scenarios.scenarios) steps.push_back(sc.step);
    const auto& req = o.objective.requirements;
    std::printf("  requirements (--require %s), over the %zu scenarios at the best gains:\n",
                req.ToText().c_str(), steps.size());
    for (const auto& v : tune::JudgeRequirements(req, r.best_detail.metrics, steps)) {
      std::printf("    %s\n", v.Text().c_str());
      if (v.held()) continue;
      // How far the missed one is from reach: the tightest limit any evaluated gain set held.
      for (const auto& [name, value] : r.tightest_reached) {
        if (name != v.name) continue;
        tune::RequirementVerdict t = v;
        if (value) {
          t.worst = *value;
          std::printf(
              "      the tightest any evaluated gain set held on every scenario: %s (that set may miss the "
              "others)\n",
              t.WorstText().c_str());
        } else {
          std::printf(
              "      no evaluated gain set came within %g times the limit on every scenario (runs diverged, "
              "never "
              "settled or missed it by more)\n",
              1.0 + tune::kRequirementCap);
        }
      }
    }
    if (r.best.kind() == ControllerKind::kPpcSmc && req.band_m) {
      const auto& g = std::get<PpcSmcGains>(r.best.gains);
      std::printf("    PPC-SMC funnel set from them: p_inf = %.4g um", g.p_inf * 1e6);
      if (req.settle_s) std::printf(", lambda = %.4g 1/s", g.lambda);
      std::printf(" (b0 = %.4g searched with it)\n", g.b0);
    }
  }
}

void RunOptimize(const OptimizeArgs& a) {
  if (a.list_vars) {
    ListVariables(a.controller);
    return;
  }
  if (a.plant.empty() || a.out.empty()) throw InputError("optimize: --plant and --out are required");
  std::vector<std::string> inputs = {a.plant};
  for (const auto* p : {&a.model, &a.init, &a.experiment}) {
    if (!p->empty()) inputs.push_back(*p);
  }
  RefuseOverwrite(a.out, inputs);
  if (!a.checkpoint.empty()) {
    RefuseOverwrite(a.checkpoint, inputs);
    if (a.checkpoint == a.out) throw InputError("--checkpoint: must differ from --out (" + a.out + ")");
  }
  // Fail fast: the outputs are checked writable before the tuning starts.
  CheckOutputFile("--out", a.out);
  CheckOutputFile("--checkpoint", a.checkpoint);
  const PlantFile plant = ReadPlantFile(a.plant);
  const PlantFile model = a.model.empty() ? plant : ReadPlantFile(a.model);
  ControllerSpec start;
  nlohmann::json carry = nlohmann::json::object();
  if (!a.init.empty()) {
    const GainsFile init = ReadGainsFile(a.init);
    if (std::string(init.spec.name()) != a.controller) {
      throw InputError(a.init + ": controller: expected " + a.controller + " (--controller), got " +
                       std::string(init.spec.name()));
    }
    start = init.spec;
    for (const char* k : {"reading", "notes"}) {
      if (init.extra.contains(k)) carry[k] = init.extra.at(k);
    }
  } else {
    start = NamingFlags(kOptimizeFlags, [&] { return BuiltinStart(a.controller); });
  }
  tune::TuneOptions o = NamingFlags(kOptimizeFlags, [&] { return BuildOptions(a, start); });
  const nlohmann::json fit = plant.extra.contains("fit") ? plant.extra.at("fit") : nlohmann::json();
  {
    // Tune at the stage's own sample period and noise (the fitted plant's logs) unless given: the
    // filters and the model copy are discretised for dt, and the tuned gains are only good at it.
    const SamplingFit f = FitForSampling(plant, a.plant, model, a.model);
    o.experiment_origin = DefaultToFittedLogs(o.experiment, a.dt.has_value(), a.noise.has_value(),
                                              a.experiment, f.fit, f.source, "optimize", a.quiet);
  }

  if (!a.quiet) {
    o.optimizer.progress = [total = o.optimizer.global_evals +
                                    o.optimizer.local_evals](const tune::ProgressInfo& p) {
      std::fprintf(stderr, "optimize: [%s] %zu/%zu evaluations, best %.5g%s, %.1f s, %.1f eval/s\n",
                   p.stage.c_str(), p.evaluations, total, p.best_cost, p.best_feasible ? "" : " (infeasible)",
                   p.elapsed_s, p.rate);
    };
    o.optimizer.progress_interval_s = a.progress_interval;
  }
  // A resumed run says so at once, quiet or not: its result depends on a file the user may forget.
  o.notify = [](const std::string& m) { std::fprintf(stderr, "optimize: %s\n", m.c_str()); };

  tune::ClearStop();
  tune::InstallStopSignalHandlers();
  tune::TuneResult r;
  try {
    r = NamingFlags(kOptimizeFlags, [&] { return tune::Tune(plant.params, model.params, o, fit, a.plant); });
  } catch (...) {
    tune::RemoveStopSignalHandlers();
    throw;
  }
  tune::RemoveStopSignalHandlers();
  if (r.mpi_worker) return;  // MPI ranks > 0 only ran scenarios; rank 0 writes everything

  tune::Provenance prov;
  prov.plant_path = a.plant;
  prov.plant_sha256 = Sha256File(a.plant);
  prov.model_path = a.model.empty() ? a.plant : a.model;
  prov.model_sha256 = a.model.empty() ? prov.plant_sha256 : Sha256File(a.model);
  prov.init_path = a.init;
  prov.tool_version = std::string("pneutune-tune ") + kVersion;
  prov.date = tune::UtcNow();
  nlohmann::json extra = carry;
  extra["tuning"] = tune::TuningSection(r, o, prov);
  WriteGainsFile(a.out, r.best, extra);

  // --quiet only silences the progress lines: the results are always printed.
  PrintSummary(r, o);
  std::printf("optimize: wrote %s\n", a.out.c_str());
  if (r.optimization.interrupted) {
    const int sig = tune::StopSignal();
    std::fprintf(stderr, "optimize: interrupted (%s): wrote the best gains so far to %s%s\n",
                 sig == SIGTERM ? "SIGTERM" : "SIGINT", a.out.c_str(),
                 a.checkpoint.empty() ? "" : (" and the checkpoint " + a.checkpoint).c_str());
    SetExitCode(sig > 0 ? 128 + sig : 130);
  } else if (!r.optimization.feasible) {
    std::fprintf(stderr, "optimize: warning: no feasible point found (see tuning.constraints in %s)\n",
                 a.out.c_str());
    SetExitCode(1);
  }
}

}  // namespace

void AddOptimizeCommand(CLI::App& app) {
  auto a = std::make_shared<OptimizeArgs>();
  auto* cmd = app.add_subcommand("optimize",
                                 "Tune a controller's gains on a plant model against ITAE: a global NLopt "
                                 "stage then a local polish over "
                                 "step scenarios of both signs and several sizes (optionally over plant "
                                 "variations); writes a gains file "
                                 "with a tuning section");
  cmd->footer(
      "Cost: ITAE of each scenario normalized to a 1 mm step, summed (or the worst, --aggregate max). "
      "Constraints: "
      "no envelope violation (ppc-smc), time in saturation <= --max-saturation, total variation of u per "
      "second "
      "<= --max-chattering; penalties cost + 2e-3 m·s²·Σ violation unless the algorithm takes NLopt "
      "constraints.\n"
      "Search: GN_MLSL_LDS (Sobol starts + LN_BOBYQA searches) over the unit box of the decision variables "
      "(log scale for gains spanning decades), then an LN_BOBYQA polish from the best point; the start gains "
      "are "
      "evaluated first, so the result is never worse than them (ppc-smc under --require band=...: the start "
      "gains with the funnel the requirements set, which is what the tuned gains keep; the summary prints "
      "both starts).\n"
      "Budgets (evaluations, bit-reproducible with --seed, identical for any --threads): fast 900+300, "
      "default "
      "1800+600, thorough 6000+2000. One ppc-smc evaluation (4 runs of 3 s at 10 kHz) costs ~37 ms of CPU, "
      "so on 2 "
      "idle cores fast takes ~25 s and default ~45 s (pdd2 ~40 % less). --max-time adds a wall-time budget "
      "(not "
      "reproducible).\n"
      "Plant mismatch: gains tuned on the nominal plant alone may leave a steady-state error on a plant "
      "20-50 % "
      "off; --robust box:20 (or fit) tunes over plant samples and keeps it small (7x the CPU per evaluation "
      "with "
      "box:20x6 and the default steps).\n"
      "Ctrl-C / SIGTERM: stops, writes the best gains so far to --out (tuning.interrupted = true) and the "
      "checkpoint, exit code 130 / 143. --checkpoint FILE resumes a stopped run where it stopped (the same "
      "stage, replaying the recorded evaluations: the result is the uninterrupted run's); a checkpoint of "
      "another run (plant, experiment, scenarios, gains, budget...) is refused (exit 2) naming the first "
      "field that differs.\n"
      "Example: pneutune-tune optimize --plant data/plants/paper-table2.json --controller ppc-smc --out "
      "tuned.json "
      "--budget fast");
  // Required unless --list-vars (so not ->required(), which would refuse --list-vars alone).
  cmd->add_option("--plant", a->plant,
                  "Plant that is simulated (plant JSON). REQUIRED (except with --list-vars)")
      ->type_name("P.json");
  cmd->add_option("--model", a->model, "Plant the controller's copy assumes (default --plant)")
      ->type_name("M.json");
  cmd->add_option("--controller", a->controller, "ppc-smc (default), pi-d or pdd2")->type_name("NAME");
  cmd->add_option("--out", a->out, "Gains file to write. REQUIRED (except with --list-vars)")
      ->type_name("GAINS.json");
  cmd->add_option(
         "--init", a->init,
         "Start gains and fixed settings (gains file); default: built-in (ppc-smc: Table 2 with b0 = 20)")
      ->type_name("G.json");
  cmd->add_option("--experiment", a->experiment, "Base experiment of every scenario (experiment JSON)")
      ->type_name("E.json");
  cmd->add_option("--noise", a->noise, "LVDT noise RMS [m] (default 1e-6)")->type_name("M");
  cmd->add_option("--duration", a->duration, "Run length [s] (default 3)")->type_name("S");
  cmd->add_option("--dt", a->dt, "Sample period [s] (default 1e-4)")->type_name("S");
  cmd->add_option("--step-time", a->step_time, "Step time [s] (default 1)")->type_name("S");
  cmd->add_option("--steady-window", a->steady_window,
                  "Steady-state error window at the end [s] (default 0.5)")
      ->type_name("S");
  cmd->add_option("--steps", a->steps, "Scenario steps (default ±1mm,±3mm; e.g. 1e-3,-2mm,±5mm)")
      ->type_name("LIST");
  cmd->add_option("--noise-seeds", a->noise_seeds, "Noise realizations per step and plant (default 1)")
      ->type_name("N");
  cmd->add_option("--noise-seed", a->noise_seed, "First noise seed (default 1)")->type_name("N");
  cmd->add_option(
         "--robust", a->robust,
         "Plant variations: none (default), box:PERCENT[xN] (±PERCENT %), fit[:SCALE][xN] (fit section's "
         "standard errors); N plants besides the nominal one (default 8)")
      ->type_name("VARIATION");
  cmd->add_option("--robust-samples", a->robust_samples, "Number of varied plants (overrides xN)")
      ->type_name("N");
  cmd->add_option("--vary", a->vary,
                  "Parameters varied by --robust (default sigma0,sigma2,Fc,Fs,vs,T_air,K_air)")
      ->type_name("LIST");
  cmd->add_option("--plant-seed", a->plant_seed, "Seed of the plant sampler (default 7)")->type_name("N");
  cmd->add_option("--free", a->free,
                  "Free optional variables too (ppc-smc: sigma_L, sigma_R, b0, h_d, rdd_max, f_s)")
      ->delimiter(',')
      ->type_name("LIST");
  cmd->add_option("--fix", a->fix, "Hold default variables at their start value")
      ->delimiter(',')
      ->type_name("LIST");
  cmd->add_option("--bound", a->bounds, "Bounds of a variable, NAME=LOWER:UPPER (repeatable)")
      ->type_name("NAME=LO:HI");
  cmd->add_option("--envelope-margin", a->envelope_margin,
                  "ppc-smc: p0 >= MARGIN·|largest step|/sigma (default 1.1)")
      ->type_name("F");
  cmd->add_option("--aggregate", a->aggregate, "sum (default) or max over scenarios")->type_name("sum|max");
  cmd->add_flag("--no-normalize", a->no_normalize, "Do not scale each ITAE to a 1 mm step");
  cmd->add_option("--max-saturation", a->max_saturation,
                  "Limit on the time the demand is clipped, per run [s] (default 0.1; 0 = off)")
      ->type_name("S")
      ->check(NonNegativeFinite());
  cmd->add_option("--max-chattering", a->max_chattering,
                  "Limit on the total variation of u per second of run [V/s] (default 1000; 0 = off)")
      ->type_name("V/s")
      ->check(NonNegativeFinite());
  cmd->add_flag("--no-envelope-constraint", a->no_envelope_constraint, "Do not constrain the PPC envelope");
  cmd->add_option("--early-stop", a->early_stop,
                  "Stop a candidate's runs once its ITAE so far exceeds the best feasible cost by the margin "
                  "(or, ppc-smc, it left its envelope): on, itae (the ITAE bound only) or off (default off; "
                  "results stay bit-identical for any --threads and MPI ranks either way)")
      ->type_name("on|itae|off");
  cmd->add_option("--early-stop-margin", a->early_stop_margin,
                  "Stop when a scenario's cost so far > best·(1 + MARGIN) (default 0.5)")
      ->type_name("F");
  cmd->add_option("--require", a->require,
                  "Step-response requirements, each a constraint on every scenario, e.g. "
                  "settle=0.2,band=20um,overshoot=5% (settle [s|ms] into the band; band [m|mm|um|nm] also "
                  "bounds the steady-state error; overshoot [%] of the step). For ppc-smc the funnel is set "
                  "from them: p_inf = band/(2 max(sigma_L, sigma_R)), lambda so that the envelope is inside "
                  "the band at the settling time")
      ->type_name("LIST");
  cmd->add_option("--budget", a->budget, "fast, default or thorough (evaluation budgets, see below)")
      ->type_name("NAME");
  cmd->add_option("--global-evals", a->global_evals, "Evaluations of the global stage (overrides --budget)")
      ->type_name("N");
  cmd->add_option("--local-evals", a->local_evals, "Evaluations of the local stage (overrides --budget)")
      ->type_name("N");
  cmd->add_option("--max-time", a->max_time,
                  "Wall-time budget of the run [s] (0 = none; breaks reproducibility)")
      ->type_name("S")
      ->check(NonNegativeFinite());
  cmd->add_option("--global", a->global,
                  "Global algorithm: GN_MLSL_LDS (default; Sobol starts + LN_BOBYQA searches), GN_CRS2_LM, "
                  "GN_ISRES, GN_DIRECT_L, GN_ESCH, ... or none")
      ->type_name("ALG");
  cmd->add_option("--local", a->local, "Local polish: LN_BOBYQA (default), LN_SBPLX, LN_COBYLA, ... or none")
      ->type_name("ALG");
  cmd->add_option("--mlsl-local", a->mlsl_local, "Local optimizer inside GN_MLSL(_LDS) (default LN_BOBYQA)")
      ->type_name("ALG");
  cmd->add_option("--population", a->population, "Population of CRS2/ISRES/MLSL (default: NLopt's)")
      ->type_name("N");
  cmd->add_option("--constraints", a->constraints,
                  "auto (NLopt constraints where supported, else penalty), penalty or nlopt")
      ->type_name("MODE");
  cmd->add_option("--seed", a->seed, "NLopt seed (default 1)")->type_name("N");
  cmd->add_option("--tie-tolerance", a->tie_tolerance,
                  "Costs within this fraction of the lowest are ties, resolved toward the lower mean "
                  "chattering, then saturation (default 0.01; 0 = lowest cost wins)")
      ->type_name("F");
  cmd->add_option("--cost-digits", a->cost_digits,
                  "Significant digits of the cost the search sees; constraints to 1e-6 (default 6; "
                  "0 = all)")
      ->type_name("N");
  cmd->add_option("--threads", a->threads, "Scenario threads (default 0 = all cores)")->type_name("N");
  cmd->add_option("--checkpoint", a->checkpoint,
                  "Checkpoint file: written every N evaluations; resumed if present")
      ->type_name("FILE");
  cmd->add_option("--checkpoint-every", a->checkpoint_every, "Evaluations between checkpoints (default 50)")
      ->type_name("N");
  cmd->add_flag("--no-resume", a->no_resume, "Ignore an existing checkpoint (it is overwritten)");
  cmd->add_option("--progress-interval", a->progress_interval, "Seconds between progress lines (default 2)")
      ->type_name("S")
      ->check(NonNegativeFinite());
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr (the results are still printed)");
  cmd->add_flag("--list-vars", a->list_vars,
                "Print the controller's decision variables and bounds, and exit");
  cmd->callback([a] { tune::RunWithMpi([&a] { RunOptimize(*a); }); });
}

}  // namespace pneutune::app
