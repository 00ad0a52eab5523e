// SPDX-License-Identifier: MIT
#include "pneutune/sim/experiment.h"

#include <algorithm>
#include <cmath>

namespace pneutune {

std::size_t Experiment::Samples() const {
  if (!(dt > 0.0) || !(duration >= 0.0)) return 0;
  return static_cast<std::size_t>(std::llround(duration / dt)) + 1;
}

ExperimentProblem CheckExperiment(const Experiment& x) {
  auto bad = [](const char* key, const char* expected, double got) {
    return ExperimentProblem{key, expected, got};
  };
  if (!(std::isfinite(x.dt) && x.dt > 0.0)) return bad("dt_s", "a number > 0", x.dt);
  if (!(std::isfinite(x.duration) && x.duration >= x.dt))
    return bad("duration_s", "a number >= dt_s", x.duration);
  if (!(x.duration / x.dt <= 1e9)) {
    // (reports the sample count: the duration alone does not show what is wrong)
    return bad("duration_s", "duration_s/dt_s (the number of samples) at most 1e9", x.duration / x.dt);
  }
  if (!(std::isfinite(x.step_time) && x.step_time >= 0.0 && x.step_time < x.duration)) {
    return bad("step_time_s", "a number in [0, duration_s)", x.step_time);
  }
  if (!std::isfinite(x.step)) return bad("step_m", "a finite number", x.step);
  if (x.shape == ReferenceShape::kSmoothStep && !(std::isfinite(x.rise_time) && x.rise_time > 0.0)) {
    return bad("rise_time_s", "a number > 0", x.rise_time);
  }
  if (x.shape == ReferenceShape::kTrajectory) {
    if (x.trajectory_t.size() < 2 || x.trajectory_t.size() != x.trajectory_r.size()) {
      return bad("trajectory", "at least 2 (t, r) samples", static_cast<double>(x.trajectory_t.size()));
    }
    for (std::size_t i = 0; i < x.trajectory_t.size(); ++i) {
      if (!std::isfinite(x.trajectory_t[i])) return bad("trajectory.t", "finite times", x.trajectory_t[i]);
      if (!std::isfinite(x.trajectory_r[i]))
        return bad("trajectory.r", "finite positions", x.trajectory_r[i]);
      if (i > 0 && !(x.trajectory_t[i] > x.trajectory_t[i - 1])) {
        return bad("trajectory.t", "strictly increasing times", x.trajectory_t[i]);
      }
    }
  }
  if (!(std::isfinite(x.lvdt_noise_rms) && x.lvdt_noise_rms >= 0.0)) {
    return bad("lvdt_noise_rms_m", "a number >= 0", x.lvdt_noise_rms);
  }
  if (!(std::isfinite(x.lvdt_quantization) && x.lvdt_quantization >= 0.0)) {
    return bad("lvdt_quantization_m", "a number >= 0", x.lvdt_quantization);
  }
  if (!(std::isfinite(x.valve_noise_rms) && x.valve_noise_rms >= 0.0)) {
    return bad("valve_noise_rms_V", "a number >= 0", x.valve_noise_rms);
  }
  const MetricsOptions& m = x.metrics;
  if (!(std::isfinite(m.settling_band) && m.settling_band > 0.0 && m.settling_band < 1.0)) {
    return bad("settling_band", "a fraction in (0, 1)", m.settling_band);
  }
  if (!(std::isfinite(m.settling_band_m) && m.settling_band_m >= 0.0)) {
    return bad("settling_band_m", "a number >= 0", m.settling_band_m);
  }
  if (!(std::isfinite(m.steady_window) && m.steady_window > 0.0)) {
    return bad("steady_window_s", "a number > 0", m.steady_window);
  }
  return {};
}

Reference::Reference(const Experiment& exp) : exp_(exp) {
  switch (exp.shape) {
    case ReferenceShape::kStep:
    case ReferenceShape::kSmoothStep:
      initial_ = 0.0;
      final_ = exp.step;
      break;
    case ReferenceShape::kTrajectory:
      initial_ = At(0.0).r;
      final_ = At(exp.duration).r;
      break;
  }
}

ReferenceValue Reference::At(double t, std::size_t& cursor) const {
  // Sample times t_k = k·dt are within ~1e-16·t of the ideal; the step is taken at the sample
  // whose ideal time is step_time.
  constexpr double kTol = 1e-9;
  switch (exp_.shape) {
    case ReferenceShape::kStep:
      return {t >= exp_.step_time - kTol ? exp_.step : 0.0, 0.0, 0.0};
    case ReferenceShape::kSmoothStep: {
      const double x = (t - exp_.step_time) / exp_.rise_time;
      if (x <= 0.0) return {0.0, 0.0, 0.0};
      if (x >= 1.0) return {exp_.step, 0.0, 0.0};
      // Minimum-jerk ramp: 10x³ − 15x⁴ + 6x⁵ and its derivatives.
      const double a = exp_.step, tr = exp_.rise_time;
      const double r = a * x * x * x * (10.0 + x * (-15.0 + 6.0 * x));
      const double rd = a / tr * x * x * (30.0 + x * (-60.0 + 30.0 * x));
      const double rdd = a / (tr * tr) * x * (60.0 + x * (-180.0 + 120.0 * x));
      return {r, rd, rdd};
    }
    case ReferenceShape::kTrajectory: {
      const auto& ts = exp_.trajectory_t;
      const auto& rs = exp_.trajectory_r;
      if (t <= ts.front()) return {rs.front(), 0.0, 0.0};
      if (t >= ts.back()) return {rs.back(), 0.0, 0.0};
      if (cursor >= ts.size() - 1 || ts[cursor] > t) cursor = 0;
      while (cursor + 1 < ts.size() - 1 && ts[cursor + 1] <= t) ++cursor;
      const double slope = (rs[cursor + 1] - rs[cursor]) / (ts[cursor + 1] - ts[cursor]);
      return {rs[cursor] + slope * (t - ts[cursor]), slope, 0.0};
    }
  }
  return {};
}

}  // namespace pneutune
