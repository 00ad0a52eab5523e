// SPDX-License-Identifier: MIT
#pragma once
// The tuner's decision variables: which gains are free, their bounds, and the map between the
// optimizer's unit box [0, 1]^n and a full gain set.
//
// The structural constraints of the PPC-SMC design (paper §2.3, §4) are built into the map, so
// no point the optimizer can propose violates them:
//   0 < g_s < g_d          g_s = g_s_ratio · g_d,        g_s_ratio in [lo, hi] ⊂ (0, 1)
//   p_inf < p0             p_inf = p_inf_ratio · p0,     p_inf_ratio in [lo, hi] ⊂ (0, 1)
//   step inside envelope   p0 >= margin · max(A+ / σ_R, A− / σ_L) (A± the largest scenario step
//                          of each sign), applied as p0's lower bound at every point
//   σ_L, σ_R in (0, 1)     bounds inside (0, 1); when free, σ >= margin · A / p0_upper so
//                          that p0's raised lower bound never passes its upper bound
// Positive gains spanning decades (K, g_d, T_LPF, λ, ...) are searched on a log scale.

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace pneutune::tune {

/// A controller's gains by key (the "gains" object of a gains file).
using GainMap = std::map<std::string, double>;

enum class VarScale { kLinear, kLog };

/// One decision variable. `name` is a gain key, or a ratio (g_s_ratio, p_inf_ratio).
struct VarSpec {
  std::string name;
  double lower = 0.0, upper = 1.0;  ///< bounds in the variable's own unit
  VarScale scale = VarScale::kLinear;
  std::string unit;
  std::string note;  ///< what it is, shown by --list-vars and written into the tuning section
};

/// A user bound "NAME=LOWER:UPPER" (the --bound flag).
struct Bound {
  std::string name;
  double lower = 0.0, upper = 0.0;
};
/// Parses "K=1:100". Throws InputError quoting `text` when malformed or lower >= upper.
Bound ParseBound(const std::string& text);

/// The variables a controller frees by default and the ones --free may add, with default bounds.
struct ControllerVariables {
  std::vector<VarSpec> default_free;
  std::vector<VarSpec> optional;
};
/// Table for "ppc-smc", "pi-d", "pdd2". Throws InputError for another name.
ControllerVariables VariablesFor(const std::string& controller);

struct DecisionOptions {
  std::vector<std::string> free;   ///< optional variables to free as well (--free)
  std::vector<std::string> fixed;  ///< default variables to hold at the base value (--fix)
  std::vector<Bound> bounds;       ///< bound overrides (--bound)
  double step_pos_max = 0.0;       ///< largest positive scenario step [m] (ppc-smc envelope)
  double step_neg_max = 0.0;       ///< largest negative scenario step magnitude [m]
  double envelope_margin = 1.1;    ///< p0 >= margin · step / σ
  /// ppc-smc: the funnel set from step-response requirements (requirements.h), 0 = not set.
  /// With a band B the envelope's final width is p_inf = B/(2·max(σ_L, σ_R)), so the envelope
  /// holds |e| below B/2 as t → ∞; with a settling time T_s as well, λ = ln((p0 − p_inf)/p_inf)/T_s,
  /// so that max(σ)·p(T_s) = B: while the envelope holds, |e| < B from T_s after the step on. Both
  /// then leave the decision space (p_inf_ratio, λ), and their values follow p0 and σ.
  double funnel_band_m = 0.0;
  double funnel_settle_s = 0.0;
};

class DecisionSpace {
 public:
  /// Builds the space for `controller` around `base` (all gains; the fixed ones keep these
  /// values). Throws InputError for an unknown --free/--fix/--bound name, a bound that leaves the
  /// structural range (a ratio outside (0, 1), a non-positive bound on a log-scale gain), a free
  /// gain missing from `base`, or an envelope requirement p0_min above p0's upper bound.
  static DecisionSpace Make(const std::string& controller, const GainMap& base,
                            const DecisionOptions& options);

  const std::string& controller() const { return controller_; }
  std::size_t size() const { return vars_.size(); }
  const std::vector<VarSpec>& vars() const { return vars_; }
  const GainMap& base() const { return base_; }

  /// The full gain set at the unit-box point u (each u_i clamped to [0, 1]).
  GainMap Decode(const std::vector<double>& u) const;
  /// The unit-box point of a gain set (values outside the bounds are clamped).
  std::vector<double> Encode(const GainMap& gains) const;
  /// Variable values (in their own units, e.g. g_s_ratio) at u.
  std::vector<double> Values(const std::vector<double>& u) const;

  /// Smallest p0 that keeps the largest step inside the envelope for these σ_L, σ_R [m].
  double P0Min(double sigma_L, double sigma_R) const;

  /// A canonical text of the space (names, bounds, scales, fixed values) for fingerprints.
  std::string Describe() const;

 private:
  double ToValue(std::size_t i, double u, double lower) const;
  double ToUnit(std::size_t i, double value, double lower) const;
  double EffectiveLower(std::size_t i, const GainMap& partial) const;
  double P0Upper() const;

  std::string controller_;
  GainMap base_;
  std::vector<VarSpec> vars_;
  DecisionOptions options_;
  bool ppc_ = false;
};

}  // namespace pneutune::tune
