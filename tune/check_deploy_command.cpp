// SPDX-License-Identifier: MIT
// `pneutune-tune check-deploy`: from a log recorded on the stage, is the deployed controller the
// one that was tuned, and does the stage behave as tuned? The checks live in tune/deploy_check.h;
// this file parses the flags, prints the verdict and maps it to the exit code.

#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "option_flags.h"
#include "pneutune/app/log_options.h"
#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/output_path.h"
#include "pneutune/io/params_json.h"
#include "pneutune/tune/deploy_check.h"
#include "pneutune/tune/deploy_report.h"
#include "pneutune/version.h"

namespace pneutune::app {
namespace {

/// Exit codes of check-deploy beyond the common ones (command_line.h, README.md "Exit codes").
constexpr int kExitControllerDiffers = 5;
constexpr int kExitBehavesDifferently = 6;

struct CheckDeployArgs {
  std::string gains, plant, model, log, report, reference, precision = "double", reset_at = "y0";
  std::optional<double> dt, rise_time, step_time;
  double u_quantization = 0.0;
  LogReadArgs log_format;
  bool quiet = false;
};

void RunCheckDeploy(const CheckDeployArgs& a) {
  std::vector<std::string> inputs = {a.gains, a.plant, a.log};
  if (!a.model.empty()) inputs.push_back(a.model);
  if (!a.report.empty()) RefuseOverwrite(a.report, inputs);
  CheckOutputFile("--report", a.report);  // fail fast: before the replay and the prediction

  tune::DeployCheckOptions o;
  if (a.precision == "float") {
    o.precision = tune::FirmwarePrecision::kFloat;
  } else if (a.precision != "double") {
    throw InputError("--firmware-precision: expected double or float, got '" + a.precision + "'");
  }
  if (a.reference == "step") {
    o.reference = ReferenceShape::kStep;
  } else if (a.reference == "smooth-step") {
    o.reference = ReferenceShape::kSmoothStep;
  } else if (!a.reference.empty()) {
    throw InputError("--reference: expected step or smooth-step, got '" + a.reference + "'");
  }
  if (a.reset_at != "y0" && a.reset_at != "r0") {
    throw InputError("--reset-at: expected y0 or r0, got '" + a.reset_at + "'");
  }
  o.reset_at_reference = a.reset_at == "r0";
  o.dt = a.dt;
  o.rise_time = a.rise_time;
  o.step_time = a.step_time;
  o.u_quantization = a.u_quantization;

  const GainsFile gains = ReadGainsFile(a.gains);
  const PlantFile plant = ReadPlantFile(a.plant);
  // The controller's model copy: --model, else the plant, as simulate and compare choose it.
  const PlantFile model = a.model.empty() ? plant : ReadPlantFile(a.model);
  const LogData log = ReadLogs({a.log}, a.log_format, model.params).front();

  constexpr OptionFlag kFlags[] = {{"dt", "--dt"},
                                   {"rise_time", "--rise-time"},
                                   {"step_time", "--step-time"},
                                   {"u_quantization", "--u-quantization"},
                                   {"reference", "--reference"}};
  const tune::DeployCheckResult r =
      NamingFlags(kFlags, [&] { return tune::CheckDeploy(log, gains, plant.params, model.params, o); });

  // --quiet only silences progress (check-deploy has none): the verdict is always printed.
  std::fputs(tune::DeployCheckText(r).c_str(), stdout);
  // The verdict is printed before the report is written: a report that cannot be written (exit 2)
  // still leaves the verdict on the console.
  if (!a.report.empty()) {
    nlohmann::json j = tune::DeployCheckJson(r);
    j["inputs"] = {{"gains", a.gains},
                   {"plant", a.plant},
                   {"model", a.model.empty() ? a.plant : a.model},
                   {"log", a.log},
                   {"log_format", LogFormatJson(log, a.log_format)}};
    j["tool_version"] = std::string("pneutune-tune ") + kVersion;
    WriteFileAtomic(a.report, DumpJson(j) + "\n");
  }
  if (!a.report.empty()) std::printf("check-deploy: wrote %s\n", a.report.c_str());
  switch (r.verdict) {
    case tune::DeployVerdict::kAgrees:
      break;
    case tune::DeployVerdict::kControllerDiffers:
      SetExitCode(kExitControllerDiffers);
      break;
    case tune::DeployVerdict::kPredictionFailed:
      SetExitCode(1);
      break;
    case tune::DeployVerdict::kBehavesDifferently:
      SetExitCode(kExitBehavesDifferently);
      break;
  }
}

}  // namespace

void AddCheckDeployCommand(CLI::App& app) {
  auto a = std::make_shared<CheckDeployArgs>();
  auto* cmd = app.add_subcommand(
      "check-deploy",
      "Check, from a log recorded on the stage (t, r, u, y), that the deployed controller is the tuned one: "
      "replay the gains' controller along the logged r and y and compare its u with the logged u; check the "
      "sample period; compare the response with the closed-loop prediction on the plant");
  cmd->footer(
      "The controller is reset at rest at the log's first y (--reset-at r0: at the logged first r) and sees "
      "the logged r (r' = r'' = 0 for a step; "
      "the "
      "simulator's quintic for --reference smooth-step) and the logged y. Tolerance on u: half the last "
      "printed "
      "digit of the logged u (inferred from its values), + half --u-quantization, + with "
      "--firmware-precision "
      "float a bound measured on the log (4 x the largest |u_float - u_double| of the controller replayed in "
      "both). The period: the log's median against --dt, else the gains' tuning.experiment.dt_s, else 1e-4 s "
      "(more than 0.5 % apart: wrong rate). Behaviour (log and prediction scored on the measured y): "
      "settling "
      "time within max(10 %, 10 ms), steady-state error within max(50 %, band/10), ITAE within 20 %, the PPC "
      "envelope held if predicted held.\n"
      "Exit codes: 0 the controller matches and the stage behaves as tuned; 5 the controller differs (or the "
      "sample rate is wrong); 6 the controller matches but the stage behaves differently; 1 the prediction "
      "diverged; 2 bad input.\n"
      "Example: pneutune-tune check-deploy --gains tuned.json --plant data/plants/paper-table2.json --log "
      "hw.csv --report check.json");
  cmd->add_option("--gains", a->gains, "Gains file of the tuned controller")->required()->type_name("G.json");
  cmd->add_option("--plant", a->plant, "Plant the prediction simulates (plant JSON)")
      ->required()
      ->type_name("P.json");
  cmd->add_option(
         "--log", a->log,
         "Log recorded on the stage with the deployed controller: columns t, r, u, y (other names and "
         "units with --columns, --units)")
      ->required()
      ->type_name("LOG.csv");
  cmd->add_option(
         "--model", a->model,
         "Plant the controller's own copy assumes (friction copy, valve inverse, limits); default --plant")
      ->type_name("M.json");
  cmd->add_option("--report", a->report, "Write the result as JSON")->type_name("R.json");
  cmd->add_option(
         "--firmware-precision", a->precision,
         "Arithmetic of the deployed controller: double (default) or float (widens the tolerance by a "
         "measured float bound)")
      ->type_name("double|float");
  cmd->add_option(
         "--dt", a->dt,
         "Sample period the controller was built for [s] (default: the gains' tuning.experiment.dt_s, "
         "else 1e-4)")
      ->type_name("S");
  cmd->add_option(
         "--reference", a->reference,
         "How the reference was generated: step or smooth-step (default: the gains' tuning.experiment, "
         "else step)")
      ->type_name("SHAPE");
  cmd->add_option(
         "--rise-time", a->rise_time,
         "smooth-step: duration of the quintic ramp [s] (default: the gains' tuning.experiment, else 0.05)")
      ->type_name("S");
  cmd->add_option(
         "--step-time", a->step_time,
         "Time of the step in the log's clock [s] (default: the first sample where r leaves its first "
         "value; smooth-step: the sample before it)")
      ->type_name("S");
  cmd->add_option(
         "--u-quantization", a->u_quantization,
         "DAC step of the logged u [V] when the log prints more digits than the DAC resolves (default 0)")
      ->type_name("V");
  cmd->add_option("--reset-at", a->reset_at,
                  "Where the controller is reset at rest: y0, the log's first y (default), or r0, the logged "
                  "first r (as simulate does: check its noisy logs with r0)")
      ->type_name("y0|r0");
  AddLogReadOptions(cmd, a->log_format);
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr (the verdict is still printed)");
  cmd->callback([a] { RunCheckDeploy(*a); });
}

}  // namespace pneutune::app
