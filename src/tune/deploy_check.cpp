// SPDX-License-Identifier: MIT
#include "pneutune/tune/deploy_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "pneutune/control/ppc_smc.h"
#include "pneutune/io/error.h"
#include "pneutune/io/experiment_json.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/sim/closed_loop.h"

namespace pneutune::tune {

TunedExperiment TunedExperimentOf(const GainsFile& gains) {
  TunedExperiment t;
  t.source = "the experiment defaults";
  const nlohmann::json& x = gains.extra;
  if (!x.contains("tuning") || !x["tuning"].is_object()) return t;
  const nlohmann::json& tu = x["tuning"];
  if (!tu.contains("experiment")) return t;
  const std::string source = gains.path + ": tuning.experiment";
  if (!tu["experiment"].is_object()) throw InputError(source + ": expected an object");
  const std::string dir = std::filesystem::path(gains.path).parent_path().string();
  t.experiment = ExperimentFromJson(tu["experiment"], source, dir);
  t.source = source;
  return t;
}

namespace {

// Whether a positive finite option was given right; names the option for the app's flag mapping.
void CheckPositive(const std::optional<double>& v, const char* option, const char* what) {
  if (v && !(std::isfinite(*v) && *v > 0.0)) {
    throw InputError(std::string(option) + ": expected " + what + ", got " + FormatDouble(*v));
  }
}

ScoreCheck Score(std::string name, std::string unit, double logged, double predicted, double tolerance) {
  ScoreCheck s;
  s.name = std::move(name);
  s.unit = std::move(unit);
  s.logged = logged;
  s.predicted = predicted;
  s.tolerance = tolerance;
  s.ok = std::isfinite(logged) && std::isfinite(predicted) && std::abs(logged - predicted) <= tolerance;
  return s;
}

// The log's own scores, on the measured y (all a log has), with the tuned controller's envelope.
Metrics LoggedMetrics(const LogData& log, const GainsFile& gains, const PlantParams<double>& model,
                      const Experiment& px, double t0) {
  const bool ppc = gains.spec.kind() == ControllerKind::kPpcSmc;
  MetricsAccumulator acc(px.metrics, px.step_time, log.t.back() - t0, px.step, ppc);
  for (std::size_t k = 0; k < log.size(); ++k) {
    MetricsSample s;
    s.t = log.t[k] - t0;
    s.e = log.r[k] - log.y[k];
    s.u = log.u[k];
    s.saturated = !(log.u[k] > model.valve.u_min && log.u[k] < model.valve.u_max);
    if (ppc) {
      const PpcSmcGains& g = std::get<PpcSmcGains>(gains.spec.gains);
      const EnvelopeValue<double> env = Envelope(g.p0, g.p_inf, g.lambda, s.t - px.step_time);
      s.e_lo = -g.sigma_L * env.p;
      s.e_hi = g.sigma_R * env.p;
    }
    acc.Add(s);
  }
  return acc.Finish();
}

}  // namespace

DeployCheckResult CheckDeploy(const LogData& log, const GainsFile& gains, const PlantParams<double>& plant,
                              const PlantParams<double>& model, const DeployCheckOptions& o) {
  DeployCheckResult r;
  r.log_path = log.path;
  r.samples = log.size();
  r.controller = std::string(gains.spec.name());
  r.precision = o.precision;
  if (log.r.empty()) {
    throw InputError(
        log.path + ": no column 'r': check-deploy needs the logged reference (map it with --columns r=NAME)");
  }
  if (log.size() < 3) throw InputError(log.path + ": expected at least 3 samples");
  CheckPositive(o.dt, "dt", "a sample period > 0 [s]");
  CheckPositive(o.rise_time, "rise_time", "a ramp duration > 0 [s]");
  if (!(std::isfinite(o.u_quantization) && o.u_quantization >= 0.0)) {
    throw InputError("u_quantization: expected a DAC step >= 0 [V], got " + FormatDouble(o.u_quantization));
  }

  r.tuned = TunedExperimentOf(gains);
  const Experiment& tx = r.tuned.experiment;
  r.controller_dt = o.dt ? *o.dt : tx.dt;
  r.dt_source = o.dt                                          ? "--dt"
                : r.tuned.source == "the experiment defaults" ? "the experiment default"
                                                              : r.tuned.source + ".dt_s";
  r.reference = o.reference ? *o.reference : tx.shape;
  if (r.reference == ReferenceShape::kTrajectory) {
    throw InputError(
        "reference: a trajectory reference cannot be checked (its derivatives are not recoverable from the "
        "logged r); use step or smooth-step");
  }
  r.rise_time = o.rise_time ? *o.rise_time : tx.rise_time;

  // The step in the logged r: the first sample that leaves r_0 (a step reaches its value there; a
  // smooth step starts from the sample before it, where the quintic is still 0).
  r.t0 = log.t.front();
  r.r0 = log.r.front();
  std::size_t k1 = 0;
  for (std::size_t k = 1; k < log.size() && k1 == 0; ++k) {
    if (std::abs(log.r[k] - r.r0) > 1e-12) k1 = k;
  }
  if (k1 == 0) {
    throw InputError(log.path + ": the reference r never leaves its first value (" + FormatDouble(r.r0) +
                     " m): check-deploy checks a step response");
  }
  r.step = log.r.back() - r.r0;
  if (o.step_time) {
    if (!(std::isfinite(*o.step_time) && *o.step_time >= r.t0 && *o.step_time < log.t.back())) {
      throw InputError("step_time: expected a time inside the log [" + FormatDouble(r.t0) + ", " +
                       FormatDouble(log.t.back()) + ") s, got " + FormatDouble(*o.step_time));
    }
    r.step_time = *o.step_time;
  } else {
    r.step_time = r.reference == ReferenceShape::kSmoothStep ? log.t[k1 - 1] : log.t[k1];
  }

  // What the controller saw: its clock from its reset at the first sample, r, ṙ, r̈ and y.
  const std::size_t n = log.size();
  std::vector<double> tc(n), rd(n, 0.0), rdd(n, 0.0);
  Experiment rx;  // the reference generator of the simulator, for the smooth step's derivatives
  rx.shape = r.reference;
  rx.step_time = r.step_time - r.t0;
  rx.step = r.step;
  rx.rise_time = r.rise_time;
  const Reference ref(rx);
  for (std::size_t k = 0; k < n; ++k) {
    tc[k] = log.t[k] - r.t0;
    if (r.reference == ReferenceShape::kSmoothStep) {
      const ReferenceValue v = ref.At(tc[k]);
      rd[k] = v.rd;
      rdd[k] = v.rdd;
    }
  }
  r.reset_at_reference = o.reset_at_reference;
  const ReplayInputs in{tc, log.r, rd, rdd, log.y, o.reset_at_reference ? r.r0 : log.y.front()};
  const double t_env = r.step_time - r.t0;

  // (a) The controller, in double; a float firmware adds the measured float bound.
  const ControllerReplay replay =
      ReplayController(gains.spec, model, r.controller_dt, t_env, in, FirmwarePrecision::kDouble);
  r.tolerance.printed = InferPrintedResolution([&] {
    std::vector<double> v(n);
    for (std::size_t k = 0; k < n; ++k) v[k] = log.u[k] / log.format.units.u_scale;
    return v;
  }());
  r.tolerance.u_scale = log.format.units.u_scale;
  r.tolerance.unit = log.format.units.u;
  r.tolerance.quantization = o.u_quantization;
  if (o.precision == FirmwarePrecision::kFloat) {
    const ControllerReplay as_float =
        ReplayController(gains.spec, model, r.controller_dt, t_env, in, FirmwarePrecision::kFloat);
    r.tolerance.float_bound = FloatBound(replay, as_float);
  }
  r.u = CompareU(log.t, log.u, replay, r.tolerance);
  for (double u : log.u) r.max_abs_u = std::max(r.max_abs_u, std::abs(u));
  r.float_bound_coarse = r.tolerance.float_bound > kCoarseFloatBound * r.max_abs_u;
  r.replay_message = replay.message;

  // (b) The sample period.
  r.log_dt = log.median_dt;
  r.irregular = log.irregular;
  r.rate_mismatch = !(std::abs(r.log_dt / r.controller_dt - 1.0) <= o.rate_tolerance);
  if (r.rate_mismatch) {
    // The period a firmware would have been built for: the median without the few-ulp jitter of
    // differenced time stamps (t_k = k·dt printed exactly differ from dt by ~1e-12 relative).
    char digits[32];
    std::snprintf(digits, sizeof digits, "%.9g", r.log_dt);
    const double nominal = std::stod(digits);
    const ControllerReplay at_log =
        ReplayController(gains.spec, model, nominal, t_env, in, FirmwarePrecision::kDouble);
    const UComparison c = CompareU(log.t, log.u, at_log, r.tolerance);
    r.matches_at_log_rate = !c.differs;
    r.max_abs_du_at_log_rate = c.max_abs_du;
  }

  // (c) The behaviour: the tuned experiment with the log's step, at the controller's period,
  // scored on the measured y like the log.
  Experiment px = tx;
  px.dt = r.controller_dt;
  px.duration = log.t.back() - r.t0;
  px.step_time = t_env;
  px.step = r.step;
  px.shape = r.reference;
  px.rise_time = r.rise_time;
  px.metrics.signal = MetricsSignal::kMeasured;
  if (const ExperimentProblem p = CheckExperiment(px); !p.ok()) {
    throw InputError(log.path + ": the prediction's experiment: " + p.key + ": expected " + p.expected +
                     ", got " + FormatDouble(p.got));
  }
  const ClosedLoopResult pred = RunClosedLoop(plant, model, gains.spec, px);
  r.predicted = pred.metrics;
  r.prediction_diverged = pred.diverged;
  r.prediction_message = pred.message;
  r.logged = LoggedMetrics(log, gains, model, px, r.t0);
  const BehaviourTolerances& bt = o.behaviour;
  r.settling = Score("settling time", "s", r.logged.settling_time_s, r.predicted.settling_time_s,
                     std::max(bt.settling_rel * r.predicted.settling_time_s, bt.settling_abs_s));
  r.settling.ok = r.settling.ok && r.logged.settled == r.predicted.settled;
  r.steady = Score("steady-state error", "m", r.logged.steady_state_error_m, r.predicted.steady_state_error_m,
                   std::max(bt.steady_rel * r.predicted.steady_state_error_m,
                            bt.steady_band_fraction * r.predicted.settling_band_m));
  r.itae =
      Score("ITAE", "m*s^2", r.logged.itae_m_s2, r.predicted.itae_m_s2, bt.itae_rel * r.predicted.itae_m_s2);
  r.envelope_defined = r.predicted.envelope_defined;
  r.envelope_ok = !r.envelope_defined || !r.logged.envelope_violated || r.predicted.envelope_violated;
  r.behaves = r.settling.ok && r.steady.ok && r.itae.ok && r.envelope_ok && !r.prediction_diverged;

  if (r.u.differs || r.rate_mismatch) {
    r.verdict = DeployVerdict::kControllerDiffers;
  } else if (r.prediction_diverged) {
    r.verdict = DeployVerdict::kPredictionFailed;
  } else if (!r.behaves) {
    r.verdict = DeployVerdict::kBehavesDifferently;
  } else {
    r.verdict = DeployVerdict::kAgrees;
  }
  return r;
}

}  // namespace pneutune::tune
