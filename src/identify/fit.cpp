// SPDX-License-Identifier: MIT
// Fit(): the identification run, written once for every method (residual_model.h). The
// reasoning behind each part is with the part: multiple shooting in output_error_model.cpp, the
// segment start states in segment_starts.h, the inverse model in inverse_model.cpp, staging, the
// design-start race and the pole-swap restart in fit_solve.cpp, and the covariance and
// identifiability in parameter_uncertainty.h.

#include "pneutune/identify/fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <sstream>

#include "pneutune/identify/fit_logs.h"
#include "pneutune/identify/fit_solve.h"
#include "pneutune/identify/inverse_model.h"
#include "pneutune/identify/output_error_model.h"
#include "pneutune/identify/parameter_uncertainty.h"
#include "pneutune/identify/residual_model.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/params_json.h"
#include "pneutune/sim/simulator.h"

namespace pneutune {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

}  // namespace

void FitOptions::Validate() const {
  auto bad = [](const std::string& key, const std::string& expected, double got) {
    throw InputError("fit option " + key + ": expected " + expected + ", got " + FormatDouble(got));
  };
  if (!(segment_length >= 0.0) || !std::isfinite(segment_length))
    bad("segment_length", "a duration >= 0 s", segment_length);
  if (decimation < 1) bad("decimation", "an integer >= 1", decimation);
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale)) bad("loss_scale", "a length > 0 m", loss_scale);
  if (!(y_scale > 0.0) || !std::isfinite(y_scale)) bad("y_scale", "a length > 0 m", y_scale);
  if (!(continuity_weight > 0.0) || !std::isfinite(continuity_weight))
    bad("continuity_weight", "a number > 0", continuity_weight);
  if (max_iterations < 1) bad("max_iterations", "an integer >= 1", max_iterations);
  if (!(function_tolerance > 0.0)) bad("function_tolerance", "a number > 0", function_tolerance);
  if (!(gradient_tolerance > 0.0)) bad("gradient_tolerance", "a number > 0", gradient_tolerance);
  if (!(parameter_tolerance > 0.0)) bad("parameter_tolerance", "a number > 0", parameter_tolerance);
  if (num_threads < 1) bad("num_threads", "an integer >= 1", num_threads);
  if (design_starts < 0 || design_starts > 4096)
    bad("design_starts", "an integer in 0 … 4096", design_starts);
  if (!(velocity_window > 0.0) || !std::isfinite(velocity_window))
    bad("velocity_window", "a duration > 0 s", velocity_window);
  if (!(min_fit_percent <= 100.0)) bad("min_fit_percent", "a percentage <= 100", min_fit_percent);
  if (!(undetermined_rel_error > 0.0)) bad("undetermined_rel_error", "a number > 0", undetermined_rel_error);
  if (!(max_floor_ratio >= 1.0) || !std::isfinite(max_floor_ratio))
    bad("max_floor_ratio", "a factor >= 1", max_floor_ratio);
  if (!(model_floor >= 0.0) || !std::isfinite(model_floor))
    bad("model_floor", "a length >= 0 m", model_floor);
  if (!(idim_cutoff_hz >= 0.0) || !std::isfinite(idim_cutoff_hz))
    bad("idim_cutoff_hz (--idim-cutoff)", "a frequency >= 0 Hz (0 = automatic)", idim_cutoff_hz);
  if (!(force_scale > 0.0) || !std::isfinite(force_scale)) bad("force_scale", "a force > 0 N", force_scale);
  switch (method) {
    case FitMethod::kOutputError:
      OutputErrorModel::CheckOptions(*this);
      break;
    case FitMethod::kInverseModel:
      InverseModel::CheckOptions(*this);
      break;
  }
  if (!(sim.max_step > 0.0) || !std::isfinite(sim.max_step))
    bad("sim.max_step", "a step > 0 s", sim.max_step);
  const std::vector<std::string> keys = CanonicalFree();
  if (keys.empty()) throw InputError("fit option free: expected at least one parameter to fit, got none");
  if (static_cast<int>(keys.size()) + kStateSize > kMaxJetSize) {
    throw InputError("fit option free: at most " + std::to_string(kMaxJetSize - kStateSize) +
                     " parameters, got " + std::to_string(keys.size()));
  }
  for (const auto& [key, b] : bounds) {
    const std::string k = CanonicalFreeKey(key, "--bound");
    if (std::find(keys.begin(), keys.end(), k) == keys.end()) {
      throw InputError("--bound " + key + ": parameter is not in the free set (add it to --free)");
    }
    if (!std::isnan(b.first) && !std::isnan(b.second) && !(b.first < b.second)) {
      throw InputError("--bound " + key + ": expected lower < upper, got " + FormatDouble(b.first) + ":" +
                       FormatDouble(b.second));
    }
  }
}

