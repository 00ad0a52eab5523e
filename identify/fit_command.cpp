// SPDX-License-Identifier: MIT
// `pneutune-identify fit`: output-error identification of friction and valve parameters from
// logs (docs/file-formats.md). A thin layer over pneutune::Fit: flags → FitOptions, files in,
// report out.

#include <glog/logging.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "commands.h"
#include "pneutune/app/log_options.h"
#include "pneutune/identify/continuity_tightening.h"
#include "pneutune/identify/fit.h"
#include "pneutune/identify/fit_plot.h"
#include "pneutune/identify/profile_likelihood.h"
#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/io/output_path.h"
#include "pneutune/io/params_json.h"
#include "pneutune/io/sha256.h"
#include "pneutune/version.h"

namespace pneutune::app {
namespace {

/// Exit code when the fit ran but explains the data too poorly to be written out.
constexpr int kFitFailedExit = 4;
/// Exit code when the fit ran and was written, but the verdict is not "ok" (FitResult::problems).
constexpr int kFitNotTrustedExit = 3;

struct FitArgs {
  LogReadArgs log_format;
  std::string plant, out, free, plot, loss = "none", initial_state = "auto", strategy = "staged",
                                      method = "oe", report, profile;
  std::vector<std::string> logs, bounds, validate;
  double segment = FitOptions{}.segment_length;
  int decimate = 1;
  double idim_cutoff = 0.0;
  double loss_scale = FitOptions{}.loss_scale;
  double y_scale = FitOptions{}.y_scale;
  double continuity_weight = FitOptions{}.continuity_weight;
  double tighten = 0.0;
  double max_step = SimOptions{}.max_step;
  double min_fit = FitOptions{}.min_fit_percent;
  int max_iterations = FitOptions{}.max_iterations;
  int threads = 0;
  int starts = FitOptions{}.design_starts;
  bool no_pole_swap = false, numeric_diff = false, quiet = false;
  bool profile_given = false;  ///< --profile was on the command line (an empty value is an error)
};

RobustLoss ParseLoss(const std::string& s) {
  if (s == "none") return RobustLoss::kNone;
  if (s == "huber") return RobustLoss::kHuber;
  if (s == "cauchy") return RobustLoss::kCauchy;
  throw InputError("--loss: expected none, huber or cauchy, got '" + s + "'");
}

/// A log as the command line named it, with its SHA-256 (the provenance the fit records).
struct NamedLog {
  std::string flag, path, sha256;
};

/// Throws InputError naming both arguments when two of the logs are one: the same file, or the
/// same bytes under another name. A log fitted twice counts every residual twice, so the
/// standard errors come out √2 too small; a held-out log that was also fitted scores the fit on
/// its own data.
void RefuseRepeatedLogs(const std::vector<NamedLog>& logs) {
  for (std::size_t j = 1; j < logs.size(); ++j) {
    for (std::size_t i = 0; i < j; ++i) {
      const NamedLog &a = logs[i], &b = logs[j];
      const bool same_file = SameFile(a.path, b.path);
      if (!same_file && a.sha256 != b.sha256) continue;
      const std::string why =
          a.flag != b.flag ? "a held-out log must be one the fit has not seen"
          : a.flag == "--log"
              ? "a log fitted twice counts every residual twice (standard errors √2 too small)"
              : "each held-out log is scored once";
      throw InputError(b.flag + " " + b.path + ": " +
                       (same_file ? "the same file as " : "the same content (SHA-256) as ") + a.flag + " " +
                       a.path + "; " + why);
    }
  }
}

FitOptions MakeOptions(const FitArgs& a) {
  FitOptions o;
  if (!a.free.empty()) o.free = ParseFreeList(a.free);
  for (const auto& b : a.bounds) {
    const auto [key, range] = ParseBound(b);
    if (o.bounds.count(key)) throw InputError("--bound " + key + ": given twice");
    o.bounds[key] = range;
  }
  o.segment_length = a.segment;
  o.decimation = a.decimate;
  o.loss = ParseLoss(a.loss);
  o.loss_scale = a.loss_scale;
  o.y_scale = a.y_scale;
  o.continuity_weight = a.continuity_weight;
  if (a.initial_state == "auto") {
    o.initial_state = InitialState::kAuto;
  } else if (a.initial_state == "rest") {
    o.initial_state = InitialState::kRest;
  } else if (a.initial_state == "free") {
    o.initial_state = InitialState::kFree;
  } else {
    throw InputError("--initial-state: expected auto, rest or free, got '" + a.initial_state + "'");
  }
  if (a.strategy == "staged") {
    o.strategy = FitStrategy::kStaged;
  } else if (a.strategy == "direct") {
    o.strategy = FitStrategy::kDirect;
  } else {
    throw InputError("--strategy: expected staged or direct, got '" + a.strategy + "'");
  }
  if (a.method == "oe") {
    o.method = FitMethod::kOutputError;
  } else if (a.method == "idim") {
    o.method = FitMethod::kInverseModel;
  } else {
    throw InputError("--method: expected oe or idim, got '" + a.method + "'");
  }
  o.idim_cutoff_hz = a.idim_cutoff;
  o.pole_swap_restart = !a.no_pole_swap;
  o.design_starts = a.starts;
  o.max_iterations = a.max_iterations;
  o.num_threads = a.threads > 0 ? a.threads : std::max(1u, std::thread::hardware_concurrency());
  o.numeric_diff = a.numeric_diff;
  o.sim.max_step = a.max_step;
  o.min_fit_percent = a.min_fit;
  o.progress = a.quiet ? nullptr : &std::cerr;
  o.Validate();
  return o;
}

void RunFit(const FitArgs& a) {
  // Ceres logs through glog; its warnings (e.g. "Jacobian matrix is rank deficient" from the
  // covariance) are reported by the fit itself in plain words.
  FLAGS_minloglevel = google::GLOG_ERROR;
  const FitOptions options = MakeOptions(a);
  // Checked here, not by the refit: a weight it cannot use would otherwise surface after the whole
  // first fit, as an error about continuity_weight.
  if (a.tighten != 0.0 && !(a.tighten > 1.0 && std::isfinite(a.tighten))) {
    throw InputError("--tighten: expected a finite factor > 1 (0 = off), got " + FormatDouble(a.tighten));
  }
  if (a.tighten != 0.0 && !std::isfinite(a.tighten * options.continuity_weight)) {
    throw InputError("--tighten " + FormatDouble(a.tighten) + ": times --continuity-weight " +
                     FormatDouble(options.continuity_weight) + " the continuity weight is not finite");
  }
  ProfileOptions profile;
  if (a.profile_given) profile.keys = ParseProfileKeys(a.profile, options.CanonicalFree());
  profile.progress = a.quiet ? nullptr : &std::cerr;
  std::vector<std::string> inputs = a.logs;
  inputs.push_back(a.plant);
  inputs.insert(inputs.end(), a.validate.begin(), a.validate.end());
  if (!a.out.empty()) RefuseOverwrite(a.out, inputs);
  if (!a.report.empty()) RefuseOverwrite(a.report, inputs);
  // Outputs at one path would replace each other: the report the plant file, or a plot folder
  // take the name a file is to be written to.
  if (!a.report.empty() && !a.out.empty() && SameFile(a.report, a.out))
    throw InputError("--report: must differ from --out (" + a.out + ")");
  if (!a.plot.empty() && !a.out.empty() && SameFile(a.plot, a.out))
    throw InputError("--plot: must differ from --out (" + a.out + ")");
  if (!a.plot.empty() && !a.report.empty() && SameFile(a.plot, a.report))
    throw InputError("--plot: must differ from --report (" + a.report + ")");
  // Nor may --out or --report be one of the files --plot writes, nor a plot file an input.
  if (!a.plot.empty()) {
    std::vector<std::string> plotted = a.logs;
    plotted.insert(plotted.end(), a.validate.begin(), a.validate.end());
    for (const FitPlotNames& n : FitPlotFiles(a.plot, plotted)) {
      for (const std::string& f : {n.csv, n.png, n.svg, n.script}) {
        RefuseOverwrite(f, inputs);
        for (const auto& [flag, path] : {std::pair{"--out", a.out}, std::pair{"--report", a.report}}) {
          if (!path.empty() && SameFile(path, f)) {
            throw InputError(std::string(flag) + " " + path + ": is a file --plot " + a.plot +
                             " writes (the plots of " + n.stem + "); choose another " + flag + " or --plot");
          }
        }
      }
    }
  }
  // Fail fast: every output is checked writable before the fit starts.
  CheckOutputFile("--out", a.out);
  CheckOutputFile("--report", a.report);
  CheckOutputDir("--plot", a.plot);

  const PlantFile plant = ReadPlantFile(a.plant);
  // Every log is read and checked (units, sample rate, span) before any fitting starts.
  std::vector<LogData> logs = ReadLogs(a.logs, a.log_format, plant.params);
  std::vector<LogData> held_out = ReadLogs(a.validate, a.log_format, plant.params);
  std::vector<NamedLog> named;
  for (const auto& p : a.logs) named.push_back({"--log", p, Sha256File(p)});
  for (const auto& p : a.validate) named.push_back({"--validate", p, Sha256File(p)});
  RefuseRepeatedLogs(named);

  FitResult r = TightenContinuity(logs, Fit(logs, plant.params, options), a.tighten);
  ProfileLikelihood(logs, r, profile);
  // The fit reports its logs in the order given (or none, when it failed before scoring them).
  for (std::size_t i = 0; i < r.logs.size(); ++i) r.logs[i].sha256 = named[i].sha256;
  if (r.ok) {
    for (std::size_t i = 0; i < held_out.size(); ++i) {
      LogFitStats s = ScoreLog(held_out[i], r.params, options);
      s.sha256 = named[a.logs.size() + i].sha256;
      r.validation.push_back(std::move(s));
    }
  }
  if (!a.plot.empty()) {
    std::vector<LogData> all = logs;
    std::vector<LogFitStats> stats = r.logs;
    all.insert(all.end(), held_out.begin(), held_out.end());
    stats.insert(stats.end(), r.validation.begin(), r.validation.end());
    const PlotOutcome plots = WriteFitPlots(a.plot, all, stats);
    for (const auto& f : plots.files) r.notes.push_back("plot: wrote " + f);
    if (!plots.note.empty()) r.warnings.push_back("plot: " + plots.note);
  }
  const std::string report = FormatFitReport(r);
  // A failure to write one output never drops another: all are tried, then the failures reported.
  OutputWrites writes;
  if (!a.report.empty()) writes.Write([&] { WriteFileAtomic(a.report, report); });
  // --quiet with --report: the report goes to its file only (printed all the same if that failed,
  // so that it is never lost).
  if (!a.quiet || a.report.empty() || !writes.failures().empty()) {
    std::fputs(report.c_str(), stdout);
    std::fflush(stdout);
  }

  if (!r.ok) {
    // The report (and the plots) of a failed fit are written all the same: they show why it
    // failed. Only the fitted plant file, which would pass the estimate on, is withheld.
    const bool report_written = !a.report.empty() && writes.failures().empty();
    std::fprintf(stderr, "pneutune-identify: fit failed: %s%s%s\n", r.message.c_str(),
                 a.out.empty() ? "" : ("; " + a.out + " not written").c_str(),
                 report_written ? ("; the report, which says why, is in " + a.report).c_str() : "");
    SetExitCode(kFitFailedExit);
    writes.ThrowIfFailed();
    return;
  }
  if (!a.out.empty()) {
    nlohmann::json extra = plant.extra;
    nlohmann::json fit = FitSectionJson(r, std::string("pneutune-identify ") + kVersion);
    fit["initial_plant"] = {{"file", a.plant}, {"sha256", Sha256File(a.plant)}};
    // options.threads is what the fit ran with (--threads, or every core); beside it the cores
    // the machine has, so that a --threads above them shows.
    fit["options"]["threads_available"] = std::thread::hardware_concurrency();
    // How each log was read (units, separator, comments): per-log provenance.
    for (std::size_t i = 0; i < logs.size() && i < fit["logs"].size(); ++i)
      fit["logs"][i]["format"] = LogFormatJson(logs[i], a.log_format);
    for (std::size_t i = 0; i < held_out.size() && i < fit["validation"].size(); ++i)
      fit["validation"][i]["format"] = LogFormatJson(held_out[i], a.log_format);
    extra["fit"] = fit;
    writes.Write([&] {
      WritePlantFile(a.out, r.params, extra);
      std::printf("fit: wrote %s\n", a.out.c_str());
    });
  }
  writes.ThrowIfFailed();
  if (r.verdict != FitVerdict::kOk) {
    std::fprintf(stderr, "pneutune-identify: fit written but NOT TRUSTED (exit %d):\n", kFitNotTrustedExit);
    for (const auto& p : r.problems) std::fprintf(stderr, "  %s\n", p.c_str());
    SetExitCode(kFitNotTrustedExit);
  }
}

}  // namespace

void AddFitCommand(CLI::App& app) {
  auto a = std::make_shared<FitArgs>();
  auto* cmd = app.add_subcommand(
      "fit",
      "Fit friction and valve parameters to one or many logs (Ceres, automatic differentiation through "
      "the model): output error with multiple shooting (default) or the inverse model (--method idim)");
  cmd->footer(
      "Prints per-parameter estimates with standard errors and 95 % intervals, the correlation matrix, "
      "parameters at a bound, the parameters these logs cannot determine, and per-log fit % "
      "(100·(1 − ‖y − ŷ‖/‖y − mean y‖), ŷ the free-run replay from the fitted initial state). "
      "Progress (cost, gradient norm, time per iteration) goes to stderr.\n"
      "Exit codes: 0 fitted, verdict ok (converged, every log explained to its noise floor, no parameter "
      "at a bound, at least one determined); 3 fitted and written, but NOT TRUSTED (the report's "
      "'problem:' lines say why, 'try:' what to do); 2 bad input (files, flags, unusable logs); 4 the fit "
      "ran but does not follow a log (--out is not written, an existing file left as it was; --report and "
      "--plot are, to show why).\n"
      "Example: pneutune-identify fit --plant data/plants/paper-table2.json --log a.csv --log b.csv "
      "--out fit.json");
  cmd->add_option("--plant", a->plant, "Initial plant file (JSON, SI units); its values start the fit")
      ->required()
      ->type_name("INIT.json");
  cmd->add_option("--log", a->logs,
                  "Log to fit (CSV: t [s], u [V], y [m]; other units with --units); repeat for several logs")
      ->required()
      ->type_name("LOG.csv");
  cmd->add_option("--out", a->out, "Fitted plant file (JSON) with a \"fit\" section")->type_name("FIT.json");
  cmd->add_option("--free", a->free,
                  "Parameters to fit, comma-separated (default sigma0,sigma2,Fc,Fs,vs,T_air,K_air,u_bias). "
                  "Fs is fitted as dF = Fs - Fc >= 0; a fixed Fs keeps dF (Fs follows Fc)")
      ->type_name("k1,k2,...");
  cmd->add_option("--bound", a->bounds,
                  "Bounds of a free parameter in SI units, e.g. sigma2=100:300 (either side may be empty)")
      ->type_name("KEY=LO:HI");
  AddLogReadOptions(cmd, a->log_format);
  cmd->add_option("--validate", a->validate, "Held-out log scored with the fitted parameters (repeatable)")
      ->type_name("LOG.csv");
  cmd->add_option(
         "--plot", a->plot,
         "Directory for plots (PNG, and SVG beside it, via gnuplot) of measured vs fitted y and residuals")
      ->type_name("DIR");
  cmd->add_option("--report", a->report, "Also write the printed report to this file")->type_name("FILE");
  cmd->add_option("--method", a->method,
                  "oe: output error, simulated vs logged y (multiple shooting); idim: inverse model, the "
                  "force balance along the low-passed measured motion (equation error, as IDIM-LS)")
      ->capture_default_str();
  cmd->add_option("--idim-cutoff", a->idim_cutoff,
                  "idim: cut-off of the zero-phase position filter [Hz]; 0 = min(100 Hz, sample rate/10)")
      ->capture_default_str();
  cmd->add_option("--segment", a->segment, "Multiple-shooting segment length [s]; 0 = single shooting")
      ->capture_default_str();
  cmd->add_option("--decimate", a->decimate,
                  "Use every k-th sample as a residual (every sample is simulated); idim: residuals at "
                  "least k samples apart (they are already every floor(f_s/f_c)-th)")
      ->capture_default_str();
  cmd->add_option("--loss", a->loss, "Robust loss on each y residual: none, huber, cauchy")
      ->capture_default_str();
  cmd->add_option("--loss-scale", a->loss_scale, "Robust-loss threshold [m]")->capture_default_str();
  cmd->add_option("--y-scale", a->y_scale, "Residual unit [m] (numerical scaling)")->capture_default_str();
  cmd->add_option("--continuity-weight", a->continuity_weight,
                  "Stiffness of the segment continuity residuals")
      ->capture_default_str();
  cmd->add_option(
         "--tighten", a->tighten,
         "After convergence, refit with the continuity weight multiplied by this factor (e.g. 30): "
         "the segments then act as one trajectory, and the estimates and standard errors reach "
         "those of a single-shooting fit (2-5x smaller on closed-loop logs; costs 2-3 more iterations). "
         "Measured over 40 noise seeds, sigma0's 95 % interval then held in 87.5 % of them")
      ->type_name("FACTOR");
  auto* profile_option = cmd->add_option(
      "--profile", a->profile,
      "After the fit, profile-likelihood 95 % intervals for these free parameters (comma-separated, or "
      "all): each parameter held at trial values on either side, the others and the start states refitted, "
      "until the cost has risen by 1.9207 residual variances. Asymmetric where the cost is, open at a bound "
      "that comes first, and not relying on the linearization; 2-7 refits per parameter on the shipped logs");
  profile_option->type_name("NAMES|all");
  cmd->add_option("--initial-state", a->initial_state,
                  "auto: per log, rest unless its first 5 ms show motion, then free; rest: at rest with the "
                  "valve settled (y0, p0 fitted); free: in motion (y0, v0, p0 fitted, friction sliding)")
      ->capture_default_str();
  cmd->add_option("--strategy", a->strategy,
                  "staged: valve+viscous, then Coulomb/Stribeck, then film; direct: everything at once")
      ->capture_default_str();
  cmd->add_option("--starts", a->starts,
                  "Design starts (a Halton design within x/÷2 of the start) scored before the fit; the best "
                  "one that beats the start is raced against it in the first stage (0 = off)")
      ->capture_default_str();
  cmd->add_flag("--no-pole-swap", a->no_pole_swap,
                "Do not restart from the point with valve and mechanical poles swapped");
  cmd->add_option("--max-iterations", a->max_iterations, "Ceres iterations per stage")
      ->type_name("N")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads,
                  "Threads for the residual evaluation (0 = all cores; more than the cores is taken, with a "
                  "note; the fit "
                  "section records options.threads and options.threads_available)")
      ->type_name("N")
      ->capture_default_str();
  cmd->add_option("--max-step", a->max_step, "Longest simulator sub-step [s]")->capture_default_str();
  cmd->add_option("--min-fit", a->min_fit, "A log fitted worse than this [%] makes the fit fail")
      ->capture_default_str();
  cmd->add_flag("--numeric-diff", a->numeric_diff,
                "Central numeric differences instead of Jets (slow; for comparison)");
  cmd->add_flag("--quiet", a->quiet,
                "No progress on stderr; the report is still printed, unless --report takes it (then only "
                "that file has it)");
  cmd->callback([a, profile_option] {
    a->profile_given = profile_option->count() > 0;
    RunFit(*a);
  });
}

}  // namespace pneutune::app
