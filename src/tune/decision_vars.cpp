// SPDX-License-Identifier: MIT
#include "pneutune/tune/decision_vars.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/text_list.h"

namespace pneutune::tune {
namespace {

VarSpec LogScaledVar(std::string name, double lo, double hi, std::string unit, std::string note) {
  return {std::move(name), lo, hi, VarScale::kLog, std::move(unit), std::move(note)};
}
VarSpec LinearVar(std::string name, double lo, double hi, std::string unit, std::string note) {
  return {std::move(name), lo, hi, VarScale::kLinear, std::move(unit), std::move(note)};
}

bool IsRatio(const std::string& name) { return name == "g_s_ratio" || name == "p_inf_ratio"; }
bool IsSigma(const std::string& name) { return name == "sigma_L" || name == "sigma_R"; }

std::string NamesOf(const std::vector<VarSpec>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s.name;
  return out;
}

}  // namespace

Bound ParseBound(const std::string& text) {
  const auto eq = text.find('=');
  const auto colon = text.find(':', eq == std::string::npos ? 0 : eq);
  Bound b;
  if (eq == std::string::npos || eq == 0 || colon == std::string::npos) {
    throw InputError("decision.bounds '" + text + "': expected NAME=LOWER:UPPER (e.g. K=1:100)");
  }
  b.name = text.substr(0, eq);
  if (!ParseFiniteNumber(text.substr(eq + 1, colon - eq - 1), b.lower) ||
      !ParseFiniteNumber(text.substr(colon + 1), b.upper)) {
    throw InputError("decision.bounds '" + text + "': expected finite numbers LOWER:UPPER");
  }
  if (!(b.lower < b.upper)) {
    throw InputError("decision.bounds '" + text + "': expected LOWER < UPPER, got " + FormatDouble(b.lower) +
                     " >= " + FormatDouble(b.upper));
  }
  return b;
}

ControllerVariables VariablesFor(const std::string& controller) {
  ControllerVariables v;
  if (controller == "ppc-smc") {
    v.default_free = {
        LogScaledVar("K", 1.0, 1000.0, "1/s", "sliding-surface slope s = de~/dt + K e~"),
        // LVDT noise enters w = g_d (r* - y + y_n) with gain g_d, the law with g_d/g_s: a small g_d
        // with a small ratio keeps the authority and cuts the noise, so both ranges are wide.
        LogScaledVar("g_d", 1.0, 2000.0, "1/s^2", "inner-loop gain w = g_d (r* - y + y_n)"),
        LogScaledVar("g_s_ratio", 0.005, 0.999, "-", "g_s = g_s_ratio * g_d, so 0 < g_s < g_d"),
        LogScaledVar("T_LPF", 1e-3, 0.1, "s", "filter Q time constant"),
        LogScaledVar("p0", 1e-3, 0.1, "m",
                     "envelope at the step; lower bound raised to margin * step / sigma"),
        LogScaledVar("p_inf_ratio", 0.01, 0.99, "-", "p_inf = p_inf_ratio * p0, so p_inf < p0"),
        LogScaledVar("lambda", 0.1, 100.0, "1/s", "envelope decay rate"),
    };
    v.optional = {
        LinearVar("sigma_L", 0.05, 0.99, "-", "lower envelope fraction, in (0, 1)"),
        LinearVar("sigma_R", 0.05, 0.99, "-", "upper envelope fraction, in (0, 1)"),
        LogScaledVar("b0", 0.1, 1000.0, "1/s", "boundary-layer width of sat(s/b0), in the unit of s"),
        LogScaledVar("h_d", 10.0, 5000.0, "rad/s", "pseudo-differentiator cut-off"),
        LogScaledVar("rdd_max", 0.01, 1000.0, "m/s^2", "reference acceleration bound in r*"),
        LogScaledVar("f_s", 20.0, 2000.0, "N*s/m", "nominal viscous coefficient of the factorization"),
    };
  } else if (controller == "pi-d") {
    // The inner loop's g_d and the D filter's h_d are PI-D's own design knobs (as T_LPF and g_d
    // are PPC-SMC's), so they are free by default: the comparison gives each controller its knobs.
    v.default_free = {
        LogScaledVar("Kp", 0.1, 1000.0, "-", "proportional gain on the error (r* per m of error)"),
        LogScaledVar("Ki", 0.01, 1e4, "1/s", "integral gain on the error"),
        LogScaledVar("Kd", 1e-4, 10.0, "s", "derivative gain on the measured output"),
        LogScaledVar("g_d", 1.0, 2000.0, "1/s^2", "inner-loop gain w = g_d (r* - y + y_n)"),
        LogScaledVar("h_d", 10.0, 5000.0, "rad/s", "pseudo-differentiator cut-off"),
    };
    v.optional = {
        LogScaledVar("T_LPF", 1e-4, 0.1, "s",
                     "inner-loop filter (0 = Aoki et al.'s unfiltered factorization)"),
        LogScaledVar("f_s", 20.0, 2000.0, "N*s/m", "nominal viscous coefficient of the factorization"),
    };
  } else if (controller == "pdd2") {
    // About 1.5 decades around the pole-placement design (974, 90.9, 2.27, 300): most of a wider
    // box is unstable or noise-saturated, and random global samples are wasted there.
    v.default_free = {
        LogScaledVar("Kp", 10.0, 3e4, "V/m", "proportional gain"),
        LogScaledVar("Kd", 0.1, 3e3, "V*s/m", "derivative gain"),
        LogScaledVar("Kdd", 1e-3, 100.0, "V*s^2/m", "second-derivative gain"),
        LogScaledVar("h_d", 20.0, 3000.0, "rad/s", "cut-off of the state-variable filter"),
    };
  } else {
    throw InputError("controller: expected ppc-smc, pi-d or pdd2, got '" + controller + "'");
  }
  return v;
}

DecisionSpace DecisionSpace::Make(const std::string& controller, const GainMap& base,
                                  const DecisionOptions& options) {
  DecisionSpace s;
  s.controller_ = controller;
  s.base_ = base;
  s.options_ = options;
  s.ppc_ = controller == "ppc-smc";
  const ControllerVariables table = VariablesFor(controller);
  const auto find = [](const std::vector<VarSpec>& v, const std::string& name) {
    return std::find_if(v.begin(), v.end(), [&](const VarSpec& x) { return x.name == name; });
  };
  for (const auto& f : options.fixed) {
    if (find(table.default_free, f) == table.default_free.end()) {
      throw InputError("decision.fixed " + f + ": expected one of the default variables of " + controller +
                       " (" + NamesOf(table.default_free) + ")");
    }
  }
  for (const auto& f : options.free) {
    if (std::find(options.fixed.begin(), options.fixed.end(), f) != options.fixed.end()) {
      throw InputError("decision.free " + f + ": also fixed; a variable is either free or fixed");
    }
    if (find(table.optional, f) == table.optional.end() &&
        find(table.default_free, f) == table.default_free.end()) {
      throw InputError("decision.free " + f + ": expected one of the optional variables of " + controller +
                       " (" + NamesOf(table.optional) + ")");
    }
  }
  for (const auto& v : table.default_free) {
    if (std::find(options.fixed.begin(), options.fixed.end(), v.name) == options.fixed.end())
      s.vars_.push_back(v);
  }
  for (const auto& v : table.optional) {
    if (std::find(options.free.begin(), options.free.end(), v.name) != options.free.end())
      s.vars_.push_back(v);
  }
  if (s.ppc_ && options.funnel_band_m > 0.0) {
    // The funnel comes from the requirements: p_inf (and λ with a settling time) are not searched.
    std::vector<std::string> set_by_requirements = {"p_inf_ratio"};
    if (options.funnel_settle_s > 0.0) set_by_requirements.push_back("lambda");
    for (const std::string& name : set_by_requirements) {
      const bool asked = std::find(options.free.begin(), options.free.end(), name) != options.free.end() ||
                         std::any_of(options.bounds.begin(), options.bounds.end(),
                                     [&](const Bound& b) { return b.name == name; });
      if (asked) {
        throw InputError("decision " + name + ": set from the requirements (band" +
                         (name == "lambda" ? std::string(", settle") : std::string()) +
                         ") for ppc-smc; it cannot also be freed or bounded");
      }
      s.vars_.erase(
          std::remove_if(s.vars_.begin(), s.vars_.end(), [&](const VarSpec& v) { return v.name == name; }),
          s.vars_.end());
    }
    // The settling time bounds how slowly the funnel may close, not how fast: λ is searched as a
    // factor ≥ 1 on the slowest decay that brings the envelope into the band at the required time,
    // so every candidate's funnel lies inside the band from then on.
    if (options.funnel_settle_s > 0.0) {
      s.vars_.push_back(LogScaledVar("lambda_factor", 1.0, 20.0, "-",
                                     "lambda = lambda_factor * lambda_req(p0), lambda_req: the envelope "
                                     "reaches the band at the required settling time"));
    }
    // The sliding variable s = ė̃ + K·ẽ grows as 1/p (ė̃ ∝ ḣ = ė/p − e·ṗ/p²), so a funnel narrowed
    // to the band needs a boundary layer b0 wider by the same factor, or sat(s/b0) turns bang-bang
    // and the run leaves the funnel (measured on Table 2: p_inf = 1 mm fails at b0 = 20 and holds at
    // 200). b0 is therefore searched too, its range scaled from the 10 mm p_inf it was set for.
    auto b0 = std::find_if(s.vars_.begin(), s.vars_.end(), [](const VarSpec& v) { return v.name == "b0"; });
    if (b0 == s.vars_.end()) {
      s.vars_.push_back(*find(table.optional, "b0"));
      b0 = s.vars_.end() - 1;
    }
    const double p_inf = options.funnel_band_m / (2.0 * std::max(base.at("sigma_L"), base.at("sigma_R")));
    b0->upper *= std::max(1.0, 1e-2 / p_inf);
    b0->note += "; freed and widened because the funnel is set from the requirements";
    const double step_max = std::max(options.step_pos_max, options.step_neg_max);
    if (!(options.funnel_band_m < step_max)) {
      throw InputError("requirements: band " + FormatDouble(options.funnel_band_m) +
                       " m: expected a band below the largest scenario step (" + FormatDouble(step_max) +
                       " m) for a PPC-SMC funnel to narrow into");
    }
  }
  for (const auto& b : options.bounds) {
    auto it =
        std::find_if(s.vars_.begin(), s.vars_.end(), [&](const VarSpec& x) { return x.name == b.name; });
    if (it == s.vars_.end()) {
      std::string hint;
      if (b.name == "g_s") hint = " (g_s is searched as g_s_ratio = g_s/g_d in (0, 1))";
      if (b.name == "p_inf") hint = " (p_inf is searched as p_inf_ratio = p_inf/p0 in (0, 1))";
      throw InputError("decision.bounds " + b.name + ": expected a free variable (" + NamesOf(s.vars_) + ")" +
                       hint);
    }
    if ((IsRatio(b.name) || IsSigma(b.name)) && !(b.lower > 0.0 && b.upper < 1.0)) {
      throw InputError("decision.bounds " + b.name + ": expected bounds inside (0, 1), got " +
                       FormatDouble(b.lower) + ":" + FormatDouble(b.upper));
    }
    if (it->scale == VarScale::kLog && !(b.lower > 0.0)) {
      throw InputError("decision.bounds " + b.name +
                       ": expected a lower bound > 0 (searched on a log scale), got " +
                       FormatDouble(b.lower));
    }
    it->lower = b.lower;
    it->upper = b.upper;
  }
  // Every gain the space writes must exist in the base set.
  for (const auto& v : s.vars_) {
    const std::string key = v.name == "g_s_ratio"       ? "g_s"
                            : v.name == "p_inf_ratio"   ? "p_inf"
                            : v.name == "lambda_factor" ? "lambda"
                                                        : v.name;
    if (!base.count(key))
      throw InputError("base gains: expected key '" + key + "' for " + controller + ", missing");
  }
  if (s.ppc_) {
    for (const char* k : {"sigma_L", "sigma_R", "p0", "p_inf", "g_s", "g_d"}) {
      if (!base.count(k))
        throw InputError(std::string("base gains: expected key '") + k + "' for ppc-smc, missing");
    }
    // The envelope requirement must be satisfiable inside p0's bounds at the most favourable σ.
    double sl = base.at("sigma_L"), sr = base.at("sigma_R");
    for (const auto& v : s.vars_) {
      if (v.name == "sigma_L") sl = v.upper;
      if (v.name == "sigma_R") sr = v.upper;
    }
    double p0_hi = base.at("p0");
    auto p0 = find(s.vars_, "p0");
    if (p0 != s.vars_.end()) p0_hi = p0->upper;
    const double need = s.P0Min(sl, sr);
    if (need > p0_hi) {
      throw InputError("p0: the largest scenario step needs p0 >= " + FormatDouble(need) +
                       " m to start inside the envelope (margin " + FormatDouble(options.envelope_margin) +
                       "), above p0's upper bound " + FormatDouble(p0_hi) + " m: raise that bound");
    }
  }
  return s;
}

double DecisionSpace::P0Min(double sigma_L, double sigma_R) const {
  if (!ppc_) return 0.0;
  double need = 0.0;
  if (options_.step_pos_max > 0) need = std::max(need, options_.step_pos_max / sigma_R);
  if (options_.step_neg_max > 0) need = std::max(need, options_.step_neg_max / sigma_L);
  return options_.envelope_margin * need;
}

double DecisionSpace::EffectiveLower(std::size_t i, const GainMap& partial) const {
  const VarSpec& v = vars_[i];
  if (ppc_ && v.name == "p0") {
    const double need = P0Min(partial.at("sigma_L"), partial.at("sigma_R"));
    // σ's own lower bound (below) guarantees need <= p0's upper bound; min() guards rounding.
    return std::min(std::max(v.lower, need), v.upper);
  }
  if (ppc_ && IsSigma(v.name)) {
    // σ small enough that even the largest p0 cannot hold the step is excluded: σ >= margin·A/p0_hi.
    const double step = v.name == "sigma_R" ? options_.step_pos_max : options_.step_neg_max;
    return std::min(std::max(v.lower, options_.envelope_margin * step / P0Upper()), v.upper);
  }
  return v.lower;
}

double DecisionSpace::P0Upper() const {
  for (const auto& v : vars_) {
    if (v.name == "p0") return v.upper;
  }
  return base_.at("p0");
}

double DecisionSpace::ToValue(std::size_t i, double u, double lower) const {
  const VarSpec& v = vars_[i];
  u = std::clamp(u, 0.0, 1.0);
  if (lower >= v.upper) return v.upper;
  // Clamped: exp(log(hi)) may round one ulp above hi.
  if (v.scale == VarScale::kLog) {
    return std::clamp(std::exp(std::log(lower) + u * (std::log(v.upper) - std::log(lower))), lower, v.upper);
  }
  return std::clamp(lower + u * (v.upper - lower), lower, v.upper);
}

double DecisionSpace::ToUnit(std::size_t i, double value, double lower) const {
  const VarSpec& v = vars_[i];
  if (lower >= v.upper) return 0.0;
  value = std::clamp(value, lower, v.upper);
  double u;
  if (v.scale == VarScale::kLog) {
    u = (std::log(value) - std::log(lower)) / (std::log(v.upper) - std::log(lower));
  } else {
    u = (value - lower) / (v.upper - lower);
  }
  return std::clamp(u, 0.0, 1.0);
}

GainMap DecisionSpace::Decode(const std::vector<double>& u) const {
  GainMap g = base_;
  std::size_t p0_index = vars_.size();
  double gs_ratio = -1.0, pinf_ratio = -1.0, lambda_factor = 1.0;
  // Pass 1: everything but p0 (its lower bound depends on σ_L, σ_R).
  for (std::size_t i = 0; i < vars_.size(); ++i) {
    const std::string& name = vars_[i].name;
    if (ppc_ && name == "p0") {
      p0_index = i;
      continue;
    }
    const double value = ToValue(i, u[i], EffectiveLower(i, g));
    if (name == "g_s_ratio") {
      gs_ratio = value;
    } else if (name == "p_inf_ratio") {
      pinf_ratio = value;
    } else if (name == "lambda_factor") {
      lambda_factor = value;
    } else {
      g[name] = value;
    }
  }
  if (p0_index < vars_.size()) g["p0"] = ToValue(p0_index, u[p0_index], EffectiveLower(p0_index, g));
  if (ppc_) {
    // A fixed ratio keeps the base ratio, so fixing g_s_ratio still scales g_s with g_d.
    if (gs_ratio < 0) gs_ratio = base_.at("g_s") / base_.at("g_d");
    if (pinf_ratio < 0) pinf_ratio = base_.at("p_inf") / base_.at("p0");
    g["g_s"] = gs_ratio * g.at("g_d");
    g["p_inf"] = pinf_ratio * g.at("p0");
    if (options_.funnel_band_m > 0.0) {
      // p0 >= margin·A/σ > B/σ_max = 2·p_inf (Make checks B < A), so λ > 0.
      const double sigma = std::max(g.at("sigma_L"), g.at("sigma_R"));
      g["p_inf"] = options_.funnel_band_m / (2.0 * sigma);
      if (options_.funnel_settle_s > 0.0) {
        g["lambda"] =
            lambda_factor * std::log((g.at("p0") - g.at("p_inf")) / g.at("p_inf")) / options_.funnel_settle_s;
      }
    }
  }
  return g;
}

std::vector<double> DecisionSpace::Values(const std::vector<double>& u) const {
  const GainMap g = Decode(u);
  std::vector<double> out(vars_.size());
  for (std::size_t i = 0; i < vars_.size(); ++i) {
    const std::string& name = vars_[i].name;
    if (name == "g_s_ratio") {
      out[i] = g.at("g_s") / g.at("g_d");
    } else if (name == "p_inf_ratio") {
      out[i] = g.at("p_inf") / g.at("p0");
    } else if (name == "lambda_factor") {
      out[i] = ToValue(i, u[i], vars_[i].lower);
    } else {
      out[i] = g.at(name);
    }
  }
  return out;
}

std::vector<double> DecisionSpace::Encode(const GainMap& gains) const {
  GainMap g = base_;
  for (const auto& [k, v] : gains) g[k] = v;
  std::vector<double> u(vars_.size(), 0.0);
  for (std::size_t i = 0; i < vars_.size(); ++i) {
    const std::string& name = vars_[i].name;
    double value;
    if (name == "g_s_ratio") {
      value = g.at("g_s") / g.at("g_d");
    } else if (name == "p_inf_ratio") {
      value = g.at("p_inf") / g.at("p0");
    } else if (name == "lambda_factor") {
      value = 1.0;  // the start closes its funnel at the required settling time exactly
    } else {
      value = g.at(name);
    }
    u[i] = ToUnit(i, value, EffectiveLower(i, g));
  }
  return u;
}

std::string DecisionSpace::Describe() const {
  std::ostringstream os;
  os << "controller=" << controller_ << ";margin=" << FormatDouble(options_.envelope_margin)
     << ";steps=" << FormatDouble(options_.step_pos_max) << "," << FormatDouble(options_.step_neg_max)
     << ";vars=";
  for (const auto& v : vars_) {
    os << v.name << "[" << FormatDouble(v.lower) << ":" << FormatDouble(v.upper)
       << (v.scale == VarScale::kLog ? "log" : "lin") << "]";
  }
  if (options_.funnel_band_m > 0.0) {
    os << ";funnel=" << FormatDouble(options_.funnel_band_m) << "," << FormatDouble(options_.funnel_settle_s);
  }
  os << ";base=";
  for (const auto& [k, v] : base_) os << k << "=" << FormatDouble(v) << ",";
  return os.str();
}

}  // namespace pneutune::tune
