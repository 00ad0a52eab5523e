// SPDX-License-Identifier: MIT
#pragma once
// The generalization benchmark's cases: random plants around Table 2, each with three 3 s,
// 10 kHz step logs made by the independent stage (independent_stage.h) under a PD controller on
// the noisy measured position, and the verdict on a fit of them. Used by
// tests/bench/generalization_bench.cpp (all plants) and generalization_test.cpp (a subset).
//
// A case is a pure function of (tier, index): the same plant and logs on every machine and
// for any subset of plants run.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "independent_stage.h"
#include "pneutune/identify/fit.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/model/plant_params.h"

namespace pneutune::testing {

/// PD on the measured position with a first-order filtered derivative on the measurement:
/// u = clip(kp·(r − y_m) − kd·ẏ_f, u_min, u_max), tf·ẏ_f' + ẏ_f = ẏ_m (backward Euler).
struct PdGains {
  double kp = 50.0;  ///< [V/m]
  double kd = 4.0;   ///< [V·s/m]
  double tf = 3e-3;  ///< derivative filter time constant [s]
};

/// One closed-loop step log.
struct PdStepSpec {
  double step = 1e-3;   ///< reference step [m]
  double t_step = 1.0;  ///< time of the step [s]
  PdGains gains;
  double duration = 3.0;  ///< [s]
  double dt = 1e-4;       ///< sample period [s]
  double noise = 1e-6;    ///< Gaussian sensor noise, standard deviation [m]
  bool quantize = false;  ///< 16-bit sensor over ±25 mm after the noise
  std::uint64_t seed = 1;
  std::string name;
};

struct PdStepRun {
  LogData log;                      ///< t, u (commanded, held on [t_k, t_k+1)), y (measured)
  std::vector<IndependentState> x;  ///< true state at every t_k
};

/// Runs the PD loop on the independent stage. The run starts at the loop's rest point: with
/// r = 0 and no motion the PD commands u = −kp·y, and y0 is chosen so that this command balances
/// the valve offset, 4·S_d·K_air·(u + u_bias) = k·y0; so p0 = K_air·(u + u_bias), z0 = 0 (no
/// net force on the bristles), v0 = 0 and h0 = 0 (film squeezed out at rest).
inline PdStepRun PdStepLog(const PlantParams<double>& truth, const PdStepSpec& s,
                           IndependentStageOptions stage_options = {}) {
  const IndependentStage stage(truth, stage_options);
  const double gain = 4.0 * truth.stage.S_d * truth.valve.K_air;  // [N/V]
  IndependentState x;
  x.y = gain * truth.valve.u_bias / (gain * s.gains.kp + truth.stage.k);
  x.p = truth.valve.K_air * stage.EffectiveInput(-s.gains.kp * x.y);
  SeededRandom rng(s.seed);
  PdStepRun run;
  run.log.path = s.name;
  const auto n = static_cast<std::size_t>(std::lround(s.duration / s.dt)) + 1;
  double d_filt = 0.0, y_prev = 0.0;
  const double a = s.dt / (s.gains.tf + s.dt);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * s.dt;
    double y_m = x.y + s.noise * rng.Normal();
    if (s.quantize) y_m = Quantize16(y_m);
    if (k > 0) d_filt += a * ((y_m - y_prev) / s.dt - d_filt);
    y_prev = y_m;
    const double r = t >= s.t_step ? s.step : 0.0;
    const double u =
        std::clamp(s.gains.kp * (r - y_m) - s.gains.kd * d_filt, truth.valve.u_min, truth.valve.u_max);
    run.log.t.push_back(t);
    run.log.u.push_back(u);
    run.log.y.push_back(y_m);
    run.x.push_back(x);
    if (k + 1 < n) stage.Advance(x, u, s.dt);
  }
  run.log.median_dt = s.dt;
  return run;
}

/// Benchmark tiers: 1 = the default free set differs from Table 2; 2 = the film time constants
/// τ_hp, τ_hn differ as well.
struct GeneralizationCase {
  int tier = 1;
  int index = 0;
  PlantParams<double> truth;
  bool quantized = false;
  std::vector<PdStepSpec> specs;
  std::vector<LogData> logs;
  std::string Name() const {
    // Appended, not "t" + std::to_string(...): GCC 12 reports a false -Wrestrict on the latter.
    std::string name = "t";
    name += std::to_string(tier);
    name += '-';
    name += std::to_string(index);
    return name;
  }
};

