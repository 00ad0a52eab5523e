// SPDX-License-Identifier: MIT
#include "pneutune/io/metrics_json.h"

#include <cmath>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {

nlohmann::json MetricsToJson(const Metrics& m) {
  // Metrics are finite by construction (diverged runs are scored with a finite penalty); a
  // non-finite value would become JSON null, so guard anyway.
  auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  nlohmann::json j = nlohmann::json::object();
  j["settling_time_s"] = num(m.settling_time_s);
  j["settled"] = m.settled;
  j["settling_band"] = num(m.settling_band);
  j["settling_band_m"] = num(m.settling_band_m);
  j["steady_state_error_m"] = num(m.steady_state_error_m);
  j["steady_window_s"] = num(m.steady_window_s);
  j["steady_peak_to_peak_m"] = num(m.steady_peak_to_peak_m);
  j["mae_m"] = num(m.mae_m);
  j["itae_m_s2"] = num(m.itae_m_s2);
  j["itae_sample_sum_mm_s"] = num(m.itae_sample_sum_mm_s);
  j["max_abs_e_m"] = num(m.max_abs_e_m);
  j["overshoot_m"] = num(m.overshoot_m);
  j["max_abs_u_V"] = num(m.max_abs_u_V);
  j["time_in_saturation_s"] = num(m.time_in_saturation_s);
  j["chattering_V"] = num(m.chattering_V);
  j["envelope_defined"] = m.envelope_defined;
  j["envelope_violated"] = m.envelope_violated;
  j["envelope_min_margin_m"] = num(m.envelope_min_margin_m);
  j["envelope_clamped_samples"] = m.envelope_clamped_samples;
  j["diverged"] = m.diverged;
  j["samples"] = m.samples;
  return j;
}

void WriteMetricsFile(const std::string& path, const Metrics& m, const nlohmann::json& extra) {
  nlohmann::json j = MetricsToJson(m);
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  WriteFileAtomic(path, DumpJson(j));
}

}  // namespace pneutune
