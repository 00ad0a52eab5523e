// SPDX-License-Identifier: MIT
#pragma once
// Tuning scenarios: the closed-loop runs one objective evaluation sums (or takes the worst of).
// A scenario is a reference step (amplitude and sign), an LVDT noise seed and a plant. Plants are
// the nominal one plus, for robust tuning, samples from a ±x % box or from the fitted plant's
// standard errors (its "fit" section). All randomness comes from seeded local generators with a
// portable mapping to [0, 1), so a scenario set is identical on every platform.

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pneutune/model/plant_params.h"

namespace pneutune::tune {

/// How plant variations are drawn.
enum class VariationKind {
  kNone,  ///< nominal plant only
  kBox,   ///< each varied parameter scaled by (1 + box·U(−1, 1))
  kFit,   ///< fitted parameters + fit_scale·L·N(0, I), LLᵀ = the fit's covariance (standard errors and
          ///< correlation of the plant file's fit section)
};

struct VariationOptions {
  VariationKind kind = VariationKind::kNone;
  double box = 0.2;         ///< relative half-width of the box (0.2 = ±20 %)
  double fit_scale = 1.0;   ///< multiple of the standard errors
  std::size_t samples = 8;  ///< varied plants, in addition to the nominal one
  std::uint64_t seed = 7;   ///< seed of the plant sampler
  /// Parameters varied. Fs is varied through the gap Fs − Fc (so Fs >= Fc always holds).
  std::vector<std::string> params = {"sigma0", "sigma2", "Fc", "Fs", "vs", "T_air", "K_air"};
  /// kFit varies every fitted parameter with a standard error unless this is set (--vary), in
  /// which case only `params`.
  bool params_explicit = false;
  bool include_nominal = true;  ///< the nominal plant is plant 0 of the set
};

/// Parses "none", "box:20" (±20 %), "fit" or "fit:2" (2 standard errors), optionally followed by
/// "xN" samples: "box:20x50". Throws InputError quoting `text`.
VariationOptions ParseVariation(const std::string& text, VariationOptions base = {});

struct ScenarioOptions {
  std::vector<double> steps = {1e-3, -1e-3, 3e-3, -3e-3};  ///< step amplitudes [m]
  std::size_t noise_seeds = 1;                             ///< noise realizations per step and plant
  std::uint64_t noise_seed = 1;  ///< first noise seed (the others follow: seed + 1, ...)
  VariationOptions variation;
  void Validate() const;
};

/// Parses "1e-3,-1e-3" [m] or "1mm,-1mm,3mm" or "±1,±3mm" (a ± or +- prefix gives both signs).
/// Throws InputError quoting `text`.
std::vector<double> ParseSteps(const std::string& text);

struct Scenario {
  double step = 0.0;             ///< reference step amplitude [m]
  std::uint64_t noise_seed = 0;  ///< LVDT noise seed
  std::size_t plant = 0;         ///< index into ScenarioSet::plants
  std::string label;             ///< "+1mm/n1/p0"
};

struct ScenarioSet {
  std::vector<PlantParams<double>> plants;
  std::vector<std::string> plant_labels;  ///< "nominal", "box#3", ...
  std::vector<Scenario> scenarios;        ///< fixed order: plant-major, then step, then seed
  double StepPosMax() const;              ///< largest positive step [m] (0 if none)
  double StepNegMax() const;              ///< largest negative step magnitude [m] (0 if none)
  nlohmann::json ToJson() const;          ///< steps, seeds, plants (varied values) for provenance
};

/// Builds the scenario set. `fit` is the plant file's "fit" section (needed for kFit: its standard
/// errors and correlation, io/fit_uncertainty.h).
/// Varied plants that fail CheckPlant (plant_validity.h: the plant-file reader's check) are redrawn.
ScenarioSet MakeScenarios(const PlantParams<double>& nominal, const ScenarioOptions& options,
                          const nlohmann::json& fit = nullptr, const std::string& fit_source = "plant file");

/// Draws `count` plants from the variation (no nominal): the evaluation set of a robustness test.
std::vector<PlantParams<double>> SamplePlants(const PlantParams<double>& nominal, const VariationOptions& v,
                                              std::size_t count, const nlohmann::json& fit = nullptr,
                                              const std::string& fit_source = "plant file");

/// A portable seeded generator: splitmix64 → xoshiro256**, uniform doubles from the top 53 bits.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);
  std::uint64_t Next();
  double Uniform();  ///< [0, 1)
  double Normal();   ///< N(0, 1), Box–Muller
 private:
  std::uint64_t s_[4];
};

}  // namespace pneutune::tune
