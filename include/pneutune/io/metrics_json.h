// SPDX-License-Identifier: MIT
#pragma once
// Metrics files (docs/file-formats.md): settling_time_s, steady_state_error_m, mae_m,
// itae_m_s2, max_abs_u_V, envelope_violated, plus settled, settling_band, settling_band_m, steady_window_s,
// steady_peak_to_peak_m, itae_sample_sum_mm_s (the paper's per-sample convention), max_abs_e_m,
// overshoot_m, time_in_saturation_s, chattering_V, envelope_defined, envelope_min_margin_m,
// envelope_clamped_samples, diverged, samples.

#include <nlohmann/json.hpp>
#include <string>

#include "pneutune/metrics/metrics.h"

namespace pneutune {

nlohmann::json MetricsToJson(const Metrics& m);
/// Writes the metrics plus `extra` keys (controller, experiment, seed, inputs ...) atomically.
void WriteMetricsFile(const std::string& path, const Metrics& m,
                      const nlohmann::json& extra = nlohmann::json::object());

}  // namespace pneutune
