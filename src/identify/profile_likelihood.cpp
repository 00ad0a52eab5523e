// SPDX-License-Identifier: MIT
// Profile-likelihood intervals: the refits, the bracketing and the root search
// (profile_likelihood.h says why and what is reported).

#include "pneutune/identify/profile_likelihood.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <ostream>
#include <set>
#include <sstream>

#include "pneutune/identify/fit_logs.h"
#include "pneutune/identify/fit_solve.h"
#include "pneutune/identify/free_parameters.h"
#include "pneutune/identify/residual_model.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

std::string Num(double x, int digits = 5) {
  std::ostringstream os;
  os.precision(digits);
  os << x;
  return os.str();
}

std::string Label(const std::string& k) { return k == "dF" ? "Fs-Fc" : k; }

bool Converged(const StageSummary& st) {
  return std::isfinite(st.final_cost) && st.termination.rfind("CONVERGENCE", 0) == 0;
}

/// A refit with one parameter held, from a neighbouring converged point.
struct Refit {
  bool converged = false;
  double cost = 0.0;
  PlantParams<double> params;
  std::string termination;
  std::string at_bounds;  ///< the other free parameters that ended on a bound ("" none)
};

/// What every side of every parameter shares: the model (its start states move with each
/// refit), the optimum the rises are measured from, and the count of refits.
struct Profiler {
  ResidualModel& model;
  FitOptions refit_options;
  std::vector<FreeParameter> full;  ///< recentred at the optimum (θ = 0 there)
  PlantParams<double> optimum;
  std::vector<double> optimum_starts;
  double cost0 = 0.0, s2 = 1.0, delta = kProfileDelta;
  const ProfileOptions& opt;
  int refits = 0, max_refits = 0;
  double lowest_rise = 0.0;
  std::string lowest_at;

  Refit Run(const FreeParameter& fixed, double value, const PlantParams<double>& from) {
    std::vector<FreeParameter> others;
    for (const auto& f : full) {
      if (f.key != fixed.key) others.push_back(f);
    }
    Refit rf;
    rf.params = from;
    SetFreeKeyValue(rf.params, fixed.key, value);
    IdentificationProblem b = model.Build(rf.params, Recenter(others, rf.params));
    const StageSummary st = Solve(b, refit_options, "profile " + fixed.key);
    ++refits;
    rf.termination = st.termination;
    rf.converged = Converged(st);
    rf.cost = st.final_cost;
    if (std::isfinite(st.final_cost)) rf.params = ApplyFree(rf.params, b.set, b.theta);
    // Named in the note of a refit that does not converge: measured, with --bound vs=0.005:0.015
    // on the shipped logs, every refit of Fs-Fc's lower side that ran out of iterations had
    // ended with vs exactly on its bound (the trust region's steps projected onto the box).
    if (!rf.converged && std::isfinite(st.final_cost)) {
      for (const auto& f : Recenter(others, rf.params)) {
        const int side = f.BoundAtReference();
        if (side == 0) continue;
        rf.at_bounds += (rf.at_bounds.empty() ? "" : ", ") + Label(f.key) + " at its " +
                        (side < 0 ? "lower" : "upper") + " bound " +
                        FormatDouble(side < 0 ? f.lower : f.upper);
      }
    }
    return rf;
  }

