// SPDX-License-Identifier: MIT
#include "pneutune/tune/requirements.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/text_list.h"

namespace pneutune::tune {

namespace {

// The smallest overshoot limit a constraint divides by: "overshoot=0" means 0.1 % of the step.
constexpr double kOvershootFloor = 1e-3;

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() > suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// "0.2", "200ms", "0.2s" → seconds; "20um", "0.02mm", "2e-5", "2e-5m" → metres; "5%", "0.05".
double Value(const std::string& key, const std::string& item, std::string v) {
  double scale = 1.0;
  if (key == "settle") {
    if (EndsWith(v, "ms")) {
      scale = 1e-3;
      v.resize(v.size() - 2);
    } else if (EndsWith(v, "s")) {
      v.pop_back();
    }
  } else if (key == "band") {
    for (const auto& [suffix, s] :
         {std::pair<const char*, double>{"nm", 1e-9}, {"um", 1e-6}, {"µm", 1e-6}, {"mm", 1e-3}, {"m", 1.0}}) {
      if (EndsWith(v, suffix)) {
        scale = s;
        v.resize(v.size() - std::string(suffix).size());
        break;
      }
    }
  } else if (EndsWith(v, "%")) {
    scale = 0.01;
    v.pop_back();
  }
  double x = 0.0;
  if (!ParseFiniteNumber(v, x) || !std::isfinite(x)) {
    const char* example = key == "settle" ? "0.2 or 200ms" : key == "band" ? "20um or 2e-5" : "5% or 0.05";
    throw InputError("requirements '" + item + "': expected a number such as " + example);
  }
  return x * scale;
}

}  // namespace

std::vector<std::string> Requirements::Names() const {
  std::vector<std::string> out;
  if (settle_s) out.push_back("settle");
  if (band_m) out.push_back("band");
  if (overshoot) out.push_back("overshoot");
  return out;
}

std::string Requirements::ToText() const {
  // In the units the text is written in, so it reads as it was given and parses back.
  std::string s;
  char buf[64];
  // (GCC 12 -O3 warns -Wrestrict on `s += "," + std::string(buf)`; append in two steps.)
  auto add = [&](const char* key, double v, const char* unit) {
    std::snprintf(buf, sizeof buf, "%s=%.6g%s", key, v, unit);
    if (!s.empty()) s.push_back(',');
    s.append(buf);
  };
  if (settle_s) add("settle", *settle_s, "s");
  if (band_m) add("band", *band_m * 1e6, "um");
  if (overshoot) add("overshoot", *overshoot * 100.0, "%");
  return s;
}

Requirements ParseRequirements(const std::string& text) {
  Requirements r;
  if (text.empty()) throw InputError("requirements: expected e.g. settle=0.2,band=20um,overshoot=5%");
  for (const KeyValueItem& kv : SplitKeyValues(text)) {
    const std::string& item = kv.item;
    if (!kv.has_equals || kv.key.empty()) {
      throw InputError("requirements '" + item + "': expected KEY=VALUE with KEY settle, band or overshoot");
    }
    const std::string& key = kv.key;
    const double v = Value(key == "settle" || key == "band" || key == "overshoot" ? key : "", item, kv.value);
    std::optional<double>* slot = key == "settle"      ? &r.settle_s
                                  : key == "band"      ? &r.band_m
                                  : key == "overshoot" ? &r.overshoot
                                                       : nullptr;
    if (slot == nullptr) {
      throw InputError("requirements '" + item + "': unknown requirement '" + key +
                       "' (expected settle, band or overshoot)");
    }
    if (*slot) throw InputError("requirements: '" + key + "' given twice");
    if (key == "overshoot" ? !(v >= 0.0 && v < 1.0) : !(v > 0.0)) {
      throw InputError("requirements '" + item + "': expected " +
                       (key == "overshoot" ? std::string("0 <= overshoot < 100%") : key + " > 0") + ", got " +
                       FormatDouble(v));
    }
    *slot = v;
  }
  if (!r.any()) throw InputError("requirements: expected e.g. settle=0.2,band=20um,overshoot=5%");
  return r;
}

std::vector<RequirementCheck> CheckRequirements(const Requirements& req, const Metrics& m, double step) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<RequirementCheck> out;
  if (req.settle_s)
    out.push_back({"settle", m.diverged || !m.settled ? inf : m.settling_time_s, *req.settle_s});
  if (req.band_m) out.push_back({"band", m.diverged ? inf : m.steady_state_error_m, *req.band_m});
  if (req.overshoot) {
    const double frac = m.diverged ? inf : m.overshoot_m / std::abs(step);
    out.push_back({"overshoot", frac, *req.overshoot});
  }
  for (RequirementCheck& c : out) {
    if (!std::isfinite(c.value)) c.value = inf;
    c.scale = c.name == "overshoot" ? std::max(c.limit, kOvershootFloor) : c.limit;
  }
  return out;
}

