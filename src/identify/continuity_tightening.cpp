// SPDX-License-Identifier: MIT
#include "pneutune/identify/continuity_tightening.h"

#include <cstdio>
#include <string>

namespace pneutune {
namespace {

std::string Num(double x, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

}  // namespace

FitResult TightenContinuity(const std::vector<LogData>& logs, const FitResult& first, double factor) {
  if (!(factor > 1.0) || !first.ok) return first;
  if (first.options.method != FitMethod::kOutputError) {
    FitResult r = first;
    r.notes.push_back("continuity tightening skipped: the inverse model has no shooting segments");
    return r;
  }
  FitOptions stiff = first.options;
  stiff.free = first.free;
  stiff.continuity_weight = first.options.continuity_weight * factor;
  stiff.strategy = FitStrategy::kDirect;
  stiff.design_starts = 0;
  stiff.pole_swap_restart = false;
  FitResult r = Fit(logs, first.params, stiff);
  if (!r.ok) {
    FitResult kept = first;
    kept.warnings.push_back("continuity tightening (weight " + Num(stiff.continuity_weight) +
                            ") failed, the fit at weight " + Num(first.options.continuity_weight) +
                            " is kept: " + r.message);
    return kept;
  }
  // The refit's record follows the first fit's: the stages, the user's start, what the design
  // starts and the pole swap decided.
  std::vector<StageSummary> stages = first.stages;
  for (auto& s : r.stages) {
    s.name = "tightened continuity ×" + Num(factor, 3) + ": " + s.name;
    stages.push_back(s);
  }
  r.stages = std::move(stages);
  r.iterations += first.iterations;
  r.seconds += first.seconds;
  r.initial = first.initial;
  r.start_screen = first.start_screen;
  r.pole_swap_tried = first.pole_swap_tried;
  r.pole_swap_taken = first.pole_swap_taken;
  r.pole_swap_ambiguous = first.pole_swap_ambiguous;
  r.pole_swap_cost = first.pole_swap_cost;
  r.primary_cost = first.primary_cost;
  r.options.design_starts = first.options.design_starts;
  r.options.pole_swap_restart = first.options.pole_swap_restart;
  r.options.strategy = first.options.strategy;
  for (const auto& w : first.warnings) r.warnings.push_back("first fit: " + w);
  // The user's start for each parameter, and what the tightening did to its standard error.
  std::string change;
  for (auto& e : r.estimates) {
    for (const auto& f : first.estimates) {
      if (f.key != e.key) continue;
      e.initial = f.initial;
      if (f.std_error > 0.0 && e.std_error > 0.0) {
        change += (change.empty() ? "" : ", ") + (e.key == "dF" ? std::string("Fs-Fc") : e.key) + " ×" +
                  Num(e.std_error / f.std_error, 2);
      }
    }
  }
  r.notes.push_back("continuity tightened after convergence: weight " + Num(first.options.continuity_weight) +
                    " → " + Num(stiff.continuity_weight) + " (cost " + Num(first.cost, 7) + " → " +
                    Num(r.cost, 7) + "); standard errors " + change);
  return r;
}

}  // namespace pneutune
