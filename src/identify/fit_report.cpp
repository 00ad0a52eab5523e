// SPDX-License-Identifier: MIT
// The printed report and the plant file's "fit" section.

#include <ceres/version.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <optional>
#include <sstream>

#include "pneutune/identify/fit.h"
#include "pneutune/identify/profile_likelihood.h"
#include "pneutune/io/fit_uncertainty.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {
namespace {

std::string Num(double x, int digits = 6) {
  if (!std::isfinite(x)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

std::string Pad(const std::string& s, std::size_t w) {
  return s.size() >= w ? s + " " : s + std::string(w - s.size(), ' ');
}

nlohmann::json JsonNum(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

std::string KeyLabel(const std::string& k) { return k == "dF" ? "dF=Fs-Fc" : k; }

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

const char* LossName(RobustLoss l) {
  switch (l) {
    case RobustLoss::kHuber:
      return "huber";
    case RobustLoss::kCauchy:
      return "cauchy";
    default:
      return "none";
  }
}

void LogTable(std::ostringstream& os, const std::vector<LogFitStats>& logs) {
  os << "  " << Pad("log", 34) << Pad("samples", 9) << Pad("fit %", 10) << Pad("fit % (segments)", 18)
     << Pad("RMS [m]", 12) << Pad("RMS seg. [m]", 13) << Pad("noise [m]", 11) << Pad("RMS/floor", 11)
     << "max y defect [m]\n";
  for (const auto& l : logs) {
    os << "  " << Pad(l.path.empty() ? "(in memory)" : l.path, 34) << Pad(std::to_string(l.samples), 9)
       << Pad(Num(l.fit_percent, 6), 10) << Pad(Num(l.fit_percent_segments, 6), 18) << Pad(Num(l.rms, 3), 12)
       << Pad(Num(l.rms_segments, 3), 13) << Pad(Num(l.noise_floor, 3), 11) << Pad(Num(l.floor_ratio, 3), 11)
       << Num(l.max_defect_y, 3) << "\n";
    if (!l.start.empty()) os << "    start: " << l.start << "\n";
    if (!l.message.empty()) os << "    " << l.message << "\n";
  }
}

nlohmann::json LogJson(const LogFitStats& l) {
  nlohmann::json j;
  j["file"] = l.path;
  j["sha256"] = l.sha256;
  j["samples"] = l.samples;
  j["duration_s"] = l.duration;
  j["median_dt_s"] = JsonNum(l.median_dt);
  j["fit_percent"] = JsonNum(l.fit_percent);
  j["fit_percent_segments"] = JsonNum(l.fit_percent_segments);
  j["rms_m"] = JsonNum(l.rms);
  j["rms_segments_m"] = JsonNum(l.rms_segments);
  j["max_continuity_defect_y_m"] = JsonNum(l.max_defect_y);
  j["noise_floor_m"] = JsonNum(l.noise_floor);
  j["rms_over_floor"] = JsonNum(l.floor_ratio);
  j["starts_at_rest"] = l.starts_at_rest;
  j["start"] = l.start;
  if (!l.message.empty()) j["message"] = l.message;
  return j;
}

const ParameterProfile* ProfileOf(const FitResult& r, const std::string& key) {
  for (const auto& p : r.profile.parameters) {
    if (p.key == key) return &p;
  }
  return nullptr;
}

std::string ProfileEndText(const ProfileEnd& e) {
  if (e.status == ProfileEndStatus::kFound) return Num(e.value, 5);
  if (e.status == ProfileEndStatus::kOpenAtBound) return "open at " + Num(e.value, 5);
  return ProfileEndStatusName(e.status);
}

nlohmann::json ProfileJson(const ParameterProfile& p) {
  auto end = [](const ProfileEnd& e) {
    // A number only where the profile reached Δ; an open side carries its bound separately.
    nlohmann::json j = {
        {"value", e.status == ProfileEndStatus::kFound ? JsonNum(e.value) : nlohmann::json(nullptr)},
        {"status", ProfileEndStatusName(e.status)},
        {"rise_over_s2", JsonNum(e.rise)},
        {"last_tried", JsonNum(e.last_tried)},
        {"refits", e.refits}};
    if (e.status == ProfileEndStatus::kOpenAtBound) j["bound"] = JsonNum(e.value);
    if (!e.note.empty()) j["note"] = e.note;
    return j;
  };
  return {{"lower", end(p.lower)}, {"upper", end(p.upper)}, {"seconds", p.seconds}};
}

}  // namespace

std::string FormatFitReport(const FitResult& r) {
  std::ostringstream os;
  os << "fit: " << VerdictName(r.verdict) << ": " << r.message << "\n";
  for (const auto& p : r.problems) os << "  problem: " << p << "\n";
  for (const auto& a : r.advice) os << "  try: " << a << "\n";
  os << "  free set: ";
  for (std::size_t i = 0; i < r.free.size(); ++i) os << (i ? ", " : "") << KeyLabel(r.free[i]);
  const bool inverse = r.options.method == FitMethod::kInverseModel;
  const char* unit = inverse ? " N" : " m";
  os << "\n  method: "
     << (inverse ? "inverse model (force balance along the filtered measured motion, IDIM)"
                 : "output error (multiple shooting)")
     << "\n";
  for (const auto& im : r.inverse_model) {
    os << "    " << im.name << ": f_s " << Num(im.sample_rate_hz, 6) << " Hz, position filter f_c "
       << Num(im.cutoff_hz, 4) << " Hz, force-error filter f_r " << Num(im.residual_cutoff_hz, 4)
       << " Hz, residuals 1 sample in " << im.decimation << ", " << im.edge
       << " samples dropped at each end, " << im.residuals << " residuals\n";
  }
  os << "  cost " << Num(r.cost) << " (½Σr², r in units of "
     << Num(inverse ? r.options.force_scale : r.options.y_scale) << unit << "), residual sigma "
     << Num(r.sigma_hat, 4) << unit << ", " << r.iterations << " iterations, " << Num(r.seconds, 4) << " s ("
     << Num(r.iterations > 0 ? r.seconds / r.iterations : 0.0, 3) << " s/iteration)\n";
  os << "  termination: " << r.termination << "\n";
  if (!r.estimates.empty()) {
    const bool profiled = r.profile.ran;
    os << "\n  " << Pad("parameter", 11) << Pad("initial", 14) << Pad("estimate", 14) << Pad("std. error", 12)
       << Pad("95 % interval", 30) << (profiled ? Pad("95 % profile interval", 38) : "") << "note\n";
    for (const auto& e : r.estimates) {
      std::string note;
      if (!e.at_bound.empty()) {
        note.append("AT ").append(e.at_bound).append(" BOUND");
        if (!e.note.empty()) note.append("; ");
      }
      note.append(e.note);
      std::string ci = "n/a";
      if (std::isfinite(e.ci_lower)) {
        ci = "[";
        ci.append(Num(e.ci_lower, 5)).append(", ").append(Num(e.ci_upper, 5)).append("]");
      }
      std::string pci;
      if (profiled) {
        const ParameterProfile* p = ProfileOf(r, e.key);
        pci = p == nullptr ? "-" : "[" + ProfileEndText(p->lower) + ", " + ProfileEndText(p->upper) + "]";
      }
      os << "  " << Pad(KeyLabel(e.key), 11) << Pad(Num(e.initial, 7), 14) << Pad(Num(e.value, 7), 14)
         << Pad(Num(e.std_error, 3), 12) << Pad(ci, 30) << (profiled ? Pad(pci, 38) : "") << note << "\n";
    }
    os << "  covariance: " << r.covariance_note << "\n";
    if (profiled) {
      os << "  profile likelihood: each end where the cost, re-minimized over the other free parameters and "
            "the start states, has risen by "
         << Num(r.profile.delta, 5) << " s^2 (s = residual sigma; the Jacobian interval is where the "
         << "linearized cost does); " << r.profile.refits << " refits (at most "
         << r.profile.max_refit_iterations << " iterations each), " << Num(r.profile.seconds, 3) << " s\n";
      for (const auto& p : r.profile.parameters) {
        for (const ProfileEnd* e : {&p.lower, &p.upper}) {
          if (e->status != ProfileEndStatus::kFound) {
            os << "    " << KeyLabel(p.key) << (e == &p.lower ? " lower" : " upper") << ": "
               << ProfileEndStatusName(e->status) << ": " << e->note << "\n";
          }
        }
      }
    }
    for (const auto& n : r.profile.notes) os << "  profile: " << n << "\n";
    for (const auto& c : r.interval_caveats) os << "  CAVEAT (intervals): " << c << "\n";
  }
  if (!r.undetermined.empty()) {
    os << "  NOT DETERMINED by these logs:";
    for (const auto& e : r.estimates) {
      if (!e.determined) os << "\n    " << KeyLabel(e.key) << ": " << e.note;
    }
    os << "\n";
  }
  bool any_bound = false;
  for (const auto& e : r.estimates) any_bound = any_bound || !e.at_bound.empty();
  os << "  parameters at a bound: ";
  if (!any_bound) os << "none";
  for (const auto& e : r.estimates) {
    if (!e.at_bound.empty()) os << KeyLabel(e.key) << " (" << e.at_bound << ") ";
  }
  os << "\n";
  if (!r.correlation.empty()) {
    os << "\n  correlation:\n  " << Pad("", 10);
    for (const auto& k : r.free) os << Pad(k, 8);
    os << "\n";
    for (std::size_t i = 0; i < r.free.size(); ++i) {
      os << "  " << Pad(r.free[i], 10);
      for (std::size_t j = 0; j < r.free.size(); ++j) {
        const double c = r.correlation[i][j];
        char buf[16];
        if (std::isfinite(c)) {
          std::snprintf(buf, sizeof buf, "%+.3f", c);
        } else {
          std::snprintf(buf, sizeof buf, "  n/a");
        }
        os << Pad(buf, 8);
      }
      os << "\n";
    }
  }
  if (!r.stages.empty()) {
    os << "\n  stages:\n";
    for (const auto& s : r.stages) {
      os << "    " << Pad(s.name, 26) << Pad(std::to_string(s.iterations) + " it", 8) << "cost "
         << Pad(Num(s.initial_cost), 13) << "-> " << Pad(Num(s.final_cost), 13) << Num(s.seconds, 3) << " s  "
         << s.termination << "\n";
    }
  }
  if (r.start_screen.screened > 0) {
    os << "  design starts: " << r.start_screen.screened << " scored, start cost "
       << Num(r.start_screen.start_cost) << ", best "
       << (std::isfinite(r.start_screen.best_cost) ? Num(r.start_screen.best_cost) : "none better");
    if (r.start_screen.raced) {
      os << "; raced through stage 1 to " << Num(r.start_screen.raced_cost) << " -> "
         << (r.start_screen.taken ? "design start taken" : "start kept");
    }
    os << "\n";
  }
  if (r.pole_swap_tried) {
    os << "  pole-swap restart: primary cost " << Num(r.primary_cost) << ", swapped cost "
       << Num(r.pole_swap_cost) << " -> " << (r.pole_swap_taken ? "swapped solution taken" : "primary kept")
       << (r.pole_swap_ambiguous ? " (AMBIGUOUS: not significantly different)" : "") << "\n";
  }
  if (!r.logs.empty()) {
    os << "\n  logs (fit % = 100·(1 − ‖y − ŷ‖/‖y − mean y‖); ŷ = free-run replay from the fitted initial "
          "state):\n";
    LogTable(os, r.logs);
  }
  if (!r.validation.empty()) {
    os << "\n  validation (parameters fixed; only the initial state and segment states fitted):\n";
    LogTable(os, r.validation);
  }
  if (!r.warnings.empty()) {
    os << "\n  warnings:\n";
    for (const auto& w : r.warnings) os << "    " << w << "\n";
  }
  if (!r.notes.empty()) {
    os << "\n  notes:\n";
    for (const auto& n : r.notes) os << "    " << n << "\n";
  }
  return os.str();
}

nlohmann::json FitSectionJson(const FitResult& r, const std::string& tool) {
  nlohmann::json j;
  j["tool"] = tool;
  j["ceres_version"] = CERES_VERSION_STRING;
  j["date"] = UtcNow();
  j["ok"] = r.ok;
  j["verdict"] = VerdictName(r.verdict);
  j["problems"] = r.problems;
  j["advice"] = r.advice;
  j["interval_caveats"] = r.interval_caveats;
  j["message"] = r.message;
  j["free"] = r.free;
  nlohmann::json est = nlohmann::json::object(), params = nlohmann::json::object();
  FitUncertainty uncertainty;
  for (const auto& e : r.estimates) {
    est[e.key] = e.value;
    uncertainty.standard_errors.emplace_back(
        e.key, std::isfinite(e.std_error) ? std::optional<double>(e.std_error) : std::nullopt);
    nlohmann::json p;
    p["initial"] = e.initial;
    p["value"] = e.value;
    p["std_error"] = JsonNum(e.std_error);
    p["ci95"] =
        std::isfinite(e.ci_lower) ? nlohmann::json::array({e.ci_lower, e.ci_upper}) : nlohmann::json(nullptr);
    p["at_bound"] = e.at_bound.empty() ? nlohmann::json(nullptr) : nlohmann::json(e.at_bound);
    p["determined"] = e.determined;
    if (!e.note.empty()) p["note"] = e.note;
    if (const ParameterProfile* pp = ProfileOf(r, e.key)) p["profile_ci95"] = ProfileJson(*pp);
    params[e.key] = p;
  }
  j["estimates"] = est;
  uncertainty.correlation_keys = r.free;
  uncertainty.correlation = r.correlation;
  WriteFitUncertainty(uncertainty, j);  // "standard_errors", "correlation": what tune reads back
  j["parameters"] = params;
  if (r.profile.ran || !r.profile.notes.empty()) {
    j["profile_likelihood"] = {{"computed", r.profile.ran},
                               {"delta_over_s2", r.profile.delta},
                               {"optimum_cost", JsonNum(r.profile.optimum_cost)},
                               {"s2", JsonNum(r.profile.s2)},
                               {"refits", r.profile.refits},
                               {"max_refit_iterations", r.profile.max_refit_iterations},
                               {"seconds", r.profile.seconds},
                               {"notes", r.profile.notes}};
  }
  j["undetermined"] = r.undetermined;
  j["covariance"] = r.covariance_note;
  j["cost"] = JsonNum(r.cost);
  const bool inverse = r.options.method == FitMethod::kInverseModel;
  j["method"] = inverse ? "inverse-model" : "output-error";
  if (inverse) {
    nlohmann::json im = nlohmann::json::array();
    for (const auto& l : r.inverse_model) {
      im.push_back({{"log", l.name},
                    {"sample_rate_hz", l.sample_rate_hz},
                    {"cutoff_hz", l.cutoff_hz},
                    {"residual_cutoff_hz", l.residual_cutoff_hz},
                    {"decimation", l.decimation},
                    {"edge_samples", l.edge},
                    {"residuals", l.residuals}});
    }
    j["inverse_model"] = im;
  }
  j[inverse ? "residual_sigma_N" : "residual_sigma_m"] = JsonNum(r.sigma_hat);
  j["iterations"] = r.iterations;
  j["seconds"] = r.seconds;
  j["seconds_per_iteration"] = r.iterations > 0 ? r.seconds / r.iterations : 0.0;
  j["termination"] = r.termination;
  nlohmann::json logs = nlohmann::json::array();
  for (const auto& l : r.logs) logs.push_back(LogJson(l));
  j["logs"] = logs;
  nlohmann::json val = nlohmann::json::array();
  for (const auto& l : r.validation) val.push_back(LogJson(l));
  j["validation"] = val;
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : r.stages) {
    stages.push_back({{"name", s.name},
                      {"free", s.keys},
                      {"iterations", s.iterations},
                      {"initial_cost", JsonNum(s.initial_cost)},
                      {"final_cost", JsonNum(s.final_cost)},
                      {"seconds", s.seconds},
                      {"termination", s.termination}});
  }
  j["stages"] = stages;
  j["design_starts"] = {{"screened", r.start_screen.screened},
                        {"start_cost", JsonNum(r.start_screen.start_cost)},
                        {"best_cost", JsonNum(r.start_screen.best_cost)},
                        {"raced", r.start_screen.raced},
                        {"raced_cost", JsonNum(r.start_screen.raced_cost)},
                        {"taken", r.start_screen.taken}};
  j["pole_swap"] = {{"tried", r.pole_swap_tried},
                    {"taken", r.pole_swap_taken},
                    {"ambiguous", r.pole_swap_ambiguous},
                    {"primary_cost", JsonNum(r.primary_cost)},
                    {"swapped_cost", JsonNum(r.pole_swap_cost)}};
  const FitOptions& o = r.options;
  j["options"] = {{"method", inverse ? "idim" : "oe"},
                  {"idim_cutoff_hz", o.idim_cutoff_hz},
                  {"segment_length_s", o.segment_length},
                  {"decimation", o.decimation},
                  {"loss", LossName(o.loss)},
                  {"loss_scale_m", o.loss_scale},
                  {"y_scale_m", o.y_scale},
                  {"continuity_weight", o.continuity_weight},
                  {"initial_state", o.initial_state == InitialState::kAuto   ? "auto"
                                    : o.initial_state == InitialState::kRest ? "rest"
                                                                             : "free"},
                  {"max_floor_ratio", o.max_floor_ratio},
                  {"model_floor_m", o.model_floor},
                  {"strategy", o.strategy == FitStrategy::kStaged ? "staged" : "direct"},
                  {"pole_swap_restart", o.pole_swap_restart},
                  {"design_starts", o.design_starts},
                  {"max_step_s", o.sim.max_step},
                  {"derivatives", o.numeric_diff ? "numeric (central)" : "automatic (ceres::Jet)"},
                  {"threads", o.num_threads}};
  j["warnings"] = r.warnings;
  j["notes"] = r.notes;
  return j;
}

}  // namespace pneutune