/// The random plant and its three logs for (tier, index). Relative to Table 2: σ0 ×0.6–1.6;
/// σ2, Fc, T_air, K_air ×0.7–1.4; vs ×0.5–2 (log-uniform); Fs/Fc uniform 1.04–1.3; u_bias
/// uniform ±40 mV; tier 2 also τ_hp, τ_hn ×0.5–3. Odd indices use the 16-bit sensor.
/// Logs: steps of 1–8 mm (the first +, the second −, the third either), at 0.5–1 s, 1 µm noise;
/// PD gains per log, kp = 30–70 V/m and kd = kp·(0.06–0.12 s) scaled by the ratio of Table 2's
/// static stage gain 4·S_d·K_air/σ2 to the plant's (the engineer tuned the PD to the stage:
/// ≥ 29° phase margin over the whole range), tf = 2–5 ms.
inline GeneralizationCase MakeGeneralizationCase(int tier, int index, bool make_logs = true) {
  GeneralizationCase c;
  c.tier = tier;
  c.index = index;
  SeededRandom rng(0x9E3779B97F4A7C15ull * static_cast<std::uint64_t>(1000 * tier + index + 1));
  PlantParams<double>& p = c.truth;  // Table 2
  FrictionParams<double>& f = p.friction;
  f.sigma0 *= rng.LogUniform(0.6, 1.6);
  f.sigma2 *= rng.LogUniform(0.7, 1.4);
  f.Fc *= rng.LogUniform(0.7, 1.4);
  p.valve.T_air *= rng.LogUniform(0.7, 1.4);
  p.valve.K_air *= rng.LogUniform(0.7, 1.4);
  f.Fs = f.Fc * rng.Uniform(1.04, 1.3);
  f.vs *= rng.LogUniform(0.5, 2.0);
  p.valve.u_bias = rng.Uniform(-0.04, 0.04);
  if (tier >= 2) {
    f.tau_hp *= rng.LogUniform(0.5, 3.0);
    f.tau_hn *= rng.LogUniform(0.5, 3.0);
  }
  c.quantized = index % 2 == 1;
  const PlantParams<double> table2;
  const double gain_scale = (table2.valve.K_air / table2.friction.sigma2) / (p.valve.K_air / f.sigma2);
  for (int i = 0; i < 3; ++i) {
    PdStepSpec s;
    const double sign = i == 0 ? 1.0 : (i == 1 ? -1.0 : (rng.Uniform() < 0.5 ? 1.0 : -1.0));
    s.step = sign * rng.Uniform(1e-3, 8e-3);
    s.t_step = rng.Uniform(0.5, 1.0);
    s.gains.kp = rng.LogUniform(30.0, 70.0) * gain_scale;
    s.gains.kd = s.gains.kp * rng.Uniform(0.06, 0.12);
    s.gains.tf = rng.Uniform(2e-3, 5e-3);
    s.quantize = c.quantized;
    s.seed = rng.Next();
    s.name = c.Name() + "-log" + std::to_string(i);
    c.specs.push_back(s);
  }
  if (make_logs) {
    for (const PdStepSpec& s : c.specs) c.logs.push_back(PdStepLog(c.truth, s).log);
  }
  return c;
}

/// The fit the benchmark judges: defaults from Table 2; tier 2 frees τ_hp and τ_hn as well.
inline FitOptions GeneralizationFitOptions(int tier, int num_threads = 1) {
  FitOptions o;
  o.num_threads = num_threads;
  if (tier >= 2) {
    o.free.push_back("tau_hp");
    o.free.push_back("tau_hn");
  }
  return o;
}

/// What "identified to the floor" means (issue acceptance): every log's free-run RMS within
/// 1.25× the true plant's own replay RMS, σ2, T_air, K_air within 2 %, Fc within 5 %, u_bias
/// within 2 mV.
struct GeneralizationVerdict {
  bool pass = false;
  std::string failed;  ///< the criteria that failed, "" when passed
  std::vector<double> rms_ratio;
  double worst_rms_ratio = 0.0;
  double sigma2_err = 0.0, T_air_err = 0.0, K_air_err = 0.0, Fc_err = 0.0;  ///< relative
  double u_bias_err = 0.0;                                                  ///< [V]
  double tau_hp_err = 0.0, tau_hn_err = 0.0;  ///< relative; reported, not judged
};

inline constexpr double kRmsRatioLimit = 1.25;

/// The truth's own free-run RMS on each log (ScoreLog at the true parameters).
inline std::vector<double> TruthReplayRms(const GeneralizationCase& c, const FitOptions& o) {
  std::vector<double> rms;
  for (const LogData& log : c.logs) rms.push_back(ScoreLog(log, c.truth, o).rms);
  return rms;
}

inline GeneralizationVerdict JudgeGeneralization(const GeneralizationCase& c, const FitResult& r,
                                                 const std::vector<double>& truth_rms) {
  GeneralizationVerdict v;
  auto fail = [&v](const std::string& what) { v.failed += (v.failed.empty() ? "" : "; ") + what; };
  char buf[96];
  for (std::size_t i = 0; i < c.logs.size(); ++i) {
    const double ratio =
        i < r.logs.size() && std::isfinite(r.logs[i].rms) ? r.logs[i].rms / truth_rms[i] : INFINITY;
    v.rms_ratio.push_back(ratio);
    v.worst_rms_ratio = std::max(v.worst_rms_ratio, ratio);
    if (!(ratio <= kRmsRatioLimit)) {
      std::snprintf(buf, sizeof buf, "rms log%zu %.2fx", i, ratio);
      fail(buf);
    }
  }
  const PlantParams<double>& t = c.truth;
  const PlantParams<double>& e = r.params;
  v.sigma2_err = e.friction.sigma2 / t.friction.sigma2 - 1.0;
  v.T_air_err = e.valve.T_air / t.valve.T_air - 1.0;
  v.K_air_err = e.valve.K_air / t.valve.K_air - 1.0;
  v.Fc_err = e.friction.Fc / t.friction.Fc - 1.0;
  v.u_bias_err = e.valve.u_bias - t.valve.u_bias;
  v.tau_hp_err = e.friction.tau_hp / t.friction.tau_hp - 1.0;
  v.tau_hn_err = e.friction.tau_hn / t.friction.tau_hn - 1.0;
  auto rel = [&](const char* key, double err, double limit) {
    if (!(std::abs(err) <= limit)) {
      std::snprintf(buf, sizeof buf, "%s %+.1f%%", key, 100.0 * err);
      fail(buf);
    }
  };
  rel("sigma2", v.sigma2_err, 0.02);
  rel("T_air", v.T_air_err, 0.02);
  rel("K_air", v.K_air_err, 0.02);
  rel("Fc", v.Fc_err, 0.05);
  if (!(std::abs(v.u_bias_err) <= 2e-3)) {
    std::snprintf(buf, sizeof buf, "u_bias %+.1f mV", 1e3 * v.u_bias_err);
    fail(buf);
  }
  v.pass = v.failed.empty();
  return v;
}

}  // namespace pneutune::testing
