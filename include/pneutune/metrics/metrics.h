// SPDX-License-Identifier: MIT
#pragma once
// Closed-loop scores (paper §5, Table 3) on [t_step, t_end]: settling time (band stated),
// steady-state error, MAE, ITAE (continuous, m·s², and the paper's per-sample sum in mm·s);
// over the whole run: max |u|, time in saturation, chattering (total variation of u), and the
// PPC envelope. Computed online, sample by sample, so a run needs no stored trace.

#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "pneutune/metrics/metrics_options.h"

namespace pneutune {

struct Metrics {
  double settling_time_s =
      0.0;               ///< from t_step until |e| stays within the band; if it never does, t_end − t_step
  bool settled = false;  ///< |e| was inside the band at the last sample
  double settling_band = 0.0;         ///< band as a fraction of |Δr| (0 when absolute)
  double settling_band_m = 0.0;       ///< band actually used [m]
  double steady_state_error_m = 0.0;  ///< mean |e| over the last steady_window_s [m]
  double steady_window_s = 0.0;
  double steady_peak_to_peak_m = 0.0;  ///< max e − min e over the same window (limit cycles) [m]
  double mae_m = 0.0;                  ///< mean |e| over samples in [t_step, t_end] [m]
  double itae_m_s2 = 0.0;              ///< ∫(t − t_step)·|e| dt, trapezoid [m·s²]
  double itae_sample_sum_mm_s =
      0.0;                   ///< Σ_k (t_k − t_step)·|e_k| with e in mm: the paper's Table 3 unit [mm·s]
  double max_abs_e_m = 0.0;  ///< max |e| on [t_step, t_end] [m]
  double overshoot_m = 0.0;  ///< max(0, max sign(Δr)·(y − r)) on [t_step, t_end] [m]
  double max_abs_u_V = 0.0;  ///< max |u| commanded (after the clip), whole run [V]
  double time_in_saturation_s = 0.0;  ///< time the demand was clipped, whole run [s]
  double chattering_V = 0.0;          ///< Σ|u_k − u_{k−1}|, whole run [V]
  bool envelope_defined = false;      ///< the controller has a PPC envelope
  bool envelope_violated = false;     ///< e left (−σ_L·p, σ_R·p) at some sample (whole run)
  double envelope_min_margin_m = 0.0;  ///< min over samples of min(σ_R·p − e, e + σ_L·p) [m]; < 0 = violated
  std::size_t envelope_clamped_samples = 0;  ///< samples where the controller clamped h
  bool diverged = false;                     ///< the run blew up; the rest was scored as |e| = kDivergedError
  std::size_t samples = 0;                   ///< samples scored
  /// The run was stopped early (sim/closed_loop.h EarlyStop): every field above covers only the
  /// samples simulated, so ITAE, saturation, chattering, overshoot and the envelope's violation are
  /// lower bounds of the full run's (they only grow), the settling fields are not.
  bool stopped_early = false;
  std::size_t samples_simulated = 0;  ///< closed-loop samples run (0 when not told)
  std::size_t samples_planned = 0;    ///< samples the full run has (0 when not told)
};

/// The band a settling time was measured in, to print beside it: "±2 % band = ±20 um" (a fraction
/// of the step) or "±20 um band" (absolute). `micro` spells the µ ("um" on consoles, "µm" in
/// Markdown). Settling times of different bands are not comparable: each names its band.
std::string SettlingBandText(const Metrics& m, std::string_view micro = "um");

/// |e| [m] assigned to every sample after a divergence, so diverged runs keep finite, large scores.
inline constexpr double kDivergedError = 1.0;

/// One sample for the accumulator.
struct MetricsSample {
  double t = 0.0;  ///< [s]
  double e = 0.0;  ///< r − y [m] (true or measured y, per MetricsOptions::signal)
  double u = 0.0;  ///< command after the clip [V]
  bool saturated = false;
  double e_lo = 0.0, e_hi = 0.0;  ///< envelope on e [m] (used when the accumulator has one)
  bool clamped = false;
};

class MetricsAccumulator {
 public:
  /// t_step, t_end [s]; delta_r = r_final − r_initial [m] (sets the band and the overshoot sign).
  MetricsAccumulator(const MetricsOptions& opt, double t_step, double t_end, double delta_r,
                     bool has_envelope);
  void Add(const MetricsSample& s);
  Metrics Finish() const;
  /// Marks the run diverged (the caller adds the remaining penalty samples).
  void SetDiverged() { diverged_ = true; }
  /// The ITAE so far [m·s²]: a lower bound of the final one, what an early stop compares.
  double itae_so_far() const { return itae_; }
  /// The envelope was left at some sample so far (it stays left).
  bool envelope_violated_so_far() const { return envelope_violated_; }

 private:
  MetricsOptions opt_;
  double t_step_, t_end_, t_steady_, band_, sign_;
  bool has_envelope_, diverged_ = false;
  // Tolerance on sample times: t_k = k·dt carries rounding of ~1e-16·t.
  static constexpr double kTimeTol = 1e-9;
  std::size_t n_ = 0, n_steady_ = 0, n_clamped_ = 0;
  double sum_abs_ = 0.0, itae_ = 0.0, itae_sum_ = 0.0, sum_steady_ = 0.0;
  double steady_min_ = 0.0, steady_max_ = 0.0, max_abs_e_ = 0.0, overshoot_ = 0.0;
  double prev_t_ = 0.0, prev_f_ = 0.0;  // previous scored sample: time, (t − t_step)·|e|
  double max_u_ = 0.0, tv_u_ = 0.0, u_prev_ = 0.0, u_prev_t_ = 0.0, sat_time_ = 0.0;
  bool have_prev_ = false, have_u_ = false, prev_saturated_ = false;
  bool pending_ = false;  // the last scored sample was outside the band
  double t_in_ = 0.0;     // time from which |e| has stayed inside the band
  bool envelope_violated_ = false, have_env_ = false;
  double env_margin_ = 0.0;
};

/// Metrics of a recorded error signal e(t) (commands u optional, may be empty), for tests and
/// offline traces.
Metrics ComputeMetrics(const MetricsOptions& opt, std::span<const double> t, std::span<const double> e,
                       std::span<const double> u, double t_step, double delta_r);

}  // namespace pneutune
