// SPDX-License-Identifier: MIT
#include "pneutune/io/fit_sampling.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {
namespace {

// A finite number > 0 at logs[i].key, or nullopt when absent or null (a failed log).
std::optional<double> PositiveOrNull(const nlohmann::json& log, const std::string& key,
                                     const std::string& where, const std::string& source) {
  if (!log.contains(key) || log.at(key).is_null()) return std::nullopt;
  const nlohmann::json& v = log.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>()) || !(v.get<double>() >= 0.0)) {
    throw InputError(source + ": " + where + "." + key + ": expected a number >= 0, got " + v.dump());
  }
  return v.get<double>();
}

std::string FormatSignificant(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

}  // namespace

FitSampling ReadFitSampling(const nlohmann::json& fit, const std::string& source) {
  FitSampling s;
  if (!fit.is_object() || !fit.contains("logs")) return s;
  const nlohmann::json& logs = fit.at("logs");
  if (!logs.is_array())
    throw InputError(source + ": fit.logs: expected an array, got " + logs.dump().substr(0, 60));
  std::vector<double> dts, noises;
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const std::string where = "fit.logs[" + std::to_string(i) + "]";
    const nlohmann::json& log = logs[i];
    if (!log.is_object()) throw InputError(source + ": " + where + ": expected an object");
    std::optional<double> dt = PositiveOrNull(log, "median_dt_s", where, source);
    if (!dt) {
      const std::optional<double> dur = PositiveOrNull(log, "duration_s", where, source);
      const std::optional<double> n = PositiveOrNull(log, "samples", where, source);
      if (dur && n && *n > 1.0) dt = *dur / (*n - 1.0);
    }
    if (dt && *dt > 0.0) dts.push_back(*dt);
    if (const std::optional<double> noise = PositiveOrNull(log, "noise_floor_m", where, source)) {
      noises.push_back(*noise);
    }
  }
  s.source = source + ": fit.logs (" + std::to_string(logs.size()) + (logs.size() == 1 ? " log)" : " logs)");
  if (!dts.empty()) {
    const auto [lo, hi] = std::minmax_element(dts.begin(), dts.end());
    if (*hi - *lo <= 0.01 * *lo) {
      std::sort(dts.begin(), dts.end());
      // A DSP's sample period is a set number; the logged time stamps' differences carry their
      // decimal rounding (1e-4 reads back as 9.999999999998899e-05). Six significant digits keep
      // any real period (1 µs resolution of a 1 s one) and drop that rounding.
      s.dt_s = std::stod(FormatSignificant(dts[dts.size() / 2]));
    } else {
      s.note = "the fitted logs were sampled at different periods (" + FormatDouble(*lo) + " to " +
               FormatDouble(*hi) + " s)";
    }
  }
  if (!noises.empty()) {
    std::sort(noises.begin(), noises.end());
    s.noise_rms_m = noises[noises.size() / 2];
  }
  return s;
}

ExperimentOrigin ApplyFitSampling(Experiment& x, const FitSampling& s, const std::string& dt_given_by,
                                  const std::string& noise_given_by) {
  ExperimentOrigin o;
  if (!dt_given_by.empty()) {
    o.dt = dt_given_by;
  } else if (s.dt_s) {
    x.dt = *s.dt_s;
    o.dt = "the median sample interval of " + s.source;
  } else if (!s.note.empty()) {
    o.dt = "default (1e-4 s): " + s.note;
  }
  if (!noise_given_by.empty()) {
    o.noise = noise_given_by;
  } else if (s.noise_rms_m && *s.noise_rms_m > 0.0) {
    x.lvdt_noise_rms = *s.noise_rms_m;
    o.noise = "the median estimated measurement noise of " + s.source;
  }
  return o;
}

}  // namespace pneutune
