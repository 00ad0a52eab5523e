// SPDX-License-Identifier: MIT
#pragma once
// The experiment flags (--experiment and its overrides --dt, --step, --reference, --quantization,
// ...) of the commands that run one experiment per gain set: simulate and compare share them.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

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

/// The files the flags read (--experiment, --trajectory): outputs must not overwrite them.
std::vector<std::string> ExperimentInputs(const ExperimentFlags& f);

}  // namespace pneutune::app
