// SPDX-License-Identifier: MIT
#pragma once
// Experiment files: a flat JSON object, every key optional (defaults: Experiment, paper §5), unknown keys
// rejected. Keys and units:
//   dt_s, duration_s, reference ("step" | "smooth-step" | "trajectory"), step_time_s, step_m,
//   rise_time_s, trajectory_csv (path, relative to the experiment file; columns t [s], r [m]),
//   lvdt_noise_rms_m, lvdt_quantization_m, valve_noise_rms_V, seed (integer >= 0),
//   settling_band (fraction of |Δr|), settling_band_m, steady_window_s,
//   metrics_signal ("true" | "measured"), and free-text "name", "description", "notes".

#include <nlohmann/json.hpp>
#include <string>

#include "pneutune/sim/experiment.h"

namespace pneutune {

/// Throws InputError "<source>: <key>: expected ..., got ..." if CheckExperiment fails.
void ValidateExperiment(const Experiment& exp, const std::string& source);

/// Parses on top of `base` (defaults when absent) and validates. Relative trajectory paths are
/// resolved against `base_dir`. A steady_window_s given in `j` must fit after the step
/// (<= duration_s − step_time_s); the default is shortened to fit, as the metrics file records.
Experiment ExperimentFromJson(const nlohmann::json& j, const std::string& source, const std::string& base_dir,
                              const Experiment& base = {});
Experiment ReadExperimentFile(const std::string& path);

/// Reads a reference trajectory CSV (header row with columns t [s] and r [m]; other columns
/// ignored) into exp.trajectory_t/_r and sets shape = kTrajectory. Throws InputError
/// "file:line: ..." for a missing column, a non-number, or non-increasing time.
void LoadTrajectoryCsv(const std::string& path, Experiment& exp);

/// The experiment as JSON (trajectory by file name only).
nlohmann::json ExperimentToJson(const Experiment& exp);

/// "step", "smooth-step", "trajectory".
std::string ReferenceShapeName(ReferenceShape s);

}  // namespace pneutune
