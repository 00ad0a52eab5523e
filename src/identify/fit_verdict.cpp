// SPDX-License-Identifier: MIT
// The verdict on a fit: whether the tool can stand behind it, and if not, why and what to try.
//
// "ok" needs three things the result itself can show:
// - every log explained to its noise floor: the free-run RMS of y within
//   FitOptions::max_floor_ratio of sqrt(σ̂² + model_floor²), σ̂ estimated from the log alone
//   (log_condition.h). A least-squares optimum in a wrong basin or a model that cannot follow
//   the stage leaves a misfit well above the noise, however small the standard errors look;
// - the solve that produced the estimate converged (an iteration limit is not a minimum). That
//   is the last stage, which frees the whole set (or the contest run that beat it); an earlier
//   stage that stopped at its limit only handed a point on, and is a warning;
// - no free parameter at a bound (the optimum lies outside the bounds, or the bound is what
//   holds the parameter: in both cases its interval is meaningless);
// - at least one free parameter determined. With none, the logs single out no estimate: every
//   point along the undetermined directions fits as well, and a misfit at the floor says
//   nothing (a fit with as many unknowns as residuals has cost 0).
// Anything else the report shows (some parameters these logs cannot determine, a pole-swap tie)
// is stated next to the verdict but does not by itself withhold it.

#include <cmath>
#include <sstream>
#include <string>

#include "pneutune/identify/fit.h"

namespace pneutune {
namespace {

std::string Fmt(double x, int digits = 3) {
  std::ostringstream os;
  os.precision(digits);
  os << x;
  return os.str();
}

bool Converged(const std::string& termination) { return termination.rfind("CONVERGENCE", 0) == 0; }

}  // namespace

const char* VerdictName(FitVerdict v) {
  switch (v) {
    case FitVerdict::kOk:
      return "ok";
    case FitVerdict::kNotTrusted:
      return "NOT TRUSTED";
    case FitVerdict::kFailed:
      return "FAILED";
  }
  return "FAILED";
}

void JudgeFit(FitResult& r) {
  r.problems.clear();
  r.advice.clear();
  r.interval_caveats.clear();
  const FitOptions& o = r.options;
  const bool inverse = o.method == FitMethod::kInverseModel;
  bool above_floor = false, moving_start = false, at_bound = false, not_converged = false;
  double worst_ratio = 0.0;
  for (const auto& l : r.logs) {
    const std::string name = l.path.empty() ? "(in memory)" : l.path;
    if (!l.starts_at_rest) moving_start = true;
    worst_ratio = std::max(worst_ratio, std::isfinite(l.floor_ratio) ? l.floor_ratio : HUGE_VAL);
    if (!(l.floor_ratio <= o.max_floor_ratio)) {
      above_floor = true;
      r.problems.push_back(name + ": not explained to its noise floor: free-run RMS " + Fmt(l.rms) +
                           " m is " + Fmt(l.floor_ratio) + "x the floor (noise " + Fmt(l.noise_floor) +
                           " m estimated from the log; the limit is " + Fmt(o.max_floor_ratio) + "x)");
    }
  }
  if (!r.termination.empty() && !Converged(r.termination)) {
    not_converged = true;
    r.problems.push_back("the solve that produced the estimate did not converge: " + r.termination);
  }
  bool any_determined = false;
  for (const auto& e : r.estimates) {
    if (!e.at_bound.empty()) {
      at_bound = true;
      r.problems.push_back(e.key + " ended at its " + e.at_bound + " bound");
    }
    any_determined = any_determined || e.determined;
  }
  const bool none_determined = !r.estimates.empty() && !any_determined;
  if (none_determined) {
    r.problems.push_back("none of the " + std::to_string(r.estimates.size()) +
                         " free parameters is determined by these logs (all NOT DETERMINED)");
  }

  if (!r.ok) {
    r.verdict = FitVerdict::kFailed;
  } else {
    r.verdict = r.problems.empty() ? FitVerdict::kOk : FitVerdict::kNotTrusted;
  }

  if (above_floor) {
    if (!moving_start && o.initial_state == InitialState::kRest)
      r.advice.push_back("if a log does not start at rest: --initial-state auto or free");
    r.advice.push_back(
        "free the film dynamics (--free sigma0,sigma2,Fc,Fs,vs,T_air,K_air,u_bias,tau_hp,tau_hn) or the "
        "presliding damping (sigma1): the default free set assumes Table 2's film and sigma1");
    r.advice.push_back(
        "give more or richer logs: steps of several amplitudes in both directions, time at rest before each "
        "step, slow motion through the Stribeck region");
    r.advice.push_back("check the log's units (--units) and that u is the command the valve saw");
  }
  if (not_converged)
    r.advice.push_back("raise --max-iterations, or start from a plant file closer to the stage");
  if (at_bound)
    r.advice.push_back("widen the bound (--bound KEY=LO:HI) or check the starting plant and the units");
  if (none_determined)
    r.advice.push_back(
        "fit fewer parameters (--free), give more or richer logs, or use a smaller --decimate");

  // Intervals.
  if (above_floor && !inverse) {
    r.interval_caveats.push_back(
        "the standard errors assume white-noise residuals; the worst log's misfit is " + Fmt(worst_ratio) +
        "x its noise floor, so the error is dominated by model error the intervals do not cover");
  }
  if (at_bound) r.interval_caveats.push_back("parameters at a bound have no meaningful interval");
  for (std::size_t i = 0; i < r.correlation.size(); ++i) {
    for (std::size_t j = i + 1; j < r.correlation[i].size(); ++j) {
      const double c = r.correlation[i][j];
      if (std::isfinite(c) && std::abs(c) > 0.99) {
        r.interval_caveats.push_back(r.free[i] + " and " + r.free[j] + " are correlated at " + Fmt(c, 4) +
                                     ": each interval holds only with the other free; their combination is "
                                     "better determined than either");
      }
    }
  }
  // The profile does not linearize at the estimate, so it still answers where a bound lies
  // inside the interval or a correlated pair's valley bends; it cannot undo model error.
  if (!r.interval_caveats.empty() && !r.profile.ran) {
    r.advice.push_back(
        "--profile NAMES|all offers profile-likelihood intervals, which do not rely on the linearization "
        "at the estimate (one refit of the other parameters per trial value: slower)");
  }
}

}  // namespace pneutune
