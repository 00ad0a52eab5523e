// SPDX-License-Identifier: MIT
// `pneutune-identify replay`: open-loop replay of a log through a plant model (log format:
// docs/file-formats.md): the plant starts at rest, is driven by the log's u under the zero-order-hold
// convention, and its simulated states are written next to the log's time and command.

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "pneutune/app/log_options.h"
#include "pneutune/identify/fit.h"
#include "pneutune/io/atomic_file.h"
#include "pneutune/io/csv_writer.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/io/output_path.h"
#include "pneutune/io/params_json.h"
#include "pneutune/sim/simulator.h"

namespace pneutune::app {
namespace {

struct ReplayArgs {
  std::string plant, input, out;
  LogReadArgs log;
  double max_step = SimOptions{}.max_step;
  bool y0_from_log = false;
  bool quiet = false;
};

void RunReplay(const ReplayArgs& a) {
  if (!std::isfinite(a.max_step) || !(a.max_step > 0.0)) {
    throw InputError("--max-step: expected a number > 0 [s], got " + FormatDouble(a.max_step));
  }
  RefuseOverwrite(a.out, {a.plant, a.input});
  CheckOutputFile("--out", a.out);
  const PlantFile plant_file = ReadPlantFile(a.plant);
  const LogData log = ReadLogs({a.input}, a.log, plant_file.params).front();
  if (const double steps = TotalSubSteps(log.t, a.max_step); steps > kMaxReplaySubSteps) {
    char interval[32];
    std::snprintf(interval, sizeof interval, "%.4g", log.median_dt);
    throw InputError("--max-step " + FormatDouble(a.max_step) + ": " + a.input + " would take " +
                     FormatDouble(steps) + " sub-steps (at most " + FormatDouble(kMaxReplaySubSteps) +
                     "); a step of the log's own interval, " + interval + " s, is enough");
  }
  const std::size_t n = log.size();

  const Plant<double> plant(plant_file.params);
  SimOptions options;
  options.max_step = a.max_step;
  const Simulator<double> sim(plant, options);
  PlantState<double> x0;  // at rest: v = p = z = h = 0
  if (a.y0_from_log) x0.y = log.y.front();

  CsvWriter csv(a.out, {"t", "u", "y", "v", "p", "z", "h"});
  double err_y = 0.0, err_p = 0.0, y_final = 0.0;
  // The simulated y and p, for the fit % of fit's own definition (FitPercent: a logged signal
  // constant to rounding has none).
  std::vector<double> y_sim, p_sim;
  y_sim.reserve(n);
  if (!log.p.empty()) p_sim.reserve(n);
  const SimStatus status = sim.Replay(x0, log.t, log.u, [&](std::size_t k, const PlantState<double>& x) {
    csv.Row({log.t[k], log.u[k], x.y, x.v, x.p, x.z, x.h});
    err_y += (x.y - log.y[k]) * (x.y - log.y[k]);
    y_sim.push_back(x.y);
    if (!log.p.empty()) {
      err_p += (x.p - log.p[k]) * (x.p - log.p[k]);
      p_sim.push_back(x.p);
    }
    y_final = x.y;
  });
  if (!status.ok) {
    // Data row k is on line k + 2 (header on line 1; empty lines are only allowed at the end).
    throw InputError(a.input + ":" + std::to_string(status.sample + 2) + ": replay through " + a.plant +
                     ": " + status.message + "; check the plant parameters or try a smaller --max-step");
  }
  csv.Commit();
  // --quiet only silences progress (replay has none): the results are always printed.

  const double duration = log.t.back() - log.t.front();
  std::printf("replay: %zu samples, %.6g s, %.6g Hz (median dt %.6g s)%s\n", n, duration, 1.0 / log.median_dt,
              log.median_dt,
              log.irregular ? ", irregular sampling (intervals differ by > 1 % of the median)" : "");
  if (!log.format.units.IsSi() || log.format.separator != ',' || log.comment_lines > 0) {
    std::printf("replay: read with units %s (converted to SI), separator %s, %zu comment line(s)\n",
                log.format.units.Spec().c_str(), SeparatorName(log.format.separator).c_str(),
                log.comment_lines);
  }
  std::printf("replay: final y = %.6g m (log: %.6g m)\n", y_final, log.y.back());
  const double fit = FitPercent(log.y, y_sim);
  const double rms = std::sqrt(err_y / static_cast<double>(n));
  if (std::isnan(fit)) {
    std::printf("replay: y fit undefined (the logged y is constant), RMS error %.6g m\n", rms);
  } else {
    std::printf("replay: y fit %.2f %%, RMS error %.6g m\n", fit, rms);
  }
  if (!log.p.empty()) {
    const double fit_p = FitPercent(log.p, p_sim);
    const double rms_p = std::sqrt(err_p / static_cast<double>(n));
    if (std::isnan(fit_p)) {
      std::printf("replay: p fit undefined (the logged p is constant), RMS error %.6g Pa\n", rms_p);
    } else {
      std::printf("replay: p fit %.2f %%, RMS error %.6g Pa\n", fit_p, rms_p);
    }
  }
  std::printf("replay: wrote %s (t,u,y,v,p,z,h)\n", a.out.c_str());
}

}  // namespace

void AddReplayCommand(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  auto* cmd = app.add_subcommand(
      "replay",
      "Open-loop replay: drive a plant model from rest with a log's command u and write the simulated "
      "states; prints the fit of the simulated y to the logged y (the check that a model explains a log)");
  cmd->footer(
      "Prints the number of samples, duration, sample rate (and whether sampling is irregular), the final "
      "y, the fit 100·(1 − ‖y_sim − y_log‖/‖y_log − mean(y_log)‖) % and the RMS error of y (and of p if "
      "the log has p).\n"
      "Example: pneutune-identify replay --plant data/plants/paper-table2.json "
      "--input tests/data/replay_step_10khz.csv --out sim.csv");
  cmd->add_option("--plant", args->plant,
                  "Plant parameter file (JSON: stage, valve, friction in SI units), e.g. "
                  "data/plants/paper-table2.json")
      ->required()
      ->type_name("P.json");
  cmd->add_option(
         "--input", args->input,
         "Log to replay (CSV with a header row; columns t [s], u [V], y [m] required, r, p optional, "
         "others ignored; other units with --units). u_k is held on [t_k, t_k+1)")
      ->required()
      ->type_name("LOG.csv");
  cmd->add_option("--out", args->out,
                  "Simulated trace to write (CSV: t,u,y,v,p,z,h in s, V, m, m/s, Pa, m, -; full precision). "
                  "Written atomically; must not be one of the inputs")
      ->required()
      ->type_name("SIM.csv");
  AddLogReadOptions(cmd, args->log);
  cmd->add_option(
         "--max-step", args->max_step,
         "Longest internal integration step [s]; a longer sample interval is split into equal sub-steps "
         "with u held")
      ->capture_default_str()
      ->type_name("S");
  cmd->add_flag("--y0-from-log", args->y0_from_log,
                "Start at the log's first y instead of y = 0 (still at rest: v = p = z = h = 0)");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress on stderr (the results are still printed)");
  cmd->callback([args] { RunReplay(*args); });
}

}  // namespace pneutune::app
