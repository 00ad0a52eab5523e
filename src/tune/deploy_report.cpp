// SPDX-License-Identifier: MIT
#include "pneutune/tune/deploy_report.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>

#include "pneutune/io/experiment_json.h"

namespace pneutune::tune {

namespace {

std::string Printf(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Printf(const char* fmt, ...) {
  // Sized by a first pass: a line holds file paths of any length.
  va_list ap, again;
  va_start(ap, fmt);
  va_copy(again, ap);
  const int n = std::vsnprintf(nullptr, 0, fmt, ap);
  va_end(ap);
  std::string out(n > 0 ? static_cast<std::size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, fmt, again);
  va_end(again);
  return out;
}

}  // namespace

namespace {

std::string ScoreLine(const ScoreCheck& s, double scale, const char* unit) {
  return Printf("  %-19s logged %-11.5g predicted %-11.5g |diff| %-10.3g tolerance %-10.3g %s\n",
                s.name.c_str(), s.logged * scale, s.predicted * scale,
                std::abs(s.logged - s.predicted) * scale, s.tolerance * scale,
                s.ok ? unit : (std::string(unit) + "  DIFFERS").c_str());
}

std::string ToleranceText(const DeployCheckResult& r) {
  std::string t = Printf("half the last printed digit of the logged u (%d significant digits",
                         r.tolerance.printed.significant_digits);
  if (r.tolerance.printed.finest_place > 0.0) {
    t += Printf(", never finer than %.3g %s", r.tolerance.printed.finest_place, r.tolerance.unit.c_str());
  }
  t += ")";
  if (r.tolerance.quantization > 0.0) t += Printf(" + half the DAC step %.3g V", r.tolerance.quantization);
  if (r.precision == FirmwarePrecision::kFloat) {
    t += Printf(
        " + the float bound %.3g V (measured on this log: %g x the largest |u_float - u_double| of the "
        "controller replayed in both precisions, + one float rounding of max |u|)",
        r.tolerance.float_bound, kFloatSafetyFactor);
  }
  return t;
}

}  // namespace

std::string DeployCheckText(const DeployCheckResult& r) {
  std::string s;
  s += Printf("check-deploy: log %s: %zu samples every %.6g s, %s of %.6g mm at t = %.6g s\n",
              r.log_path.c_str(), r.samples, r.log_dt, ReferenceShapeName(r.reference).c_str(), r.step * 1e3,
              r.step_time);
  s +=
      Printf("check-deploy: controller %s (%s firmware), replayed at dt = %.6g s (%s), reset at rest at %s\n",
             r.controller.c_str(), std::string(FirmwarePrecisionName(r.precision)).c_str(), r.controller_dt,
             r.dt_source.c_str(), r.reset_at_reference ? "the logged r_0" : "the log's first y");
  if (r.rate_mismatch) {
    s += Printf(
        "check-deploy: WRONG SAMPLE RATE: the log is sampled every %.6g s (%.6g Hz) but the controller was "
        "built "
        "for %.6g s (%.6g Hz, %s)\n",
        r.log_dt, 1.0 / r.log_dt, r.controller_dt, 1.0 / r.controller_dt, r.dt_source.c_str());
    s += r.matches_at_log_rate
             ? Printf(
                   "  replayed at the log's %.6g s the controller MATCHES: the firmware is the tuned "
                   "controller "
                   "built for, or run at, the wrong period\n",
                   r.log_dt)
             : Printf("  replayed at the log's %.6g s it does not match either (max |du| %.3g V)\n", r.log_dt,
                      r.max_abs_du_at_log_rate);
  } else {
    s += Printf(
        "check-deploy: sample period %.6g s: as the controller was built for%s\n", r.log_dt,
        r.irregular ? " (but the intervals are irregular: they differ by more than 1 % of the median)" : "");
  }
  const std::string tol =
      Printf("%.3g V to %.3g V per sample: ", r.u.tolerance_min, r.u.tolerance_max) + ToleranceText(r);
  if (r.u.differs) {
    if (r.u.replay_stopped) {
      s += Printf("check-deploy: controller DIFFERS at sample %zu (t = %.6g s): %s\n", r.u.first_index,
                  r.u.first_t, r.replay_message.c_str());
    } else {
      s += Printf(
          "check-deploy: controller DIFFERS at sample %zu (t = %.6g s): |du| = %.3g V > tolerance %.3g V "
          "(logged u "
          "%.9g V, replayed %.9g V); max |du| = %.3g V at sample %zu\n",
          r.u.first_index, r.u.first_t, r.u.first_abs_du, r.u.first_tolerance, r.u.first_u_logged,
          r.u.first_u_replayed, r.u.max_abs_du, r.u.max_index);
    }
    if (r.u.first_index == 0 && !r.reset_at_reference) {
      s += "  (the very first sample: a firmware that resets its controller at the reference, as the "
           "simulator "
           "does, is checked with --reset-at r0)\n";
    }
  } else {
    s += Printf("check-deploy: controller MATCHES: max |du| = %.3g V over %zu samples (sample %zu)\n",
                r.u.max_abs_du, r.u.samples, r.u.max_index);
  }
  s += "  tolerance " + tol + "\n";
  if (r.float_bound_coarse) {
    s += Printf(
        "  warning: the float bound %.3g V exceeds %.0f %% of max |u| (%.3g V): replayed in single precision "
        "this controller drifts from the double one along the log (fed the logged y, the inner loop's model "
        "copy amplifies the two precisions' difference through w = g_d*(r* - y + y_n)), so a float firmware "
        "is checked only that coarsely; check it against the exported float controller instead\n",
        r.tolerance.float_bound, 100.0 * kCoarseFloatBound, r.max_abs_u);
  }
  if (r.prediction_diverged) {
    s += "check-deploy: the prediction on the plant DIVERGED: " + r.prediction_message + "\n";
  } else {
    s += Printf(
        "check-deploy: behaviour %s (log scored on its measured y; prediction: the plant at dt = %.6g s, "
        "same step, noise %.3g um RMS, seed %llu)\n",
        r.behaves ? "AS TUNED" : "DIFFERS", r.controller_dt, r.tuned.experiment.lvdt_noise_rms * 1e6,
        static_cast<unsigned long long>(r.tuned.experiment.seed));
    s += ScoreLine(r.settling, 1.0, "s");
    s += ScoreLine(r.steady, 1e6, "um");
    s += ScoreLine(r.itae, 1.0, "m*s^2");
    if (r.envelope_defined) {
      s += Printf("  %-19s logged %-11s predicted %s%s\n", "PPC envelope",
                  r.logged.envelope_violated ? "VIOLATED" : "held",
                  r.predicted.envelope_violated ? "VIOLATED" : "held", r.envelope_ok ? "" : "  DIFFERS");
    }
  }
  switch (r.verdict) {
    case DeployVerdict::kAgrees:
      s += "check-deploy: OK: the deployed controller is the tuned one and the stage behaves as tuned\n";
      break;
    case DeployVerdict::kControllerDiffers:
      s += r.rate_mismatch
               ? Printf("check-deploy: controller DIFFERS: wrong sample rate (log %.6g s, tuned %.6g s)\n",
                        r.log_dt, r.controller_dt)
               : Printf("check-deploy: controller DIFFERS at sample %zu (t = %.6g s)\n", r.u.first_index,
                        r.u.first_t);
      break;
    case DeployVerdict::kPredictionFailed:
      s += "check-deploy: controller MATCHES, but the prediction on the plant diverged: behaviour not "
           "checked\n";
      break;
    case DeployVerdict::kBehavesDifferently:
      s += "check-deploy: controller MATCHES, but the stage BEHAVES DIFFERENTLY from the prediction\n";
      break;
  }
  return s;
}

namespace {
nlohmann::json Num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

nlohmann::json ScoreJson(const ScoreCheck& s) {
  return {{"unit", s.unit},
          {"logged", Num(s.logged)},
          {"predicted", Num(s.predicted)},
          {"tolerance", Num(s.tolerance)},
          {"ok", s.ok}};
}

const char* VerdictName(DeployVerdict v) {
  switch (v) {
    case DeployVerdict::kAgrees:
      return "agrees";
    case DeployVerdict::kControllerDiffers:
      return "controller differs";
    case DeployVerdict::kPredictionFailed:
      return "prediction diverged";
    case DeployVerdict::kBehavesDifferently:
      return "behaves differently";
  }
  return "";
}
}  // namespace

nlohmann::json DeployCheckJson(const DeployCheckResult& r) {
  nlohmann::json j;
  j["verdict"] = VerdictName(r.verdict);
  j["log"] = {{"path", r.log_path},
              {"samples", r.samples},
              {"median_dt_s", Num(r.log_dt)},
              {"irregular", r.irregular},
              {"t0_s", Num(r.t0)},
              {"r0_m", Num(r.r0)},
              {"reference", ReferenceShapeName(r.reference)},
              {"step_m", Num(r.step)},
              {"step_time_s", Num(r.step_time)}};
  if (r.reference == ReferenceShape::kSmoothStep) j["log"]["rise_time_s"] = Num(r.rise_time);
  j["controller"] = {{"kind", r.controller},
                     {"firmware_precision", std::string(FirmwarePrecisionName(r.precision))},
                     {"dt_s", Num(r.controller_dt)},
                     {"dt_source", r.dt_source},
                     {"tuned_experiment", r.tuned.source},
                     {"reset_at", r.reset_at_reference ? "r0" : "y0"}};
  nlohmann::json u = {{"matches", !r.u.differs},
                      {"samples_compared", r.u.samples},
                      {"max_abs_du_V", Num(r.u.max_abs_du)},
                      {"max_abs_du_sample", r.u.max_index},
                      {"tolerance_V", {{"min", Num(r.u.tolerance_min)}, {"max", Num(r.u.tolerance_max)}}},
                      {"tolerance_terms",
                       {{"printed_significant_digits", r.tolerance.printed.significant_digits},
                        {"printed_finest_place", Num(r.tolerance.printed.finest_place)},
                        {"u_scale_to_V", Num(r.tolerance.u_scale)},
                        {"dac_step_V", Num(r.tolerance.quantization)},
                        {"float_bound_V", Num(r.tolerance.float_bound)},
                        {"float_bound_kind", r.precision == FirmwarePrecision::kFloat ? "measured" : "none"},
                        {"float_bound_coarse", r.float_bound_coarse}}}};
  if (r.u.differs) {
    u["first_difference"] = {
        {"sample", r.u.first_index},
        {"t_s", Num(r.u.first_t)},
        {"abs_du_V", r.u.replay_stopped ? nlohmann::json(nullptr) : Num(r.u.first_abs_du)},
        {"tolerance_V", Num(r.u.first_tolerance)},
        {"u_logged_V", Num(r.u.first_u_logged)},
        {"u_replayed_V", r.u.replay_stopped ? nlohmann::json(nullptr) : Num(r.u.first_u_replayed)},
        {"replay_stopped", r.u.replay_stopped}};
    if (r.u.replay_stopped) u["first_difference"]["replay_message"] = r.replay_message;
  }
  j["u"] = u;
  j["sample_period"] = {{"log_s", Num(r.log_dt)},
                        {"controller_s", Num(r.controller_dt)},
                        {"mismatch", r.rate_mismatch},
                        {"matches_at_log_rate", r.matches_at_log_rate}};
  nlohmann::json b = {{"as_tuned", r.behaves},
                      {"prediction_diverged", r.prediction_diverged},
                      {"settling_time_s", ScoreJson(r.settling)},
                      {"steady_state_error_m", ScoreJson(r.steady)},
                      {"itae_m_s2", ScoreJson(r.itae)}};
  if (r.prediction_diverged) b["prediction_message"] = r.prediction_message;
  if (r.envelope_defined) {
    b["envelope"] = {{"logged_held", !r.logged.envelope_violated},
                     {"predicted_held", !r.predicted.envelope_violated},
                     {"ok", r.envelope_ok}};
  }
  j["behaviour"] = b;
  return j;
}

}  // namespace pneutune::tune
