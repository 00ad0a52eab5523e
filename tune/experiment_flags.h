// SPDX-License-Identifier: MIT
#pragma once
// The experiment flags (--experiment and its overrides --dt, --step, --reference, --quantization,
// ...) of the commands that run one experiment per gain set: simulate and compare share them.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "pneutune/io/fit_sampling.h"
#include "pneutune/io/params_json.h"
#include "pneutune/sim/experiment.h"

namespace pneutune::app {

struct ExperimentFlags {
  std::string experiment;
  std::optional<double> dt, duration, step, step_time, rise_time, noise, quantization, valve_noise, band,
      band_m, steady_window;
  std::optional<std::uint64_t> seed;
  std::string reference, trajectory, metrics_signal;
};

/// Registers --experiment and every override on `cmd` (SI units, defaults of the paper's §5 experiment).
void AddExperimentOptions(CLI::App* cmd, ExperimentFlags& f);

/// The experiment file (or the defaults) with the flags applied, validated by the experiment
/// reader with its messages. Throws InputError.
Experiment BuildExperiment(const ExperimentFlags& f);

/// What set a key of the experiment: `flag` when given, else the experiment file when it has the
/// key, else "" (the default applies).
std::string GivenBy(bool flag_given, const std::string& flag, const std::string& experiment_file,
                    const std::string& key);

/// The experiment's dt and LVDT noise defaulted to the fitted plant's logs (io/fit_sampling.h)
/// where neither a flag nor the experiment file set them; `fit` is the plant file's fit section
/// (null: none), `plant_path` names it. Prints a note to stderr when a value was taken from the logs
/// (unless quiet). Returns where each came from.
ExperimentOrigin DefaultToFittedLogs(Experiment& x, bool dt_flag, bool noise_flag,
                                     const std::string& experiment_file, const nlohmann::json& fit,
                                     const std::string& plant_path, const std::string& command, bool quiet);

/// The fit section the sampling defaults come from: the plant's, else the model copy's (the logs
/// were taken on the stage both describe); null when neither was fitted. `source` names its file.
struct SamplingFit {
  nlohmann::json fit;
  std::string source;
};
SamplingFit FitForSampling(const PlantFile& plant, const std::string& plant_path, const PlantFile& model,
                           const std::string& model_path);

/// The files the flags read (--experiment, --trajectory): outputs must not overwrite them.
std::vector<std::string> ExperimentInputs(const ExperimentFlags& f);

}  // namespace pneutune::app
