// SPDX-License-Identifier: MIT
#include "pneutune/tune/scenarios.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "pneutune/io/error.h"
#include "pneutune/io/fit_uncertainty.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/text_list.h"
#include "pneutune/model/plant_validity.h"

namespace pneutune::tune {
namespace {

std::uint64_t SplitMix(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

std::string StepLabel(double step) {
  const double mm = step * 1e3;
  std::string s = FormatDouble(std::abs(mm));
  return std::string(step < 0 ? "-" : "+") + s + "mm";
}

// Keys a plant variation may touch (any plant parameter except the stage constants and limits).
bool Variable(const std::string& key) {
  const std::size_t i = PlantParamIndex(key);
  if (i == kNumPlantParams) return false;
  const std::string_view group = kPlantParamNames[i].group;
  return group != "stage" && key != "u_min" && key != "u_max" && key != "v_zero";
}

}  // namespace

Rng::Rng(std::uint64_t seed) {
  std::uint64_t x = seed;
  for (auto& s : s_) s = SplitMix(x);
}

std::uint64_t Rng::Next() {
  const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = Rotl(s_[3], 45);
  return result;
}

double Rng::Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

double Rng::Normal() {
  // Box–Muller with u1 in (0, 1]; one value per call keeps the stream simple to reason about.
  const double u1 = 1.0 - Uniform();
  const double u2 = Uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

VariationOptions ParseVariation(const std::string& text, VariationOptions v) {
  std::string spec = text;
  const auto x = spec.rfind('x');
  if (x != std::string::npos && x != 2) {  // not the x of "box"
    double n = 0;
    if (!ParseFiniteNumber(spec.substr(x + 1), n) || n < 1 || n != std::floor(n) || n > 100000) {
      throw InputError("scenarios.variation '" + text +
                       "': expected a whole sample count from 1 to 100000 after 'x', e.g. box:20x8");
    }
    v.samples = static_cast<std::size_t>(n);
    spec = spec.substr(0, x);
  }
  if (spec == "none") {
    v.kind = VariationKind::kNone;
    return v;
  }
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  double value = 0;
  const bool has_value = colon != std::string::npos;
  if (has_value && !ParseFiniteNumber(spec.substr(colon + 1), value)) {
    throw InputError("scenarios.variation '" + text + "': expected a number after ':'");
  }
  if (kind == "box") {
    if (!has_value || !(value > 0 && value < 100)) {
      throw InputError("scenarios.variation '" + text +
                       "': expected box:PERCENT with 0 < PERCENT < 100, e.g. box:20");
    }
    v.kind = VariationKind::kBox;
    v.box = value / 100.0;
  } else if (kind == "fit") {
    if (has_value && !(value > 0))
      throw InputError("scenarios.variation '" + text + "': expected fit:SCALE with SCALE > 0");
    v.kind = VariationKind::kFit;
    v.fit_scale = has_value ? value : 1.0;
  } else {
    throw InputError("scenarios.variation '" + text + "': expected none, box:PERCENT[xN] or fit[:SCALE][xN]");
  }
  return v;
}

std::vector<double> ParseSteps(const std::string& text) {
  std::vector<double> steps;
  for (std::string item : SplitList(text)) {
    const std::string original = item;
    bool both = false;
    if (item.rfind("±", 0) == 0) {
      both = true;
      item = item.substr(std::string("±").size());
    } else if (item.rfind("+-", 0) == 0) {
      both = true;
      item = item.substr(2);
    }
    double scale = 1.0;
    if (item.size() > 2 && item.substr(item.size() - 2) == "mm") {
      scale = 1e-3;
      item = item.substr(0, item.size() - 2);
    } else if (item.size() > 2 && item.substr(item.size() - 2) == "um") {
      scale = 1e-6;
      item = item.substr(0, item.size() - 2);
    } else if (item.size() > 1 && item.back() == 'm') {
      item.pop_back();
    }
    double v = 0;
    if (!ParseFiniteNumber(item, v) || v == 0.0 || (both && v < 0)) {
      throw InputError("scenarios.steps '" + text + "': item '" + original +
                       "': expected a non-zero step such as 1e-3, -1mm, 3mm or ±1mm");
    }
    v *= scale;
    if (std::abs(v) > 1.0) {
      throw InputError("scenarios.steps '" + text + "': item '" + original +
                       "': expected |step| <= 1 m, got " + FormatDouble(v) +
                       " m (use the mm suffix for millimetres)");
    }
    for (const double w : both ? std::vector<double>{v, -v} : std::vector<double>{v}) {
      // A step given twice would count twice in the summed cost: a weight nobody asked for.
      if (std::find(steps.begin(), steps.end(), w) != steps.end()) {
        throw InputError("scenarios.steps '" + text + "': item '" + original + "': the step " +
                         FormatDouble(w) + " m is given twice");
      }
      steps.push_back(w);
    }
  }
  return steps;
}

void ScenarioOptions::Validate() const {
  if (steps.empty()) throw InputError("scenarios: expected at least one step");
  for (double s : steps) {
    if (!std::isfinite(s) || s == 0.0)
      throw InputError("scenarios: expected non-zero finite steps, got " + FormatDouble(s));
  }
  if (noise_seeds == 0) throw InputError("scenarios: expected at least one noise seed, got 0");
  // Every evaluation runs every scenario (~10 ms each for a 3 s run): beyond 1e5 scenarios one
  // evaluation takes longer than a quarter of an hour.
  const double plants = variation.kind == VariationKind::kNone ? 1.0
                                                               : static_cast<double>(variation.samples) +
                                                                     (variation.include_nominal ? 1.0 : 0.0);
  const double total = static_cast<double>(steps.size()) * static_cast<double>(noise_seeds) * plants;
  if (total > 1e5) {
    throw InputError(
        "scenarios: " + std::to_string(steps.size()) + " steps × " + std::to_string(noise_seeds) +
        " noise seeds × " + FormatDouble(plants) + " plants = " + FormatDouble(total) +
        " scenarios per evaluation; expected at most 100000 (fewer steps, noise seeds or plants)");
  }
  if (variation.kind != VariationKind::kNone) {
    if (variation.samples == 0)
      throw InputError("scenarios.variation.samples: expected at least one plant sample, got 0");
    for (const auto& k : variation.params) {
      if (!Variable(k)) {
        throw InputError("scenarios.variation.params " + k +
                         ": expected a valve or friction parameter key (sigma0, sigma2, Fc, Fs, vs, "
                         "T_air, K_air, u_bias, ...)");
      }
    }
  }
}

namespace {

// Lower Cholesky factor of the covariance diag(se)·C·diag(se), with up to 1e-3 added to C's
// diagonal if C is not positive definite (rounded correlations can be slightly indefinite). A C
// that needs more is no correlation matrix: refused, naming the file (it used to be replaced by
// the identity without a word, i.e. the parameters drawn as independent).
std::vector<std::vector<double>> CovarianceFactor(const std::vector<double>& se,
                                                  const std::vector<std::vector<double>>& corr,
                                                  const std::vector<std::string>& keys,
                                                  const std::string& source) {
  const std::size_t n = se.size();
  for (double jitter : {0.0, 1e-9, 1e-6, 1e-3}) {
    std::vector<std::vector<double>> a(n, std::vector<double>(n, 0.0)), l = a;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) {
        const double c = corr[i][j] + (i == j ? jitter : 0.0);
        a[i][j] = se[i] * se[j] * c;
      }
    }
    bool ok = true;
    for (std::size_t j = 0; j < n && ok; ++j) {
      double d = a[j][j];
      for (std::size_t k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
      if (d < 0.0 || (d == 0.0 && se[j] > 0.0)) {
        ok = false;
        break;
      }
      l[j][j] = std::sqrt(d);
      for (std::size_t i = j + 1; i < n; ++i) {
        double x = a[i][j];
        for (std::size_t k = 0; k < j; ++k) x -= l[i][k] * l[j][k];
        l[i][j] = l[j][j] > 0.0 ? x / l[j][j] : 0.0;
      }
    }
    if (ok) return l;
  }
  std::string list;
  for (const std::string& k : keys) list += (list.empty() ? "" : ", ") + k;
  throw InputError(source + ": fit.correlation: the correlations of " + list +
                   " are not positive semi-definite, even with 1e-3 added to the diagonal: not a "
                   "correlation matrix (fitted parameters cannot be drawn from it)");
}

}  // namespace

std::vector<PlantParams<double>> SamplePlants(const PlantParams<double>& nominal, const VariationOptions& v,
                                              std::size_t count, const nlohmann::json& fit,
                                              const std::string& fit_source) {
  std::vector<PlantParams<double>> out;
  if (v.kind == VariationKind::kNone) return out;
  // Fit: the fitted parameters with a standard error ("dF" is the gap Fs − Fc), correlated as the
  // fit's correlation matrix says; --vary (params_explicit) restricts the set.
  std::vector<std::string> keys;
  std::vector<double> se;
  std::vector<std::vector<double>> chol;
  if (v.kind == VariationKind::kFit) {
    const FitUncertainty u = ReadFitUncertainty(fit, fit_source, true);
    for (const auto& [k, s] : u.Determined()) {
      if (!Variable(k) && k != "dF") continue;
      const std::string as = k == "dF" ? "Fs" : k;
      if (v.params_explicit && std::find(v.params.begin(), v.params.end(), as) == v.params.end()) continue;
      keys.push_back(k);
      se.push_back(s);
    }
    std::vector<std::vector<double>> corr(keys.size(), std::vector<double>(keys.size()));
    for (std::size_t i = 0; i < keys.size(); ++i) {
      for (std::size_t j = 0; j < keys.size(); ++j) corr[i][j] = u.Correlation(keys[i], keys[j]);
    }
    chol = CovarianceFactor(se, corr, keys, fit_source);
  }
  Rng rng(v.seed);
  const double gap0 = nominal.friction.Fs - nominal.friction.Fc;
  std::size_t attempts = 0;
  while (out.size() < count) {
    if (++attempts > 100 * count + 100) {
      throw InputError(
          "scenarios.variation: could not draw physically valid plants (every parameter > 0, "
          "Fs >= Fc) from the variation; reduce it");
    }
    PlantParams<double> p = nominal;
    if (v.kind == VariationKind::kBox) {
      for (const auto& key : v.params) {
        const double f = 1.0 + v.box * (2.0 * rng.Uniform() - 1.0);
        if (key == "Fs") continue;  // set from the gap below, after Fc
        PlantParamRef(p, PlantParamIndex(key)) *= f;
        if (key == "Fc" && std::find(v.params.begin(), v.params.end(), "Fs") == v.params.end()) {
          p.friction.Fs = p.friction.Fc + gap0;
        }
      }
      if (std::find(v.params.begin(), v.params.end(), "Fs") != v.params.end()) {
        p.friction.Fs = p.friction.Fc + gap0 * (1.0 + v.box * (2.0 * rng.Uniform() - 1.0));
      }
    } else {
      std::vector<double> z(keys.size());
      for (double& x : z) x = rng.Normal();
      double gap_delta = 0.0;
      bool has_gap = false;
      for (std::size_t i = 0; i < keys.size(); ++i) {
        double d = 0.0;
        for (std::size_t j = 0; j <= i; ++j) d += chol[i][j] * z[j];
        d *= v.fit_scale;
        if (keys[i] == "dF") {
          gap_delta = d;
          has_gap = true;
        } else {
          PlantParamRef(p, PlantParamIndex(keys[i])) += d;
        }
      }
      if (has_gap) p.friction.Fs = p.friction.Fc + gap0 + gap_delta;
    }
    if (CheckPlant(p).ok()) out.push_back(p);  // the plant-file reader's check
  }
  return out;
}

ScenarioSet MakeScenarios(const PlantParams<double>& nominal, const ScenarioOptions& options,
                          const nlohmann::json& fit, const std::string& fit_source) {
  options.Validate();
  ScenarioSet set;
  if (options.variation.kind == VariationKind::kNone || options.variation.include_nominal) {
    set.plants.push_back(nominal);
    set.plant_labels.push_back("nominal");
  }
  const auto varied = SamplePlants(
      nominal, options.variation,
      options.variation.kind == VariationKind::kNone ? 0 : options.variation.samples, fit, fit_source);
  const std::string kind = options.variation.kind == VariationKind::kBox ? "box" : "fit";
  for (std::size_t i = 0; i < varied.size(); ++i) {
    set.plants.push_back(varied[i]);
    set.plant_labels.push_back(kind + "#" + std::to_string(i + 1));
  }
  for (std::size_t p = 0; p < set.plants.size(); ++p) {
    for (double step : options.steps) {
      for (std::size_t n = 0; n < options.noise_seeds; ++n) {
        Scenario s;
        s.step = step;
        s.noise_seed = options.noise_seed + n;
        s.plant = p;
        s.label = StepLabel(step) + "/n" + std::to_string(s.noise_seed) + "/" + set.plant_labels[p];
        set.scenarios.push_back(s);
      }
    }
  }
  return set;
}

double ScenarioSet::StepPosMax() const {
  double m = 0;
  for (const auto& s : scenarios) m = std::max(m, s.step);
  return m;
}

double ScenarioSet::StepNegMax() const {
  double m = 0;
  for (const auto& s : scenarios) m = std::max(m, -s.step);
  return m;
}

nlohmann::json ScenarioSet::ToJson() const {
  nlohmann::json j;
  std::vector<double> steps;
  std::vector<std::uint64_t> seeds;
  for (const auto& s : scenarios) {
    if (std::find(steps.begin(), steps.end(), s.step) == steps.end()) steps.push_back(s.step);
    if (std::find(seeds.begin(), seeds.end(), s.noise_seed) == seeds.end()) seeds.push_back(s.noise_seed);
  }
  j["steps_m"] = steps;
  j["noise_seeds"] = seeds;
  j["count"] = scenarios.size();
  nlohmann::json plant_list = nlohmann::json::array();
  for (std::size_t i = 0; i < plants.size(); ++i) {
    nlohmann::json p;
    p["label"] = plant_labels[i];
    if (i > 0 || plant_labels[i] != "nominal") {
      // Only the varied values, relative to plant 0.
      for (std::size_t k = 0; k < kNumPlantParams; ++k) {
        const double a = PlantParamRef(plants[i], k), b = PlantParamRef(plants[0], k);
        if (a != b) p[std::string(kPlantParamNames[k].key)] = a;
      }
    }
    plant_list.push_back(p);
  }
  j["plants"] = plant_list;
  return j;
}

}  // namespace pneutune::tune