std::vector<RequirementVerdict> JudgeRequirements(const Requirements& req, const std::vector<Metrics>& runs,
                                                  const std::vector<double>& steps) {
  std::vector<RequirementVerdict> out;
  for (const std::string& name : req.Names())
    out.push_back({name, 0.0, -std::numeric_limits<double>::infinity(), 0, 0, {}});
  // The settling bands of the runs: one text if they agree, else the range (2 % of each step).
  double band_lo = std::numeric_limits<double>::infinity(), band_hi = 0.0, fraction = -1.0;
  bool one_fraction = true;
  for (std::size_t i = 0; i < runs.size() && i < steps.size(); ++i) {
    band_lo = std::min(band_lo, runs[i].settling_band_m);
    band_hi = std::max(band_hi, runs[i].settling_band_m);
    if (fraction < 0.0) fraction = runs[i].settling_band;
    one_fraction = one_fraction && runs[i].settling_band == fraction;
  }
  std::string band;
  if (band_hi > 0.0 && band_lo == band_hi) {
    band = SettlingBandText(runs.front());
  } else if (band_hi > 0.0) {
    char buf[96];
    if (one_fraction && fraction > 0.0) {
      std::snprintf(buf, sizeof buf, "±%.3g %% band = ±%.4g to ±%.4g um", fraction * 100.0, band_lo * 1e6,
                    band_hi * 1e6);
    } else {
      std::snprintf(buf, sizeof buf, "±%.4g to ±%.4g um bands", band_lo * 1e6, band_hi * 1e6);
    }
    band = buf;
  }
  for (RequirementVerdict& v : out) {
    if (v.name == "settle") v.band = band;
  }
  for (std::size_t i = 0; i < runs.size() && i < steps.size(); ++i) {
    const std::vector<RequirementCheck> checks = CheckRequirements(req, runs[i], steps[i]);
    for (std::size_t j = 0; j < checks.size(); ++j) {
      RequirementVerdict& v = out[j];
      v.limit = checks[j].limit;
      v.worst = std::max(v.worst, checks[j].value);
      ++v.runs;
      if (checks[j].held()) ++v.held_runs;
    }
  }
  return out;
}

namespace {
// Each requirement in the unit an engineer states it in: s, µm, %.
double DisplayScale(const std::string& name) { return name == "settle" ? 1.0 : name == "band" ? 1e6 : 100.0; }
const char* DisplayUnit(const std::string& name) {
  return name == "settle" ? " s" : name == "band" ? " um" : " %";
}
}  // namespace

std::string RequirementVerdict::WorstText() const {
  if (!std::isfinite(worst)) return "not reached";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g%s", worst * DisplayScale(name), DisplayUnit(name));
  return buf;
}

std::optional<double> TightestReached(const Requirements& req, const std::string& name, double g_min) {
  if (!(g_min < kRequirementCap)) return std::nullopt;
  std::optional<double> limit;
  if (name == "settle") limit = req.settle_s;
  if (name == "band") limit = req.band_m;
  if (name == "overshoot" && req.overshoot && *req.overshoot > 0.0) limit = req.overshoot;
  if (!limit) return std::nullopt;
  return *limit * (1.0 + g_min);
}

std::string RequirementVerdict::Text() const {
  const char* what = name == "settle" ? "settling time" : name == "band" ? "steady-state error" : "overshoot";
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s <= %.4g%s: %s (worst %s, %zu of %zu runs%s%s)", what,
                limit * DisplayScale(name), DisplayUnit(name), held() ? "held" : "MISSED",
                WorstText().c_str(), held_runs, runs, band.empty() ? "" : ", ", band.c_str());
  return buf;
}

}  // namespace pneutune::tune
