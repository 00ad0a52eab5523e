// SPDX-License-Identifier: MIT
#include "pneutune/metrics/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pneutune {

namespace {
// Used when |Δr| = 0 and no absolute band is given: 2 % of the default 1 mm step [m].
constexpr double kFallbackBand = 2e-5;
}  // namespace

MetricsAccumulator::MetricsAccumulator(const MetricsOptions& opt, double t_step, double t_end, double delta_r,
                                       bool has_envelope)
    : opt_(opt),
      t_step_(t_step),
      t_end_(t_end),
      t_steady_(std::max(t_step, t_end - opt.steady_window)),
      band_(0.0),
      sign_(delta_r >= 0.0 ? 1.0 : -1.0),
      has_envelope_(has_envelope) {
  if (opt.settling_band_m > 0.0) {
    band_ = opt.settling_band_m;
  } else {
    band_ = opt.settling_band * std::abs(delta_r);
    if (!(band_ > 0.0)) band_ = kFallbackBand;
  }
  t_in_ = t_step;
}

void MetricsAccumulator::Add(const MetricsSample& s) {
  // Commands and envelope: whole run.
  const double u = std::isfinite(s.u) ? s.u : 0.0;
  if (have_u_) {
    tv_u_ += std::abs(u - u_prev_);
    if (prev_saturated_) sat_time_ += s.t - u_prev_t_;
  }
  have_u_ = true;
  u_prev_ = u;
  u_prev_t_ = s.t;
  prev_saturated_ = s.saturated;
  max_u_ = std::max(max_u_, std::abs(u));
  const double e = std::isfinite(s.e) ? s.e : kDivergedError;
  if (has_envelope_) {
    const double margin = std::min(s.e_hi - e, e - s.e_lo);
    env_margin_ = have_env_ ? std::min(env_margin_, margin) : margin;
    have_env_ = true;
    if (!(margin > 0.0)) envelope_violated_ = true;
    if (s.clamped) ++n_clamped_;
  }
  if (s.t < t_step_ - kTimeTol) return;

  // Errors: [t_step, t_end].
  const double ae = std::abs(e);
  ++n_;
  sum_abs_ += ae;
  max_abs_e_ = std::max(max_abs_e_, ae);
  overshoot_ = std::max(overshoot_, -sign_ * e);
  const double tau = std::max(0.0, s.t - t_step_);
  const double f = tau * ae;
  if (have_prev_) itae_ += 0.5 * (f + prev_f_) * (s.t - prev_t_);
  itae_sum_ += f * 1e3;
  have_prev_ = true;
  prev_t_ = s.t;
  prev_f_ = f;
  if (ae > band_) {
    pending_ = true;
  } else if (pending_) {
    pending_ = false;
    t_in_ = s.t;
  }
  if (s.t >= t_steady_ - kTimeTol) {
    if (n_steady_ == 0) {
      steady_min_ = steady_max_ = e;
    } else {
      steady_min_ = std::min(steady_min_, e);
      steady_max_ = std::max(steady_max_, e);
    }
    ++n_steady_;
    sum_steady_ += ae;
  }
}

Metrics MetricsAccumulator::Finish() const {
  Metrics m;
  m.settled = n_ > 0 && !pending_ && !diverged_;
  m.settling_time_s = m.settled ? t_in_ - t_step_ : std::max(0.0, t_end_ - t_step_);
  m.settling_band = opt_.settling_band_m > 0.0 ? 0.0 : opt_.settling_band;
  m.settling_band_m = band_;
  m.steady_window_s = t_end_ - t_steady_;
  m.steady_state_error_m = n_steady_ > 0 ? sum_steady_ / static_cast<double>(n_steady_) : 0.0;
  m.steady_peak_to_peak_m = steady_max_ - steady_min_;
  m.mae_m = n_ > 0 ? sum_abs_ / static_cast<double>(n_) : 0.0;
  m.itae_m_s2 = itae_;
  m.itae_sample_sum_mm_s = itae_sum_;
  m.max_abs_e_m = max_abs_e_;
  m.overshoot_m = overshoot_;
  m.max_abs_u_V = max_u_;
  m.time_in_saturation_s = sat_time_;
  m.chattering_V = tv_u_;
  m.envelope_defined = has_envelope_;
  m.envelope_violated = has_envelope_ && (envelope_violated_ || diverged_);
  m.envelope_min_margin_m = has_envelope_ ? env_margin_ : 0.0;
  m.envelope_clamped_samples = n_clamped_;
  m.diverged = diverged_;
  m.samples = n_;
  return m;
}

std::string SettlingBandText(const Metrics& m, std::string_view micro) {
  // %.3g: 2 % and 20 um, as an engineer states them; 4 digits for an odd band (12.35 um).
  char buf[96];
  if (m.settling_band > 0.0) {
    std::snprintf(buf, sizeof buf, "±%.3g %% band = ±%.4g %.*s", m.settling_band * 100.0,
                  m.settling_band_m * 1e6, static_cast<int>(micro.size()), micro.data());
  } else {
    std::snprintf(buf, sizeof buf, "±%.4g %.*s band", m.settling_band_m * 1e6, static_cast<int>(micro.size()),
                  micro.data());
  }
  return buf;
}

Metrics ComputeMetrics(const MetricsOptions& opt, std::span<const double> t, std::span<const double> e,
                       std::span<const double> u, double t_step, double delta_r) {
  const double t_end = t.empty() ? t_step : t.back();
  MetricsAccumulator acc(opt, t_step, t_end, delta_r, false);
  for (std::size_t k = 0; k < t.size(); ++k) {
    MetricsSample s;
    s.t = t[k];
    s.e = e[k];
    s.u = k < u.size() ? u[k] : 0.0;
    acc.Add(s);
  }
  return acc.Finish();
}

}  // namespace pneutune