std::vector<std::string> FitOptions::CanonicalFree() const {
  std::vector<std::string> out;
  for (const auto& k : free) {
    const std::string c = CanonicalFreeKey(k, "--free");
    if (std::find(out.begin(), out.end(), c) != out.end())
      throw InputError("--free: parameter '" + k + "' given twice");
    out.push_back(c);
  }
  return out;
}

double FitPercent(const std::vector<double>& y, const std::vector<double>& y_hat) {
  if (y.empty() || y.size() != y_hat.size()) return kNaN;
  const double n = static_cast<double>(y.size());
  const double mean = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double e = 0, d = 0, sum_abs = 0;
  for (std::size_t k = 0; k < y.size(); ++k) {
    if (!std::isfinite(y_hat[k])) return kNaN;
    e += (y[k] - y_hat[k]) * (y[k] - y_hat[k]);
    d += (y[k] - mean) * (y[k] - mean);
    sum_abs += std::abs(y[k]);
  }
  // The mean is a sum of n terms, which rounding puts off by up to (n − 1)·ε·Σ|y|: every y − mean
  // of a constant y is then up to n·ε·mean|y| and d up to n·(n·ε·mean|y|)², not 0. A d within that
  // is the rounding of a constant signal, and dividing by it gave fits of −2e15 %.
  const double rounding = n * std::pow(n * std::numeric_limits<double>::epsilon() * (sum_abs / n), 2);
  return d > rounding ? 100.0 * (1.0 - std::sqrt(e / d)) : kNaN;
}

