// SPDX-License-Identifier: MIT
#include "pneutune/io/fit_uncertainty.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pneutune/io/error.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

namespace {

nlohmann::json NumberOrNull(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

[[noreturn]] void Bad(const std::string& source, const std::string& where, const std::string& expected,
                      const nlohmann::json& got) {
  throw InputError(source + ": fit." + where + ": expected " + expected + ", got " + got.dump());
}

// The keys a fit section may carry: the plant file's parameter keys and "dF", the gap Fs − Fc the
// fit estimates in place of Fs.
bool IsFitKey(const std::string& key) { return key == "dF" || PlantParamIndex(key) < kNumPlantParams; }

std::string FitKeyList() {
  std::string list = "dF";
  for (const PlantParamName& n : kPlantParamNames) list += ", " + std::string(n.key);
  return list;
}

}  // namespace

std::vector<std::pair<std::string, double>> FitUncertainty::Determined() const {
  std::vector<std::pair<std::string, double>> out;
  for (const auto& [key, se] : standard_errors) {
    if (se) out.emplace_back(key, *se);
  }
  return out;
}

double FitUncertainty::Correlation(const std::string& a, const std::string& b) const {
  if (a == b) return 1.0;
  const auto index = [&](const std::string& k) {
    return static_cast<std::size_t>(std::find(correlation_keys.begin(), correlation_keys.end(), k) -
                                    correlation_keys.begin());
  };
  const std::size_t i = index(a), j = index(b);
  if (i >= correlation.size() || j >= correlation.size()) return 0.0;
  const double c = correlation[i][j];
  return std::isfinite(c) ? std::clamp(c, -1.0, 1.0) : 0.0;
}

void WriteFitUncertainty(const FitUncertainty& u, nlohmann::json& fit) {
  nlohmann::json se = nlohmann::json::object();
  for (const auto& [key, value] : u.standard_errors)
    se[key] = value ? NumberOrNull(*value) : nlohmann::json(nullptr);
  fit["standard_errors"] = se;
  bool square = u.correlation.size() == u.correlation_keys.size() && !u.correlation.empty();
  for (const auto& row : u.correlation) square = square && row.size() == u.correlation_keys.size();
  if (!square) {  // no covariance (the fit could not compute one): nothing to correlate
    fit["correlation"] = nullptr;
    return;
  }
  nlohmann::json matrix = nlohmann::json::array();
  for (const auto& row : u.correlation) {
    nlohmann::json r = nlohmann::json::array();
    for (double c : row) r.push_back(NumberOrNull(c));
    matrix.push_back(r);
  }
  fit["correlation"] = {{"keys", u.correlation_keys}, {"matrix", matrix}};
}

FitUncertainty ReadFitUncertainty(const nlohmann::json& fit, const std::string& source, bool required) {
  FitUncertainty u;
  if (!fit.is_object() || !fit.contains("standard_errors")) {
    if (required) {
      throw InputError(source +
                       ": fit.standard_errors: expected the fitted parameters' standard errors "
                       "{key: value} (written by pneutune-identify fit), found none");
    }
    return u;
  }
  const nlohmann::json& se = fit.at("standard_errors");
  if (!se.is_object()) Bad(source, "standard_errors", "an object {key: standard error}", se);
  for (auto it = se.begin(); it != se.end(); ++it) {
    const nlohmann::json& v = it.value();
    if (!IsFitKey(it.key())) {
      throw InputError(source + ": fit.standard_errors." + it.key() +
                       ": unknown parameter key (expected one of: " + FitKeyList() + ")");
    }
    if (v.is_null()) {
      u.standard_errors.emplace_back(it.key(), std::nullopt);
    } else if (v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() >= 0.0) {
      u.standard_errors.emplace_back(it.key(), v.get<double>());
    } else {
      Bad(source, "standard_errors." + it.key(), "a standard error >= 0 or null", v);
    }
  }
  if (required && u.Determined().empty()) {
    throw InputError(source + ": fit.standard_errors: every entry is null (no parameter was determined)");
  }
  if (!fit.contains("correlation") || fit.at("correlation").is_null()) return u;
  const nlohmann::json& cor = fit.at("correlation");
  if (!cor.is_object()) Bad(source, "correlation", "an object {keys, matrix}", cor);
  if (!cor.contains("keys") || !cor.at("keys").is_array()) {
    Bad(source, "correlation.keys", "an array of parameter keys", cor.value("keys", nlohmann::json()));
  }
  for (const auto& k : cor.at("keys")) {
    if (!k.is_string()) Bad(source, "correlation.keys", "an array of parameter keys", k);
    const std::string key = k.get<std::string>();
    if (!IsFitKey(key)) {
      throw InputError(source + ": fit.correlation.keys: unknown parameter key \"" + key +
                       "\" (expected one of: " + FitKeyList() + ")");
    }
    if (std::find(u.correlation_keys.begin(), u.correlation_keys.end(), key) != u.correlation_keys.end()) {
      throw InputError(source + ": fit.correlation.keys: \"" + key + "\" appears twice");
    }
    u.correlation_keys.push_back(key);
  }
  const std::size_t n = u.correlation_keys.size();
  const nlohmann::json m = cor.value("matrix", nlohmann::json());
  if (!m.is_array() || m.size() != n) {
    Bad(source, "correlation.matrix", "a " + std::to_string(n) + "×" + std::to_string(n) + " array", m);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!m[i].is_array() || m[i].size() != n) {
      Bad(source, "correlation.matrix[" + std::to_string(i) + "]",
          "a row of " + std::to_string(n) + " numbers", m[i]);
    }
    std::vector<double> row(n, std::numeric_limits<double>::quiet_NaN());
    for (std::size_t j = 0; j < n; ++j) {
      const nlohmann::json& c = m[i][j];
      if (c.is_null()) continue;
      if (!c.is_number() || !std::isfinite(c.get<double>()) || std::abs(c.get<double>()) > 1.0 + 1e-9) {
        Bad(source, "correlation.matrix[" + std::to_string(i) + "][" + std::to_string(j) + "]",
            "a correlation in [-1, 1] or null", c);
      }
      row[j] = c.get<double>();
    }
    u.correlation.push_back(std::move(row));
  }
  // A correlation matrix has ones on its diagonal and is symmetric; the fit writes it so (up to
  // the rounding of 17 digits), and the sampler relies on both.
  for (std::size_t i = 0; i < n; ++i) {
    const std::string at = "correlation.matrix[" + std::to_string(i) + "]";
    const double d = u.correlation[i][i];
    if (!std::isnan(d) && std::abs(d - 1.0) > 1e-9) {
      Bad(source, at + "[" + std::to_string(i) + "]", "1 (a diagonal entry of a correlation matrix) or null",
          nlohmann::json(d));
    }
    for (std::size_t j = 0; j < i; ++j) {
      const double a = u.correlation[i][j], b = u.correlation[j][i];
      if (std::isnan(a) != std::isnan(b) || (!std::isnan(a) && std::abs(a - b) > 1e-9)) {
        Bad(source, at + "[" + std::to_string(j) + "]",
            "the value at [" + std::to_string(j) + "][" + std::to_string(i) + "] (a symmetric matrix), " +
                NumberOrNull(b).dump(),
            NumberOrNull(a));
      }
    }
  }
  return u;
}

}  // namespace pneutune
