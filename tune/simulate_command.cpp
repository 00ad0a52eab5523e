// SPDX-License-Identifier: MIT
// `pneutune-tune simulate`: one closed-loop run of a controller (gains file) on a plant, with
// the controller's model copy on --model (default: the same plant). Writes the trace (or, with
// --as-log, a synthetic log in the log format with the measured, noisy y) and the metrics.

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "commands.h"
#include "experiment_flags.h"
#include "pneutune/io/atomic_file.h"
#include "pneutune/io/csv_writer.h"
#include "pneutune/io/error.h"
#include "pneutune/io/experiment_json.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/metrics_json.h"
#include "pneutune/io/output_path.h"
#include "pneutune/io/params_json.h"
#include "pneutune/sim/closed_loop.h"
#include "pneutune/version.h"

namespace pneutune::app {
namespace {

struct SimulateArgs {
  std::string plant, model, gains, out, metrics;
  bool as_log = false;
  bool quiet = false;
  ExperimentFlags experiment;  ///< --experiment and its overrides (shared with compare)
};

// Writes the trace rows as they come.
class CsvTrace : public TraceSink {
 public:
  CsvTrace(const std::string& path, bool as_log)
      : as_log_(as_log),
        csv_(path, as_log ? std::vector<std::string>{"t", "r", "u", "y"}
                          : std::vector<std::string>{"t", "r", "y", "u", "e", "e_lo", "e_hi", "s", "r_star",
                                                     "y_meas", "y_n", "u_demand", "v", "p"}) {}
  void Add(const TraceRow& x) override {
    if (as_log_) {
      csv_.Row({x.t, x.r, x.u, x.y_meas});
    } else {
      csv_.Row(
          {x.t, x.r, x.y, x.u, x.e, x.e_lo, x.e_hi, x.s, x.r_star, x.y_meas, x.y_n, x.u_demand, x.v, x.p});
    }
  }
  void Commit() { csv_.Commit(); }

