// SPDX-License-Identifier: MIT
#pragma once
// Profile-likelihood intervals (`fit --profile`): for a free parameter θ_i, the cost minimized over
// every other free parameter and the start states with θ_i held at a trial value, and the two
// values on either side of the estimate where that minimum has risen by Δ = ½·χ²₁(0.95) = 1.9207
// residual variances s² (the s² of the standard errors) above the optimum.
//
// Why: the Jacobian interval θ̂ ± 1.96·σ is the profile interval of the model linearized at the
// estimate (for a linear model the profile rises as ½(θ − θ̂)²·s²/σ², so it reaches Δ·s² exactly at
// ±1.96σ). Where the linearization does not hold over the interval — a bound inside it, a
// near-degenerate pair of parameters whose valley bends, a misfit that makes the cost surface
// other than the noise's — the profile still says where the data stop tolerating θ_i, and it may
// do so differently on each side. It does not repair a wrong model: with misfit above the floor
// the residuals are not white and no interval from the cost holds (the caveat stays).
//
// Each refit starts from the last converged point on the same side (a continuation from the
// optimum), with a bounded iteration budget; an end is found by bracketing (the first trial at
// the Jacobian end, then steps sized by the quadratic extrapolation of the rise) and a root
// search (the quadratic's root while it lies in the bracket, Illinois regula falsi otherwise).
// A refit that does not converge has its step halved from the last converged point (twice at
// most). A side reports no number when its bound comes first, a refit still does not converge,
// or its refit budget runs out.

#include <iosfwd>
#include <string>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/io/log_csv.h"

namespace pneutune {

struct ProfileOptions {
  std::vector<std::string> keys;  ///< canonical keys, each free in the fit (ParseProfileKeys)
  /// Solver iterations per refit: from a neighbouring converged point a refit takes
  /// 2-10 (measured on the tests' logs); one that needs more is not near a profile point.
  int max_refit_iterations = 50;
  /// Refits per side: up to ~6 to bracket the end, ~4 to pin it to kRiseTolerance.
  int max_refits_per_side = 14;
  std::ostream* progress = nullptr;  ///< one line per refit (refits done / at most)
};

/// |rise − Δ| accepted at an end, in units of s². A 0.01 error in the rise moves an end by
/// 0.01/(2Δ) = 0.26 % of its distance from the estimate (where the profile is near quadratic).
inline constexpr double kProfileRiseTolerance = 0.01;

/// The keys of `--profile`: "all" (every free parameter) or a comma-separated list (user or
/// canonical keys, "Fs" = "dF"). Throws InputError naming --profile and the value for an empty
/// list, an unknown key, a key given twice, or a parameter that is not free in this fit.
std::vector<std::string> ParseProfileKeys(const std::string& spec, const std::vector<std::string>& free);

/// Computes the profile intervals of opt.keys for `r` (the result of Fit(logs, …) or of
/// TightenContinuity, whose options it refits with) and stores them in r.profile; refreshes the
/// verdict's advice (JudgeFit). A fit that is not ok is left as it is, with a note.
void ProfileLikelihood(const std::vector<LogData>& logs, FitResult& r, const ProfileOptions& opt);

/// The rise (profile cost − optimum cost)/s² at one value of `key`: the optimum re-converged as
/// ProfileLikelihood does, then one refit with `key` held at `value` straight from it (no
/// continuation). NaN when a solve does not converge within `max_iterations`. For checking an
/// end, or a value of interest, independently of the search.
double ProfileRise(const std::vector<LogData>& logs, const FitResult& r, const std::string& key, double value,
                   int max_iterations = 50);

/// "found", "open at bound", "not converged", "not reached" or "not computed".
const char* ProfileEndStatusName(ProfileEndStatus s);

}  // namespace pneutune