  /// One side (-1 lower, +1 upper) of parameter `i`; `h` the first step in θ (> 0).
  ProfileEnd Side(std::size_t i, int side, double h, const std::string& tag) {
    const FreeParameter& f = full[i];
    const double tb = side < 0 ? f.ThetaLower() : f.ThetaUpper();
    const double bound = side < 0 ? f.lower : f.upper;
    const char* name = side < 0 ? "lower" : "upper";
    ProfileEnd end;
    auto open_at_bound = [&](const std::string& why) {
      end.status = ProfileEndStatus::kOpenAtBound;
      end.value = bound;
      end.note = why;
      return end;
    };
    // The fit's own test of "at a bound" (parameter_uncertainty.cpp), so that the two agree.
    if (f.BoundAtReference() == side)
      return open_at_bound("the estimate is at its " + std::string(name) + " bound " + FormatDouble(bound));
    model.RestoreStarts(optimum_starts);
    PlantParams<double> from = optimum;  // the last converged point on this side, at θ_i = t_from
    std::vector<double> from_starts = optimum_starts;
    double t_from = 0.0;
    // g(t) = rise/s² − Δ at θ_i = t; false when the refit did not converge (end says so).
    auto eval = [&](double t, double& g) {
      ++end.refits;
      const double value = f.Value(t);
      const Refit rf = Run(f, value, from);
      end.last_tried = value;
      end.rise = std::isfinite(rf.cost) ? (rf.cost - cost0) / s2 : rf.cost;
      if (opt.progress != nullptr) {
        *opt.progress << "profile: [" << tag << "] " << name << ": " << Label(f.key) << " = " << Num(value, 7)
                      << (rf.converged
                              ? ", cost rise " + Num(end.rise, 4) + " s^2 (target " + Num(delta, 5) + ")"
                              : ", refit did not converge")
                      << "; " << refits << " of at most " << max_refits << " refits done\n"
                      << std::flush;
      }
      if (!rf.converged) {
        model.RestoreStarts(from_starts);  // the next refit starts from a converged point again
        end.status = ProfileEndStatus::kNotConverged;
        end.note =
            "the refit at " + Label(f.key) + " = " + FormatDouble(value) + " did not converge within " +
            std::to_string(refit_options.max_iterations) + " iterations (" + rf.termination + ")" +
            (rf.at_bounds.empty() ? std::string()
                                  : "; it ended with " + rf.at_bounds + ", which the refit presses against");
        return false;
      }
      from = rf.params;
      from_starts = model.SavedStarts();
      t_from = t;
      g = end.rise - delta;
      if (end.rise < lowest_rise) {
        lowest_rise = end.rise;
        lowest_at = Label(f.key) + " = " + FormatDouble(value);
      }
      return true;
    };
    auto found = [&](double t) {
      end.status = ProfileEndStatus::kFound;
      end.value = f.Value(t);
      end.note.clear();
      return end;
    };
    auto out_of_budget = [&](const std::string& why) {
      end.status = ProfileEndStatus::kNotReached;
      end.note = why + " within " + std::to_string(opt.max_refits_per_side) + " refits";
      return end;
    };

    // Bracketing: from the estimate (g = −Δ) outwards. The first trial is the Jacobian end; each
    // next one where a quadratic through the estimate and the last point reaches Δ, 10 % beyond
    // (so that it usually brackets), but at most ×4 (a flat profile is not extrapolated far)
    // and never past the bound, where the side ends open.
    double t_in = 0.0, g_in = -delta;
    double t = side * h;
    if (std::isfinite(tb) && side * t >= side * tb) t = tb;
    double g = 0.0;
    constexpr int kMaxHalvings = 2;
    int halvings = 0;
    for (;;) {
      if (end.refits >= opt.max_refits_per_side) {
        return out_of_budget("the cost rose by at most " + Num(end.rise, 4) + " s^2 up to " + Label(f.key) +
                             " = " + FormatDouble(end.last_tried));
      }
      if (!eval(t, g)) {
        // A step too long for the refit's budget (the other parameters have far to go, or one of
        // them meets its bound on the way): half the step from the last converged point, twice
        // at most, before the side is reported as not converged.
        if (halvings == kMaxHalvings) return end;
        ++halvings;
        t = t_from + 0.5 * (t - t_from);
        continue;
      }
      if (std::abs(g) <= kProfileRiseTolerance) return found(t);
      if (g > 0.0) break;
      t_in = t;
      g_in = g;
      if (t == tb) {
        return open_at_bound("the cost rises by only " + Num(end.rise, 4) + " s^2 (< " + Num(delta, 5) +
                             ") at the " + name + " bound " + FormatDouble(bound));
      }
      const double rise = g + delta;
      const double factor = std::clamp(rise > 0.0 ? 1.1 * std::sqrt(delta / rise) : 4.0, 1.05, 4.0);
      t *= factor;
      if (std::isfinite(tb) && side * t >= side * tb) t = tb;
    }
    // Root search on [t_in (g < 0), t_out (g > 0)]. First choice: where the quadratic through the
    // estimate and the last point reaches Δ (exact for a quadratic profile, and the error shrinks
    // by ~|cubic/quadratic term|·t per step near one: 1 refit more where a secant from the
    // estimate, which undershoots a convex rise, needed 2). Where it falls outside the bracket,
    // Illinois regula falsi: secant steps that halve the retained end's g when the same end is
    // kept twice, so that a curved profile does not stall the search on one side of the root.
    double t_out = t, g_out = g, t_last = t;
    int last = 0;
    while (end.refits < opt.max_refits_per_side) {
      const double rise = g + delta;
      const double tq = rise > 0.0 ? t_last * std::sqrt(delta / rise) : t_in;
      const bool inside = (tq - t_in) * (tq - t_out) < 0.0;
      const double tn = inside ? tq : t_in - g_in * (t_out - t_in) / (g_out - g_in);
      t_last = tn;
      if (!eval(tn, g)) return end;
      if (std::abs(g) <= kProfileRiseTolerance) return found(tn);
      if (g < 0.0) {
        t_in = tn;
        g_in = g;
        if (last < 0) g_out *= 0.5;
        last = -1;
      } else {
        t_out = tn;
        g_out = g;
        if (last > 0) g_in *= 0.5;
        last = 1;
      }
    }
    return out_of_budget("the end lies between " + FormatDouble(f.Value(t_in)) + " and " +
                         FormatDouble(f.Value(t_out)) + " but was not pinned to ±" +
                         Num(kProfileRiseTolerance, 2) + " s^2");
  }
};

}  // namespace

