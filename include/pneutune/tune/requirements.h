// SPDX-License-Identifier: MIT
#pragma once
// Step-response requirements in a control engineer's words, e.g. "settle=0.2,band=20um,overshoot=5%":
//   settle     settling time into the band after each scenario step [s] (suffix s or ms)
//   band       the settling band, and the steady-state error the run must end within [m]
//              (suffix m, mm, um or nm; default: the experiment's band, 2 % of the step)
//   overshoot  largest overshoot as a fraction of the step (suffix %; 0 = none at all)
// Each one given becomes a tuning constraint over every scenario, and for PPC-SMC the funnel is
// set from them so the prescribed performance is the stated requirement (decision_vars.h:
// p_inf from the band, λ from the settling time). Compare and the tuner's summary report each as
// held or missed.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "pneutune/metrics/metrics.h"

namespace pneutune::tune {

struct Requirements {
  std::optional<double> settle_s;   ///< settling time limit [s]
  std::optional<double> band_m;     ///< settling band and steady-state error limit [m]
  std::optional<double> overshoot;  ///< overshoot limit, fraction of |step| [-]

  bool any() const { return settle_s || band_m || overshoot; }
  /// The constraint names of the given requirements, in this order: "settle", "band", "overshoot".
  std::vector<std::string> Names() const;
  /// "settle=0.2s,band=20um,overshoot=5%" (6 significant digits; parses back), "" when none.
  std::string ToText() const;
};

/// Parses the --require text. Throws InputError quoting the item for an unknown key, a missing or
/// malformed value, a repeated key, or a value out of range (settle, band > 0; 0 <= overshoot < 1).
Requirements ParseRequirements(const std::string& text);

/// One requirement judged on one run: the value it had and the limit. Constraint form
/// g = value/limit − 1 (held when <= 0); for overshoot = 0 the limit is 1e-3 of the step.
struct RequirementCheck {
  std::string name;  ///< "settle", "band" or "overshoot"
  double value = 0.0, limit = 0.0;
  double scale = 1.0;  ///< what the constraint divides by: the limit, or the overshoot floor
  bool held() const { return value <= limit; }
  /// The constraint value, g <= 0 when held (+inf for a diverged or unsettled run).
  double g() const { return value / scale - 1.0; }
};

/// The requirements judged on a run's metrics; `step` is the run's reference step [m] (overshoot
/// is relative to it). A diverged run misses every requirement.
std::vector<RequirementCheck> CheckRequirements(const Requirements& req, const Metrics& m, double step);

/// A requirement judged over several runs (the scenarios of a tuning, the plants of a compare).
struct RequirementVerdict {
  std::string name;
  double limit = 0.0;
  double worst = 0.0;  ///< the largest value over the runs (+inf: a run diverged or never settled)
  std::size_t runs = 0, held_runs = 0;
  /// settle: the band(s) the runs' settling times were measured in ("±50 um band", "±2 % band =
  /// ±20 to ±60 um" over steps of 1 and 3 mm); empty for the other requirements.
  std::string band;
  bool held() const { return runs > 0 && held_runs == runs; }
  /// The worst value in the requirement's unit, "0.153 s", "12.1 um", "3.2 %", or "not reached".
  std::string WorstText() const;
  /// "settling time <= 0.2 s: held (worst 0.153 s, 4 of 4 runs, ±20 um band)" or "... MISSED (...)".
  std::string Text() const;
};

/// The constraint value of a requirement whose run diverged or never settled (a finite cap, so the
/// search still ranks such points).
inline constexpr double kRequirementCap = 10.0;

/// The tightest value of requirement `name` that one gain set held over every scenario, from the
/// lowest constraint value g_min the search saw for it (closed_loop_objective: g = worst/limit − 1
/// over the scenarios, capped at 10 for a run that diverged or never settled): limit·(1 + g_min).
/// nullopt when the search never got below the cap, and for "overshoot = 0", whose constraint is
/// scaled per step. It tells how far a missed requirement is from reach, e.g. "settle <= 0.2 s
/// missed; 0.27 s was held" (by a gain set that may have missed the others).
std::optional<double> TightestReached(const Requirements& req, const std::string& name, double g_min);

/// Every requirement over `runs`, run i with reference step steps[i] [m].
std::vector<RequirementVerdict> JudgeRequirements(const Requirements& req, const std::vector<Metrics>& runs,
                                                  const std::vector<double>& steps);

}  // namespace pneutune::tune