FitResult Fit(const std::vector<LogData>& logs, const PlantParams<double>& init, const FitOptions& options) {
  const auto t0 = Clock::now();
  options.Validate();
  ValidatePlant(init, "initial plant");
  if (logs.empty()) throw InputError("fit: no logs given (--log)");
  for (std::size_t i = 0; i < logs.size(); ++i) CheckLog(logs[i], i, options);
  CheckDecimation(logs, options);
  for (std::size_t i = 0; i < logs.size(); ++i) {
    if (const double steps = TotalSubSteps(logs[i].t, options.sim.max_step); steps > kMaxReplaySubSteps) {
      throw InputError("--max-step " + FormatDouble(options.sim.max_step) + ": " + LogName(logs[i], i) +
                       " would take " + FormatDouble(steps) + " sub-steps per replay (at most " +
                       FormatDouble(kMaxReplaySubSteps) + ", and the fit replays it every iteration)");
    }
  }

  FitResult result;
  result.options = options;
  result.options.progress = nullptr;
  result.initial = init;
  result.free = options.CanonicalFree();
  const std::vector<FreeParameter> full = MakeFreeSet(result.free, init, options.bounds);

  for (std::size_t i = 0; i < logs.size(); ++i) {
    if (logs[i].irregular)
      result.warnings.push_back(LogName(logs[i], i) + ": irregular sampling (intervals differ by > 1 %)");
  }
  // The model takes the logs in an order fixed by their contents (CanonicalOrder); results are
  // reported in the caller's order.
  const std::vector<std::size_t> order = CanonicalOrder(logs);
  std::vector<const LogData*> ptrs;
  for (std::size_t i : order) ptrs.push_back(&logs[i]);
  const std::unique_ptr<ResidualModel> model = MakeResidualModel(ptrs, init, options, order);
  model->ResetStarts(init);
  if (std::string fail = model->FirstFailure(init); !fail.empty()) {
    result.ok = false;
    result.message = fail;
    result.params = init;
    result.seconds = Seconds(t0);
    return result;
  }

  const StagedEstimate staged = FitStages(*model, full, init, options, result);
  if (!staged.ok) {
    result.seconds = Seconds(t0);
    return result;
  }
  const PlantParams<double>& estimate = staged.params;

  // Final problem at the estimate (θ = 0), for covariance and identifiability.
  IdentificationProblem fin = model->Build(estimate, Recenter(full, estimate));
  result.params = estimate;
  const MarginalInformation info = EvaluateMarginalInformation(fin);
  const int nt = static_cast<int>(full.size());
  const int dof = std::max(1, info.n_data - nt - model->StartDof());
  const double s2 = info.ssr_data / dof;  // residual variance, in residual units²
  result.sigma_hat = std::sqrt(s2) * model->ResidualUnit();
  double cost_now = 0;
  fin.problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost_now, nullptr, nullptr, nullptr);
  result.cost = cost_now;
  NotePoleSwapTie(staged, s2, result);
  EstimateUncertainty(fin, info, s2, model->Observed(), init, estimate, options, result);

  {
    std::vector<LogFitStats> scored = model->Score(estimate, result.warnings);
    result.logs.resize(scored.size());
    for (std::size_t i = 0; i < scored.size(); ++i) result.logs[order[i]] = std::move(scored[i]);
  }
  model->Describe(result);
  for (const auto& s : result.stages) result.iterations += s.iterations;
  for (const auto& s : result.stages) {
    if (s.termination.rfind("NO_CONVERGENCE", 0) == 0 && s.name.rfind("pole swap", 0) != 0 &&
        s.name.find("(race: ") == std::string::npos) {
      result.warnings.push_back("stage " + s.name + " stopped at the iteration limit (" +
                                std::to_string(options.max_iterations) +
                                ", --max-iterations) before converging");
    }
  }
  result.ok = true;
  for (const auto& l : result.logs) {
    const std::string name = l.path.empty() ? "a log" : l.path;
    if (!l.free_run_ok || !(l.fit_percent >= options.min_fit_percent)) {
      result.ok = false;
      std::ostringstream os;
      os.precision(4);
      os << name << ": the model does not follow this log (free-run fit " << l.fit_percent << " % < "
         << options.min_fit_percent << " %" << (l.free_run_ok ? "" : "; " + l.message) << ")";
      result.message += (result.message.empty() ? "" : "; ") + os.str();
    }
  }
  if (result.ok) {
    std::ostringstream os;
    os.precision(4);
    double worst = 100.0;
    for (const auto& l : result.logs) worst = std::min(worst, l.fit_percent);
    os << "fitted " << nt << " parameters to " << logs.size() << " log(s); worst fit " << worst << " %";
    result.message = os.str();
  }
  JudgeFit(result);
  result.seconds = Seconds(t0);
  return result;
}

LogFitStats ScoreLog(const LogData& log, const PlantParams<double>& params, const FitOptions& options) {
  options.Validate();
  CheckLog(log, 0, options);
  OutputErrorModel model({&log}, params, options);
  model.ResetStarts(params);
  if (std::string fail = model.FirstFailure(params); !fail.empty()) {
    LogFitStats st;
    st.path = log.path;
    st.samples = log.size();
    st.median_dt = log.median_dt;
    st.free_run_ok = false;
    st.fit_percent = st.fit_percent_segments = kNaN;
    st.message = fail;
    return st;
  }
  IdentificationProblem b = model.Build(params, {});
  FitOptions quiet = options;
  quiet.progress = nullptr;
  Solve(b, quiet, "validate");
  std::vector<std::string> remarks;
  return model.Score(params, remarks).front();
}

}  // namespace pneutune
