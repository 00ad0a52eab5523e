// SPDX-License-Identifier: MIT
#include "experiment_flags.h"

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string_view>
#include <utility>

#include "pneutune/io/error.h"
#include "pneutune/io/experiment_json.h"
#include "pneutune/io/json_fields.h"

namespace pneutune::app {

void AddExperimentOptions(CLI::App* cmd, ExperimentFlags& f) {
  cmd->add_option("--experiment", f.experiment,
                  "Experiment JSON (dt_s, duration_s, step_m, ...); the flags below override it")
      ->type_name("E.json");
  cmd->add_option("--dt", f.dt, "Sample period [s] (default 1e-4)")->type_name("S");
  cmd->add_option("--duration", f.duration, "Run length [s] (default 3)")->type_name("S");
  cmd->add_option("--step", f.step, "Step amplitude [m] (default 1e-3; negative steps allowed)")
      ->type_name("M");
  cmd->add_option("--step-time", f.step_time, "Step time, also the envelope start [s] (default 1)")
      ->type_name("S");
  cmd->add_option("--reference", f.reference, "Reference shape: step, smooth-step or trajectory")
      ->type_name("SHAPE");
  cmd->add_option("--rise-time", f.rise_time, "smooth-step: duration of the quintic ramp [s] (default 0.05)")
      ->type_name("S");
  cmd->add_option("--trajectory", f.trajectory, "Reference trajectory CSV with columns t [s], r [m]")
      ->type_name("R.csv");
  cmd->add_option("--noise", f.noise, "LVDT noise RMS [m] (default 1e-6; 0 = none)")->type_name("M");
  cmd->add_option("--quantization", f.quantization, "LVDT resolution [m] (default 0 = none)")->type_name("M");
  cmd->add_option("--valve-noise", f.valve_noise, "Valve voltage noise RMS [V] (default 0)")->type_name("V");
  cmd->add_option("--seed", f.seed, "Noise seed (default 1)")->type_name("N");
  cmd->add_option("--settling-band", f.band, "Settling band, fraction of |step| (default 0.02)")
      ->type_name("F");
  cmd->add_option("--settling-band-m", f.band_m, "Absolute settling band [m] (overrides --settling-band)")
      ->type_name("M");
  cmd->add_option("--steady-window", f.steady_window, "Steady-state window at the end [s] (default 0.5)")
      ->type_name("S");
  cmd->add_option("--metrics-signal", f.metrics_signal,
                  "Score the true y (\"true\", default) or the measured y")
      ->type_name("true|measured");
}

Experiment BuildExperiment(const ExperimentFlags& a) {
  Experiment x;
  if (!a.experiment.empty()) x = ReadExperimentFile(a.experiment);
  // Overrides go through the same JSON reader so that they are validated with the same messages.
  nlohmann::json j = nlohmann::json::object();
  if (a.dt) j["dt_s"] = *a.dt;
  if (a.duration) j["duration_s"] = *a.duration;
  if (a.step) j["step_m"] = *a.step;
  if (a.step_time) j["step_time_s"] = *a.step_time;
  if (a.rise_time) j["rise_time_s"] = *a.rise_time;
  if (a.noise) j["lvdt_noise_rms_m"] = *a.noise;
  if (a.quantization) j["lvdt_quantization_m"] = *a.quantization;
  if (a.valve_noise) j["valve_noise_rms_V"] = *a.valve_noise;
  if (a.seed) j["seed"] = *a.seed;
  if (a.band) j["settling_band"] = *a.band;
  if (a.band_m) j["settling_band_m"] = *a.band_m;
  if (a.steady_window) j["steady_window_s"] = *a.steady_window;
  if (!a.reference.empty()) j["reference"] = a.reference;
  if (!a.trajectory.empty()) j["trajectory_csv"] = a.trajectory;
  if (!a.metrics_signal.empty()) j["metrics_signal"] = a.metrics_signal;
  // The reader names its keys; a value that came from a flag is reported by the flag.
  static constexpr std::pair<std::string_view, std::string_view> kFlagOfKey[] = {
      {"dt_s", "--dt"},
      {"duration_s", "--duration"},
      {"step_m", "--step"},
      {"step_time_s", "--step-time"},
      {"rise_time_s", "--rise-time"},
      {"lvdt_noise_rms_m", "--noise"},
      {"lvdt_quantization_m", "--quantization"},
      {"valve_noise_rms_V", "--valve-noise"},
      {"seed", "--seed"},
      {"settling_band_m", "--settling-band-m"},
      {"settling_band", "--settling-band"},
      {"steady_window_s", "--steady-window"},
      {"reference", "--reference"},
      {"trajectory_csv", "--trajectory"},
      {"metrics_signal", "--metrics-signal"}};
  const std::string source = "command line (experiment flags)";
  try {
    return ExperimentFromJson(j, source, "", x);
  } catch (const InputError& e) {
    const std::string_view what = e.what();
    for (const auto& [key, flag] : kFlagOfKey) {
      const std::string prefix = source + ": " + std::string(key) + ":";
      if (what.substr(0, prefix.size()) == prefix && j.contains(std::string(key))) {
        throw InputError(std::string(flag) + std::string(what.substr(prefix.size() - 1)));
      }
    }
    throw;
  }
}

std::string GivenBy(bool flag_given, const std::string& flag, const std::string& experiment_file,
                    const std::string& key) {
  if (flag_given) return flag;
  if (experiment_file.empty()) return "";
  const nlohmann::json j = ReadJsonFile(experiment_file);  // already read once: known to parse
  return j.is_object() && j.contains(key) ? "the experiment file " + experiment_file : "";
}

ExperimentOrigin DefaultToFittedLogs(Experiment& x, bool dt_flag, bool noise_flag,
                                     const std::string& experiment_file, const nlohmann::json& fit,
                                     const std::string& plant_path, const std::string& command, bool quiet) {
  const FitSampling s = ReadFitSampling(fit, plant_path);
  const ExperimentOrigin o =
      ApplyFitSampling(x, s, GivenBy(dt_flag, "--dt", experiment_file, "dt_s"),
                       GivenBy(noise_flag, "--noise", experiment_file, "lvdt_noise_rms_m"));
  if (!quiet && o.dt.rfind("the median", 0) == 0) {
    std::fprintf(stderr, "%s: sample period %s s, as %s's logs (--dt overrides)\n", command.c_str(),
                 FormatDouble(x.dt).c_str(), plant_path.c_str());
  }
  if (!quiet && o.dt.rfind("default (1e-4 s): ", 0) == 0) {
    std::fprintf(stderr, "%s: warning: sample period left at 1e-4 s: %s; give --dt\n", command.c_str(),
                 s.note.c_str());
  }
  if (!quiet && o.noise.rfind("the median", 0) == 0) {
    std::fprintf(stderr, "%s: LVDT noise %s m RMS, as the fit estimated on %s's logs (--noise overrides)\n",
                 command.c_str(), FormatDouble(x.lvdt_noise_rms).c_str(), plant_path.c_str());
  }
  return o;
}

SamplingFit FitForSampling(const PlantFile& plant, const std::string& plant_path, const PlantFile& model,
                           const std::string& model_path) {
  if (plant.extra.contains("fit")) return {plant.extra.at("fit"), plant_path};
  if (!model_path.empty() && model.extra.contains("fit")) return {model.extra.at("fit"), model_path};
  return {nlohmann::json(), plant_path};
}

std::vector<std::string> ExperimentInputs(const ExperimentFlags& f) {
  std::vector<std::string> in;
  if (!f.experiment.empty()) {
    in.push_back(f.experiment);
    // The trajectory an experiment file names (relative to the file) is an input too. A file
    // that cannot be read here is reported by the experiment reader, with its line and key.
    try {
      const nlohmann::json j = ReadJsonFile(f.experiment);
      if (j.is_object() && j.contains("trajectory_csv") && j.at("trajectory_csv").is_string()) {
        std::filesystem::path p(j.at("trajectory_csv").get<std::string>());
        if (p.is_relative()) p = std::filesystem::path(f.experiment).parent_path() / p;
        in.push_back(p.string());
      }
    } catch (const InputError&) {
    }
  }
  if (!f.trajectory.empty()) in.push_back(f.trajectory);
  return in;
}

}  // namespace pneutune::app