const char* ProfileEndStatusName(ProfileEndStatus s) {
  switch (s) {
    case ProfileEndStatus::kFound:
      return "found";
    case ProfileEndStatus::kOpenAtBound:
      return "open at bound";
    case ProfileEndStatus::kNotConverged:
      return "not converged";
    case ProfileEndStatus::kNotReached:
      return "not reached";
    case ProfileEndStatus::kNotComputed:
      break;
  }
  return "not computed";
}

std::vector<std::string> ParseProfileKeys(const std::string& spec, const std::vector<std::string>& free) {
  if (spec == "all") return free;
  std::string all;
  for (const auto& k : free) all += (all.empty() ? "" : ",") + k;
  if (spec.empty())
    throw InputError("--profile: expected 'all' or parameter names (free: " + all + "), got ''");
  std::vector<std::string> keys;
  std::set<std::string> seen;
  std::size_t pos = 0;
  for (;;) {
    const std::size_t comma = spec.find(',', pos);
    const std::string item = spec.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    if (item.empty()) throw InputError("--profile '" + spec + "': empty name in the list");
    const std::string key = CanonicalFreeKey(item, "--profile");
    if (std::find(free.begin(), free.end(), key) == free.end()) {
      throw InputError("--profile " + item + ": not a free parameter of this fit (free: " + all +
                       "); add it to --free or profile one of those");
    }
    if (!seen.insert(key).second) throw InputError("--profile: parameter '" + item + "' given twice");
    keys.push_back(key);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return keys;
}

namespace {

/// The fit's problem rebuilt and its optimum re-converged (the model of Fit() and its start
/// states are gone with it).
struct Prepared {
  std::unique_ptr<ResidualModel> model;
  FitOptions options;               ///< the fit's, with the refit budget
  std::vector<FreeParameter> full;  ///< recentred at the optimum
  PlantParams<double> optimum;
  StageSummary solve;
  double s2 = 1.0;
  std::string failure;  ///< why there is no optimum ("" = there is)
};

Prepared Prepare(const std::vector<LogData>& logs, const FitResult& r, int max_iterations) {
  Prepared pp;
  pp.options = r.options;
  pp.options.free = r.free;
  pp.options.progress = nullptr;
  pp.options.max_iterations = max_iterations;
  const std::vector<std::size_t> order = CanonicalOrder(logs);
  std::vector<const LogData*> ptrs;
  for (std::size_t i : order) ptrs.push_back(&logs[i]);
  pp.model = MakeResidualModel(ptrs, r.initial, pp.options, order);
  // The bounds are those of the fit: set at the user's start (MakeFreeSet), then recentred.
  pp.full = Recenter(MakeFreeSet(r.free, r.initial, pp.options.bounds), r.params);
  // Re-converged from the estimate with fresh start states, so that every rise is measured
  // between two solves of the same problem by the same solver. The refits then start from this
  // optimum's start states, not fresh ones: a cold start at a held value was measured to land
  // 0.09-0.16 s² higher (the start states have shallow minima of their own).
  pp.model->ResetStarts(r.params);
  if (std::string fail = pp.model->FirstFailure(r.params); !fail.empty()) {
    pp.failure = fail;
    return pp;
  }
  IdentificationProblem b = pp.model->Build(r.params, pp.full);
  pp.solve = Solve(b, pp.options, "profile: optimum");
  if (!std::isfinite(pp.solve.final_cost)) {
    pp.failure = "the optimum could not be re-converged (" + pp.solve.termination + ")";
    return pp;
  }
  pp.optimum = ApplyFree(r.params, b.set, b.theta);
  pp.full = Recenter(pp.full, pp.optimum);
  pp.s2 = std::pow(r.sigma_hat / pp.model->ResidualUnit(), 2);
  return pp;
}

}  // namespace

double ProfileRise(const std::vector<LogData>& logs, const FitResult& r, const std::string& key, double value,
                   int max_iterations) {
  Prepared pp = Prepare(logs, r, max_iterations);
  if (!pp.failure.empty()) return std::numeric_limits<double>::quiet_NaN();
  const ProfileOptions opt;
  Profiler pr{*pp.model,
              pp.options,
              pp.full,
              pp.optimum,
              pp.model->SavedStarts(),
              pp.solve.final_cost,
              pp.s2,
              kProfileDelta,
              opt,
              0,
              0,
              0.0,
              ""};
  for (const auto& f : pp.full) {
    if (f.key != key) continue;
    const Refit rf = pr.Run(f, value, pp.optimum);
    return rf.converged ? (rf.cost - pp.solve.final_cost) / pp.s2 : std::numeric_limits<double>::quiet_NaN();
  }
  throw InputError("profile: '" + key + "' is not a free parameter of this fit");
}

void ProfileLikelihood(const std::vector<LogData>& logs, FitResult& r, const ProfileOptions& opt) {
  if (opt.keys.empty()) return;
  const auto t0 = Clock::now();
  ProfileSummary& ps = r.profile;
  ps = ProfileSummary{};
  ps.max_refit_iterations = opt.max_refit_iterations;
  if (!r.ok) {
    ps.notes.push_back("profile likelihood not computed: the fit failed");
    return;
  }
  for (const auto& k : opt.keys) {
    if (std::find(r.free.begin(), r.free.end(), k) == r.free.end())
      throw InputError("--profile " + k + ": not a free parameter of this fit");
  }
  Prepared prep = Prepare(logs, r, opt.max_refit_iterations);
  if (!prep.failure.empty()) {
    ps.notes.push_back("profile likelihood not computed: " + prep.failure);
    return;
  }
  const StageSummary& st = prep.solve;
  std::vector<FreeParameter>& full = prep.full;
  const double s2 = prep.s2;
  ps.optimum_cost = st.final_cost;
  ps.s2 = s2;
  ps.notes.push_back("optimum re-converged from the estimate in " + std::to_string(st.iterations) +
                     " iterations: cost " + Num(st.final_cost, 10) + " (the fit's " + Num(r.cost, 10) + ")" +
                     (Converged(st) ? "" : "; NOT converged: " + st.termination));

  const int max_refits = static_cast<int>(opt.keys.size()) * 2 * opt.max_refits_per_side;
  Profiler pr{*prep.model,   prep.options, full,     prep.optimum, prep.model->SavedStarts(),
              st.final_cost, s2,           ps.delta, opt,          0,
              max_refits,    0.0,          ""};
  for (std::size_t n = 0; n < opt.keys.size(); ++n) {
    const auto tp = Clock::now();
    const std::string& key = opt.keys[n];
    std::size_t i = 0;
    while (full[i].key != key) ++i;
    // The first trial is the Jacobian end (1.96 σ in θ); without a standard error, a tenth of an
    // e-fold or of the parameter's scale.
    double h = 0.1;
    for (const auto& e : r.estimates) {
      if (e.key != key || !(e.std_error > 0.0) || !std::isfinite(e.std_error)) continue;
      const double se_theta = e.std_error / full[i].Slope(0.0);
      if (se_theta > 0.0 && std::isfinite(se_theta)) h = 1.96 * se_theta;
    }
    const std::string tag = std::to_string(n + 1) + "/" + std::to_string(opt.keys.size()) + " " + Label(key);
    ParameterProfile pp;
    pp.key = key;
    pp.lower = pr.Side(i, -1, h, tag);
    pp.upper = pr.Side(i, +1, h, tag);
    pp.seconds = Seconds(tp);
    if (opt.progress != nullptr) {
      auto end_text = [](const ProfileEnd& e) {
        return e.status == ProfileEndStatus::kFound ? FormatDouble(e.value) : ProfileEndStatusName(e.status);
      };
      *opt.progress << "profile: [" << tag << "] done: [" << end_text(pp.lower) << ", " << end_text(pp.upper)
                    << "], " << pp.lower.refits + pp.upper.refits << " refits, " << Num(pp.seconds, 3)
                    << " s (" << pr.refits << " of at most " << pr.max_refits << " refits done)\n"
                    << std::flush;
    }
    ps.parameters.push_back(std::move(pp));
  }
  if (pr.lowest_rise < -kProfileRiseTolerance) {
    ps.notes.push_back("a refit at " + pr.lowest_at + " reached a cost " + Num(-pr.lowest_rise, 4) +
                       " s^2 below the optimum: the fit had not found its minimum there; the ends are "
                       "measured from the optimum");
  }
  ps.refits = pr.refits;
  ps.ran = true;
  ps.seconds = Seconds(t0);
  JudgeFit(r);
}

}  // namespace pneutune
