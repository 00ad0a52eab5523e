// SPDX-License-Identifier: MIT
#include "pneutune/identify/free_parameters.h"

#include <algorithm>
#include <charconv>
#include <limits>
#include <set>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct ParamTraits {
  ParamTransform transform;
  double abs_lower, abs_upper;  ///< physical limits [SI]; log parameters also get ref·[1e-3, 1e3]
  double min_scale;             ///< kLinear: smallest θ scale [SI]
};

// Physical limits. Log-parameterized keys are additionally held within three decades of the
// starting value: a fit that wants to leave that range is not finding the parameter but a
// different model, and the report flags the bound.
ParamTraits TraitsOf(const std::string& key, const PlantParams<double>& ref) {
  const double m = ref.stage.m, fc = std::abs(ref.friction.Fc);
  if (key == "k") return {ParamTransform::kLinear, 0.0, kInf, 1.0};
  if (key == "sigma1") return {ParamTransform::kLinear, 0.0, kInf, 1.0};
  if (key == "T") return {ParamTransform::kLinear, 0.0, kInf, 1e-2 * m};
  if (key == "u_bias") return {ParamTransform::kLinear, -1.0, 1.0, 1e-2};
  if (key == "dF") return {ParamTransform::kLinear, 0.0, kInf, std::max(1e-2 * fc, 1e-9)};
  if (key == "T_air") return {ParamTransform::kLog, 1e-5, 10.0, 0.0};
  if (key == "n") return {ParamTransform::kLog, 0.05, 5.0, 0.0};
  if (key == "vs" || key == "vb") return {ParamTransform::kLog, 0.0, 10.0, 0.0};
  if (key == "tau_hp" || key == "tau_hn" || key == "tau_h0") return {ParamTransform::kLog, 0.0, 1e4, 0.0};
  return {ParamTransform::kLog, 0.0, kInf, 0.0};  // m, S_d, K_air, sigma0, sigma2, Fc
}

double ParseNumber(const std::string& s, const std::string& what) {
  double v = 0.0;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e || !std::isfinite(v)) {
    throw InputError(what + ": expected a finite number, got '" + s + "'");
  }
  return v;
}

}  // namespace

double FreeParameter::ThetaLower() const {
  if (transform == ParamTransform::kLog) return lower > 0.0 ? std::log(lower / ref) : -kInf;
  return std::isfinite(lower) ? (lower - ref) / scale : -kInf;
}
double FreeParameter::ThetaUpper() const {
  if (transform == ParamTransform::kLog) return std::isfinite(upper) ? std::log(upper / ref) : kInf;
  return std::isfinite(upper) ? (upper - ref) / scale : kInf;
}
int FreeParameter::BoundAtReference() const {
  auto at = [](double t) { return std::isfinite(t) && std::abs(t) < 1e-6 * std::max(1.0, std::abs(t)); };
  if (at(ThetaUpper())) return +1;
  if (at(ThetaLower())) return -1;
  return 0;
}

std::vector<std::string> DefaultFreeKeys() {
  return {"sigma0", "sigma2", "Fc", "dF", "vs", "T_air", "K_air", "u_bias"};
}

std::string CanonicalFreeKey(const std::string& key, const std::string& where) {
  if (key == "Fs" || key == "dF") return "dF";
  const std::size_t i = PlantParamIndex(key);
  if (i == kNumPlantParams) {
    std::string all;
    for (const auto& n : kPlantParamNames) {
      if (n.key == "u_min" || n.key == "u_max" || n.key == "v_zero") continue;
      all += (all.empty() ? "" : ", ") + std::string(n.key);
    }
    throw InputError(where + ": unknown parameter '" + key + "'; expected one of " + all + ", dF");
  }
  if (key == "u_min" || key == "u_max" || key == "v_zero") {
    throw InputError(
        where + ": '" + key +
        "' is a hardware/numerical setting, not a fittable parameter (set it in the plant file)");
  }
  return key;
}

std::vector<std::string> ParseFreeList(const std::string& spec) {
  std::vector<std::string> keys;
  std::set<std::string> seen;
  std::size_t pos = 0;
  while (pos <= spec.size()) {
    const std::size_t comma = std::min(spec.find(',', pos), spec.size());
    std::string item = spec.substr(pos, comma - pos);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    if (item.empty()) throw InputError("--free '" + spec + "': empty parameter name");
    const std::string key = CanonicalFreeKey(item, "--free");
    if (!seen.insert(key).second) throw InputError("--free: parameter '" + item + "' given twice");
    keys.push_back(key);
    pos = comma + 1;
  }
  return keys;
}

