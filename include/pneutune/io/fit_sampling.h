// SPDX-License-Identifier: MIT
#pragma once
// The sampling of the logs a plant was fitted to, read back from its fit section ("logs": the
// median sample interval and the measurement noise the fit estimated per log), so that the
// simulations that tune, compare and export for that stage run at the stage's own sample period
// and noise instead of the 10 kHz / 1 µm defaults: a controller discretised for 1e-4 s on a 1 kHz
// DSP is another controller.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "pneutune/sim/experiment.h"

namespace pneutune {

struct FitSampling {
  std::optional<double> dt_s;         ///< the logs' common sample period [s]; none if they differ
  std::optional<double> noise_rms_m;  ///< median of the logs' estimated measurement noise [m]
  std::string note;                   ///< why dt_s is missing though there are logs ("" otherwise)
  std::string source;                 ///< "<plant file>: fit.logs (3 logs)"
};

/// Reads fit.logs[*].median_dt_s (or duration_s/(samples − 1) in files written before it existed)
/// and fit.logs[*].noise_floor_m. Logs whose periods differ by more than 1 % give no dt_s (and a
/// note). A section without logs gives an empty FitSampling; malformed entries throw InputError
/// naming the key.
FitSampling ReadFitSampling(const nlohmann::json& fit, const std::string& source);

/// Where the experiment's sample period and noise came from, for the gains file and the header.
struct ExperimentOrigin {
  std::string dt = "default (1e-4 s)";
  std::string noise = "default (1e-6 m)";
};

/// Sets x.dt and x.lvdt_noise_rms from `s` where the user did not set them (dt_given_by,
/// noise_given_by: "" or what set them, "--dt" or "the experiment file exp.json"). Returns where
/// each value came from; with logs at differing rates the default stays and the origin says why.
ExperimentOrigin ApplyFitSampling(Experiment& x, const FitSampling& s, const std::string& dt_given_by,
                                  const std::string& noise_given_by);

}  // namespace pneutune
