// SPDX-License-Identifier: MIT
// `pneutune-tune export`: a gains file → a C99 header for the DSP firmware (and optionally a
// normalized JSON copy), with the provenance of the source file.

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "commands.h"
#include "option_flags.h"
#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/export_c_source.h"
#include "pneutune/io/export_header.h"
#include "pneutune/io/fit_sampling.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/output_path.h"
#include "pneutune/io/params_json.h"
#include "pneutune/io/sha256.h"
#include "pneutune/sim/experiment.h"
#include "pneutune/version.h"

namespace pneutune::app {
namespace {

struct ExportArgs {
  std::string gains, header, json, plant, c_source, prefix = "PNEUTUNE_", guard;
  std::optional<double> dt;
  bool float_literals = false;
  bool quiet = false;
};

// A number of the tuning experiment (tuning.experiment.<key> of a tuned file), if any.
std::optional<double> TunedExperimentNumber(const GainsFile& g, const char* key) {
  const nlohmann::json& t = g.extra;
  if (!t.contains("tuning") || !t["tuning"].is_object()) return std::nullopt;
  const nlohmann::json& tu = t["tuning"];
  if (!tu.contains("experiment") || !tu["experiment"].is_object()) return std::nullopt;
  const nlohmann::json& x = tu["experiment"];
  if (!x.contains(key)) return std::nullopt;
  // A key that is there but no number (a string, null) is refused, not taken for "untuned".
  return JsonObjectReader(x, g.path, "tuning.experiment").Number(key);
}

// The sample period the gains were tuned at (tuning.experiment.dt_s of a tuned file), if any.
std::optional<double> TunedDt(const GainsFile& g) {
  const std::optional<double> dt = TunedExperimentNumber(g, "dt_s");
  if (dt && !(std::isfinite(*dt) && *dt > 0.0)) {
    throw InputError(g.path + ": tuning.experiment.dt_s: expected a sample period > 0 [s], got " +
                     FormatDouble(*dt));
  }
  return dt;
}

// When the envelope of PPC-SMC starts: the tuning experiment's step time, else simulate's default.
double EnvelopeStart(const GainsFile& g) {
  const std::optional<double> t = TunedExperimentNumber(g, "step_time_s");
  if (t && !(std::isfinite(*t) && *t >= 0.0)) {
    throw InputError(g.path + ": tuning.experiment.step_time_s: expected a time >= 0 [s], got " +
                     FormatDouble(*t));
  }
  return t ? *t : Experiment{}.step_time;
}

void RunExport(const ExportArgs& a) {
  if (a.header.empty() && a.json.empty() && a.c_source.empty())
    throw InputError("export: nothing to write (give --header, --json and/or --c-source)");
  if (!a.c_source.empty() && a.plant.empty()) {
    throw InputError(
        "--c-source: needs --plant, the plant file the controller's model copy assumes (its "
        "DAC limits, and for ppc-smc and pi-d the inner loop's model)");
  }
  std::vector<std::string> inputs = {a.gains};
  if (!a.plant.empty()) inputs.push_back(a.plant);
  if (!a.header.empty()) RefuseOverwrite(a.header, inputs);
  if (!a.json.empty()) RefuseOverwrite(a.json, inputs);
  if (!a.header.empty() && a.header == a.json)
    throw InputError("--json: must differ from --header (" + a.header + ")");
  CheckOutputFile("--header", a.header);
  CheckOutputFile("--json", a.json);
  CheckOutputDir("--c-source", a.c_source);
  if (!a.c_source.empty()) {
    for (const std::string& c_file : {ControllerHeaderPath(a.c_source), ControllerSourcePath(a.c_source)}) {
      RefuseOverwrite(c_file, inputs);
      for (const auto& [flag, path] : {std::pair{"--header", a.header}, std::pair{"--json", a.json}}) {
        if (!path.empty() && SameFile(path, c_file)) {
          throw InputError(std::string(flag) + " " + path + ": is a file that --c-source " + a.c_source +
                           " writes; choose another name");
        }
      }
    }
  }

  const GainsFile gains = ReadGainsFile(a.gains);
  ExportProvenance prov;
  prov.source = a.gains;
  prov.source_sha256 = Sha256File(a.gains);
  prov.date_utc = UtcDateNow();
  prov.tool_version = std::string("pneutune-tune ") + kVersion;
  PlantFile plant;
  if (!a.plant.empty()) {
    plant = ReadPlantFile(a.plant);
    prov.model = a.plant;
    prov.model_sha256 = Sha256File(a.plant);
  }
  ExportOptions opt;
  opt.prefix = a.prefix;
  opt.guard = a.guard;
  opt.float_literals = a.float_literals;
  // The discrete filters and the model copy are built for one sample period: the one the gains
  // were tuned at unless --dt says otherwise (then warn: the gains were not tuned for it).
  const std::optional<double> tuned_dt = TunedDt(gains);
  if (a.dt) {
    opt.dt = *a.dt;
    prov.dt_source = "--dt";
    if (tuned_dt && *tuned_dt != *a.dt) {
      std::fprintf(stderr, "export: warning: --dt %s s differs from the %s s the gains were tuned at (%s)\n",
                   FormatDouble(*a.dt).c_str(), FormatDouble(*tuned_dt).c_str(), a.gains.c_str());
    }
  } else if (tuned_dt) {
    opt.dt = *tuned_dt;
    prov.dt_source = "tuning.experiment.dt_s of the gains file";
    const nlohmann::json& tu = gains.extra["tuning"];
    if (tu.contains("experiment_origin") && tu["experiment_origin"].is_object() &&
        tu["experiment_origin"].contains("dt_s") && tu["experiment_origin"]["dt_s"].is_string()) {
      prov.dt_source += " (" + tu["experiment_origin"]["dt_s"].get<std::string>() + ")";
    }
  } else {
    prov.dt_source = "default of simulate and compare; not a tuned file";
  }
  // The stage's DSP runs at the rate of the logs the model copy was fitted to: a header for
  // another rate discretises the filters and the model copy wrongly, so refuse it unless --dt
  // says so explicitly; an untuned file takes that rate.
  if (!a.plant.empty() && !a.dt && plant.extra.contains("fit")) {
    const FitSampling s = ReadFitSampling(plant.extra.at("fit"), a.plant);
    if (s.dt_s && tuned_dt && std::abs(*s.dt_s - *tuned_dt) > 0.01 * *s.dt_s) {
      throw InputError("export: " + a.gains + " was tuned at dt " + FormatDouble(*tuned_dt) + " s, but " +
                       a.plant + "'s fitted logs were sampled at " + FormatDouble(*s.dt_s) +
                       " s: tune again at the stage's rate, or give --dt to export for it anyway");
    }
    if (s.dt_s && !tuned_dt) {
      opt.dt = *s.dt_s;
      prov.dt_source = "the median sample interval of " + s.source;
    }
  }
  const PlantParams<double>* model = a.plant.empty() ? nullptr : &plant.params;
  // The library options that export's flags set, for errors (option_flags.h).
  constexpr OptionFlag kExportFlags[] = {
      {"dt", "--dt"}, {"float_literals", "--float"}, {"prefix", "--prefix"}, {"guard", "--guard"}};
  const std::string header =
      NamingFlags(kExportFlags, [&] { return MakeGainsHeader(gains.spec, prov, opt, model); });

  const std::vector<ExportedConstant> constants = ExportedConstants(gains.spec, model, opt);
  CSource c_files;
  CSourceOptions c_opt;
  if (!a.c_source.empty()) {
    c_opt.dt = opt.dt;
    c_opt.t_envelope = EnvelopeStart(gains);
    c_opt.single_precision = a.float_literals;
    c_files = MakeControllerCSource(gains.spec, *model, prov, c_opt);
  }

  // Results, printed with or without --quiet (export has no progress to silence). The outputs are
  // independent: a failure to write one never drops the other.
  std::printf("export: %s gains from %s (SHA-256 %s)\n", std::string(gains.spec.name()).c_str(),
              a.gains.c_str(), prov.source_sha256.c_str());
  OutputWrites writes;
  if (!a.json.empty()) {
    nlohmann::json extra = gains.extra;
    nlohmann::json e = nlohmann::json::object();
    e["source"] = prov.source;
    e["source_sha256"] = prov.source_sha256;
    if (model != nullptr) {
      e["model"] = prov.model;
      e["model_sha256"] = prov.model_sha256;
    }
    e["dt_s"] = opt.dt;
    e["dt_source"] = prov.dt_source;
    e["float_literals"] = opt.float_literals;
    e["date_utc"] = prov.date_utc;
    e["tool_version"] = prov.tool_version;
    nlohmann::json values = nlohmann::json::object();
    for (const auto& c : constants) {
      if (c.flag) {
        values[c.macro] = static_cast<int>(c.value);
      } else {
        values[c.macro] = c.value;
      }
    }
    e["header_constants"] = values;
    if (!a.header.empty()) e["header"] = a.header;
    extra["export"] = e;
    writes.Write([&] {
      WriteGainsFile(a.json, gains.spec, extra);
      std::printf("export: wrote %s\n", a.json.c_str());
    });
  }
  if (!a.header.empty()) {
    writes.Write([&] {
      WriteFileAtomic(a.header, header);
      std::printf("export: wrote %s (%zu constants%s, %s literals, dt %s s, guard %s)\n", a.header.c_str(),
                  constants.size(), model != nullptr ? " with the model copy" : "",
                  a.float_literals ? "float" : "double", FormatDouble(opt.dt).c_str(),
                  (a.guard.empty() ? a.prefix + "GAINS_H" : a.guard).c_str());
    });
  }
  if (!a.c_source.empty()) {
    writes.Write([&] {
      WriteControllerCSource(a.c_source, c_files, "--c-source");
      std::printf("export: wrote %s and %s (%s controller, dt %s s%s)\n",
                  ControllerHeaderPath(a.c_source).c_str(), ControllerSourcePath(a.c_source).c_str(),
                  std::string(gains.spec.name()).c_str(), FormatDouble(c_opt.dt).c_str(),
                  gains.spec.kind() == ControllerKind::kPpcSmc
                      ? (", envelope from t = " + FormatDouble(c_opt.t_envelope) + " s").c_str()
                      : "");
    });
  }
  writes.ThrowIfFailed();
}

}  // namespace

void AddExportCommand(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  auto* cmd = app.add_subcommand(
      "export",
      "Export a gains file as a C99 header for the DSP firmware (and optionally as normalized JSON)");
  cmd->footer(
      "The header has an include guard, one #define per constant (unit and paper symbol in a comment) and "
      "the provenance (source files, SHA-256, sample period, date, tool version). Values are exported as the "
      "controller uses them (h_d in rad/s, accelerations in m/s^2); with --plant the header also holds every "
      "constant of the inner loop's model copy (<prefix>MODEL_*), so firmware built from it alone computes "
      "the u the simulator does. Switches (<prefix>ANTI_WINDUP, ...) are int 0/1 for #if. "
      "With --c-source DIR (needs --plant) it also writes the controller itself as C99, "
      "pneutune_controller.h "
      "and pneutune_controller.c (pneutune_ctrl_reset, pneutune_ctrl_step: u per sample; double, or float "
      "with "
      "-DPNEUTUNE_SINGLE_PRECISION=1), bit for bit the simulator's controller in double (docs/deployment.md, "
      "\"Deploying to the DSP\"). SOURCE_DATE_EPOCH fixes the date for reproducible output.\n"
      "Example: pneutune-tune export --gains data/gains/default-ppc-smc.json --plant "
      "data/plants/paper-table2.json --header gains.h --json gains.json --c-source dsp");
  cmd->add_option("--gains", args->gains, "Gains file to export")->required()->type_name("G.json");
  cmd->add_option("--header", args->header, "C header to write")->type_name("gains.h");
  cmd->add_option(
         "--json", args->json,
         "Also write the gains as JSON, with an \"export\" section (provenance and the header's constants)")
      ->type_name("out.json");
  cmd->add_option("--c-source", args->c_source,
                  "Also write the controller as C99 into this folder (created if missing): "
                  "pneutune_controller.h and pneutune_controller.c, for the controller the gains file names")
      ->type_name("DIR");
  cmd->add_option("--plant", args->plant,
                  "Also export the constants of the controller's model copy (the plant file it assumes, e.g. "
                  "the fitted "
                  "one), as <prefix>MODEL_*")
      ->type_name("P.json");
  cmd->add_option("--dt", args->dt,
                  "Sample period the firmware runs the controller at [s] (default: the gains file's "
                  "tuning.experiment.dt_s, else 1e-4 as simulate and compare)")
      ->type_name("S");
  cmd->add_flag(
      "--float", args->float_literals,
      "Write the real constants as float literals (f suffix, nearest float) for single-precision DSPs; with "
      "--c-source, float is also the C controller's default precision");
  cmd->add_option("--prefix", args->prefix, "Prefix of every macro (default PNEUTUNE_)")->type_name("PREFIX");
  cmd->add_option("--guard", args->guard, "Include guard (default <prefix>GAINS_H)")->type_name("NAME");
  cmd->add_flag("--quiet", args->quiet,
                "No progress on stderr (the results are still printed; export has no progress)");
  cmd->callback([args] { RunExport(*args); });
}

}  // namespace pneutune::app