std::pair<std::string, std::pair<double, double>> ParseBound(const std::string& spec) {
  const std::size_t eq = spec.find('=');
  const std::size_t colon = spec.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos) {
    throw InputError("--bound '" + spec + "': expected key=lower:upper (e.g. sigma2=100:300)");
  }
  const std::string raw = spec.substr(0, eq);
  if (raw == "Fs") {
    throw InputError("--bound Fs: Fs is fitted as dF = Fs - Fc >= 0; bound dF instead (e.g. dF=0:0.05)");
  }
  const std::string key = CanonicalFreeKey(raw, "--bound");
  const std::string lo = spec.substr(eq + 1, colon - eq - 1), hi = spec.substr(colon + 1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double l = lo.empty() ? nan : ParseNumber(lo, "--bound " + key + " lower");
  const double u = hi.empty() ? nan : ParseNumber(hi, "--bound " + key + " upper");
  if (!std::isnan(l) && !std::isnan(u) && !(l < u)) {
    throw InputError("--bound " + key + ": expected lower < upper, got " + FormatDouble(l) + ":" +
                     FormatDouble(u));
  }
  return {key, {l, u}};
}

double FreeKeyValue(const PlantParams<double>& p, const std::string& key) {
  if (key == "dF") return p.friction.Fs - p.friction.Fc;
  return PlantParamRef(p, PlantParamIndex(key));
}

void SetFreeKeyValue(PlantParams<double>& p, const std::string& key, double value) {
  if (key == "dF") {
    p.friction.Fs = p.friction.Fc + value;
  } else if (key == "Fc") {
    const double dF = p.friction.Fs - p.friction.Fc;
    p.friction.Fc = value;
    p.friction.Fs = value + dF;
  } else {
    PlantParamRef(p, PlantParamIndex(key)) = value;
  }
}

std::vector<FreeParameter> MakeFreeSet(const std::vector<std::string>& keys, const PlantParams<double>& ref,
                                       const BoundMap& bounds) {
  std::vector<FreeParameter> set;
  for (const auto& raw : keys) {
    const std::string key = CanonicalFreeKey(raw, "free set");
    FreeParameter fp;
    fp.key = key;
    fp.index = key == "dF" ? kDeltaFIndex : PlantParamIndex(key);
    fp.ref = FreeKeyValue(ref, key);
    const ParamTraits tr = TraitsOf(key, ref);
    fp.transform = tr.transform;
    if (!std::isfinite(fp.ref)) throw InputError("free parameter " + key + ": starting value is not finite");
    if (fp.transform == ParamTransform::kLog) {
      if (!(fp.ref > 0.0)) {
        throw InputError(
            "free parameter " + key + ": expected a starting value > 0 (it is fitted on a log scale), got " +
            FormatDouble(fp.ref) + (key == "T_air" ? " (T_air = 0 is an ideal valve: no lag to fit)" : ""));
      }
      fp.lower = std::max(tr.abs_lower, 1e-3 * fp.ref);
      fp.upper = std::min(tr.abs_upper, 1e3 * fp.ref);
      fp.scale = 1.0;
    } else {
      fp.lower = tr.abs_lower;
      fp.upper = tr.abs_upper;
      fp.scale = std::max(std::abs(fp.ref), tr.min_scale);
    }
    if (auto it = bounds.find(key); it != bounds.end()) {
      if (!std::isnan(it->second.first)) fp.lower = it->second.first;
      if (!std::isnan(it->second.second)) fp.upper = it->second.second;
      if (fp.transform == ParamTransform::kLog && !(fp.lower > 0.0)) {
        throw InputError("--bound " + key + ": expected a lower bound > 0 (log-parameterized), got " +
                         FormatDouble(fp.lower));
      }
      if (!(fp.lower < fp.upper)) {
        throw InputError("--bound " + key + ": expected lower < upper, got " + FormatDouble(fp.lower) + ":" +
                         FormatDouble(fp.upper));
      }
    }
    if (fp.ref < fp.lower || fp.ref > fp.upper) {
      throw InputError("free parameter " + key + ": starting value " + FormatDouble(fp.ref) +
                       " is outside its bounds [" + FormatDouble(fp.lower) + ", " + FormatDouble(fp.upper) +
                       "]");
    }
    set.push_back(fp);
  }
  for (const auto& [key, b] : bounds) {
    (void)b;
    if (std::none_of(set.begin(), set.end(), [&](const FreeParameter& f) { return f.key == key; })) {
      throw InputError("--bound " + key + ": parameter is not in the free set (add it to --free)");
    }
  }
  return set;
}

std::vector<FreeParameter> Recenter(std::vector<FreeParameter> set, const PlantParams<double>& p) {
  for (auto& f : set) {
    const double v = FreeKeyValue(p, f.key);
    f.ref = (f.transform == ParamTransform::kLog) ? std::max(v, 1e-300) : v;
  }
  return set;
}

PlantParams<double> ApplyFree(const PlantParams<double>& base, const std::vector<FreeParameter>& set,
                              const std::vector<double>& theta) {
  return ApplyFree<double>(base, set, theta.data());
}

}  // namespace pneutune