 private:
  bool as_log_;
  CsvWriter csv_;
};

// The chattering index the consoles print [V/s]: the total variation of u per second of run.
double ChatteringPerSecond(const Experiment& x, const Metrics& m) {
  return x.duration > 0 ? m.chattering_V / x.duration : 0.0;
}

void PrintMetrics(const ControllerSpec& spec, const Experiment& x, const ClosedLoopResult& res) {
  const Metrics& m = res.metrics;
  std::printf(
      "simulate: %s, %zu samples at %.6g Hz (%zu scored from the step on), %s of %.6g mm at %.6g s, LVDT "
      "noise %.3g um RMS, seed %llu\n",
      std::string(spec.name()).c_str(), x.Samples(), 1.0 / x.dt, m.samples,
      ReferenceShapeName(x.shape).c_str(), (Reference(x).Final() - Reference(x).Initial()) * 1e3, x.step_time,
      x.lvdt_noise_rms * 1e6, static_cast<unsigned long long>(x.seed));
  if (res.diverged) std::printf("simulate: DIVERGED: %s\n", res.message.c_str());
  std::printf("  settling time      %.4f s (%s%s)\n", m.settling_time_s,
              m.settled ? "" : "not settled: remaining duration; ", SettlingBandText(m).c_str());
  std::printf("  steady-state error %.4g um (mean |e| over the last %.3g s; peak-to-peak %.4g um)\n",
              m.steady_state_error_m * 1e6, m.steady_window_s, m.steady_peak_to_peak_m * 1e6);
  std::printf("  MAE                %.4g um\n", m.mae_m * 1e6);
  std::printf("  ITAE               %.5g m·s² (paper's per-sample sum: %.5g mm·s)\n", m.itae_m_s2,
              m.itae_sample_sum_mm_s);
  std::printf("  overshoot          %.4g um, max |e| %.4g um\n", m.overshoot_m * 1e6, m.max_abs_e_m * 1e6);
  // Chattering in V/s (total variation of u per second of run), as compare and optimize report it.
  std::printf(
      "  max |u|            %.4g V, in saturation %.4g s, chattering %.5g V/s (total variation %.5g V)\n",
      m.max_abs_u_V, m.time_in_saturation_s, ChatteringPerSecond(x, m), m.chattering_V);
  if (m.envelope_defined) {
    std::printf("  envelope           %s (min margin %.4g mm, %zu clamped samples)\n",
                m.envelope_violated ? "VIOLATED" : "held", m.envelope_min_margin_m * 1e3,
                m.envelope_clamped_samples);
  }
}

void RunSimulate(const SimulateArgs& a) {
  std::vector<std::string> inputs = {a.plant, a.gains};
  if (!a.model.empty()) inputs.push_back(a.model);
  for (const auto& f : ExperimentInputs(a.experiment)) inputs.push_back(f);
  RefuseOverwrite(a.out, inputs);
  if (!a.metrics.empty()) {
    RefuseOverwrite(a.metrics, inputs);
    if (a.metrics == a.out) throw InputError("--metrics: must differ from --out (" + a.out + ")");
  }
  // Fail fast: both outputs are checked writable before the run.
  CheckOutputFile("--out", a.out);
  CheckOutputFile("--metrics", a.metrics);
  const PlantFile plant = ReadPlantFile(a.plant);
  const PlantFile model = a.model.empty() ? plant : ReadPlantFile(a.model);
  const GainsFile gains = ReadGainsFile(a.gains);
  Experiment x = BuildExperiment(a.experiment);
  {
    const SamplingFit f = FitForSampling(plant, a.plant, model, a.model);
    DefaultToFittedLogs(x, a.experiment.dt.has_value(), a.experiment.noise.has_value(),
                        a.experiment.experiment, f.fit, f.source, "simulate", a.quiet);
  }

  CsvTrace trace(a.out, a.as_log);
  const ClosedLoopResult res = RunClosedLoop(plant.params, model.params, gains.spec, x, &trace);
  // A failure to write one output never drops the other: both are tried, then reported.
  OutputWrites writes;
  writes.Write([&] { trace.Commit(); });
  if (!a.metrics.empty())
    writes.Write([&] {
      nlohmann::json extra = nlohmann::json::object();
      extra["controller"] = std::string(gains.spec.name());
      extra["plant"] = a.plant;
      extra["model"] = a.model.empty() ? a.plant : a.model;
      extra["gains"] = a.gains;
      extra["experiment"] = ExperimentToJson(x);
      extra["seed"] = x.seed;
      extra["diverged_message"] = res.message;
      extra["tool_version"] = std::string("pneutune-tune ") + kVersion;
      // "samples" counts the run's samples, as the console does; the metrics score the samples from
      // the step on ("scored_samples").
      extra["samples"] = x.Samples();
      extra["scored_samples"] = res.metrics.samples;
      // chattering_V is the total variation of u over the run [V]; the consoles' chattering index
      // is it per second of run [V/s], written here under its own unit.
      extra["chattering_V_per_s"] = ChatteringPerSecond(x, res.metrics);
      WriteMetricsFile(a.metrics, res.metrics, extra);
    });
  // --quiet only silences progress (simulate has none): the results are always printed.
  PrintMetrics(gains.spec, x, res);
  writes.ThrowIfFailed();
  std::printf("simulate: wrote %s (%s)%s%s\n", a.out.c_str(),
              a.as_log ? "log format: t,r,u,y with the measured y"
                       : "t,r,y,u,e,e_lo,e_hi,s,r_star,y_meas,y_n,u_demand,v,p",
              a.metrics.empty() ? "" : " and ", a.metrics.c_str());
  if (res.diverged) SetExitCode(1);
}

}  // namespace

void AddSimulateCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  auto* cmd = app.add_subcommand(
      "simulate",
      "One closed-loop run: the controller of a gains file, sampled at the experiment's rate and seeing only "
      "the noisy measured y, drives the plant; writes the trace and prints (and optionally writes) the "
      "metrics");
  cmd->footer(
      "Experiment defaults (paper §5): 0.1 ms sampling, 3 s, +1 mm step at 1 s, 1 um RMS LVDT noise, seed 1. "
      "Flags override --experiment. Exit code 1 if the run diverged (the metrics are then penalty values).\n"
      "Example: pneutune-tune simulate --plant data/plants/paper-table2.json "
      "--gains data/gains/default-ppc-smc.json --out trace.csv --metrics metrics.json\n"
      "Synthetic log for identification: add --as-log (columns t, r, u, y with the measured y).");
  cmd->add_option("--plant", args->plant, "Plant that is simulated (plant JSON, SI units)")
      ->required()
      ->type_name("P.json");
  cmd->add_option("--gains", args->gains,
                  "Gains file: {\"controller\": \"ppc-smc\"|\"pi-d\"|\"pdd2\", \"gains\": {...}}")
      ->required()
      ->type_name("G.json");
  cmd->add_option("--out", args->out, "Trace CSV to write (or the log with --as-log)")
      ->required()
      ->type_name("TRACE.csv");
  cmd->add_option("--metrics", args->metrics, "Metrics JSON to write")->type_name("M.json");
  cmd->add_option(
         "--model", args->model,
         "Plant the controller's own copy assumes (friction copy, valve inverse, limits); default --plant")
      ->type_name("M.json");
  cmd->add_flag("--as-log", args->as_log,
                "Write the log format t, r, u, y (y = the measured, noisy position)");
  cmd->add_flag("--quiet", args->quiet, "No progress on stderr (the results are still printed)");
  AddExperimentOptions(cmd, args->experiment);
  cmd->callback([args] { RunSimulate(*args); });
}

}  // namespace pneutune::app
