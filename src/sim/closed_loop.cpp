// SPDX-License-Identifier: MIT
#include "pneutune/sim/closed_loop.h"

#include <cmath>
#include <string>

#include "pneutune/control/pdd2.h"
#include "pneutune/control/pi_d.h"
#include "pneutune/control/ppc_smc.h"
#include "pneutune/model/plant.h"
#include "pneutune/sim/gaussian_noise.h"

namespace pneutune {

namespace {

std::string Num(double x) { return std::to_string(x); }

// The loop, once per controller type (Ctrl: Rest(y0), Step(state, t, r, ṙ, r̈, y_meas)).
template <typename Ctrl>
ClosedLoopResult RunLoop(const Ctrl& ctrl, const Plant<double>& plant, const Experiment& exp,
                         bool has_envelope, TraceSink* trace, const SimOptions& sim_options,
                         const EarlyStop& stop) {
  ClosedLoopResult res;
  const Simulator<double> sim(plant, sim_options);
  const Reference ref(exp);
  const std::size_t n = exp.Samples();
  const double t_end = static_cast<double>(n - 1) * exp.dt;
  MetricsAccumulator acc(exp.metrics, exp.step_time, t_end, ref.Final() - ref.Initial(), has_envelope);

  // One stream for the run (gaussian_noise.h: the same on any standard library); per sample,
  // the LVDT draw first, then the valve draw.
  GaussianNoise gauss(exp.seed);
  const double q = exp.lvdt_quantization;
  auto measure = [&](double y) {
    double ym = y;
    if (exp.lvdt_noise_rms > 0.0) ym += exp.lvdt_noise_rms * gauss.Next();
    if (q > 0.0) ym = q * std::nearbyint(ym / q);
    return ym;
  };

  PlantState<double> x;
  x.y = ref.Initial();
  auto state = ctrl.Rest(x.y);
  StepCoefficients<double> cache;
  std::size_t cursor = 0;
  double u_last = 0.0;
  std::size_t k = 0;  // next sample to score
  // The next sample at which the early stop looks; n (never reached) when it is off.
  std::size_t next_check = stop.active() ? stop.check_every : n;
  for (; k < n; ++k) {
    const double t = static_cast<double>(k) * exp.dt;
    const ReferenceValue rv = ref.At(t, cursor);
    const double y_meas = measure(x.y);
    const ControllerOutput<double> out = ctrl.Step(state, t, rv.r, rv.rd, rv.rdd, y_meas);
    const double e_true = rv.r - x.y;
    MetricsSample ms;
    ms.t = t;
    ms.e = exp.metrics.signal == MetricsSignal::kTrue ? e_true : rv.r - y_meas;
    ms.u = out.u;
    ms.saturated = out.saturated;
    ms.e_lo = out.e_lo;
    ms.e_hi = out.e_hi;
    ms.clamped = out.clamped;
    acc.Add(ms);
    if (trace != nullptr) {
      trace->Add({t, rv.r, x.y, y_meas, out.u, e_true, out.e_lo, out.e_hi, out.s, out.r_star, out.y_n, x.v,
                  x.p, out.u_demand});
    }
    if (!std::isfinite(out.u) || !std::isfinite(out.r_star) || !std::isfinite(out.y_n)) {
      res.diverged = true;
      res.message = "controller output not finite at t = " + Num(t) + " s (u = " + Num(out.u) +
                    " V, r* = " + Num(out.r_star) + " m, y_n = " + Num(out.y_n) + " m)";
      ++k;
      break;
    }
    u_last = out.u;
    if (k == next_check) {
      next_check += stop.check_every;
      if (acc.itae_so_far() > stop.itae_limit_m_s2 ||
          (stop.on_envelope_violation && acc.envelope_violated_so_far())) {
        res.stopped_early = true;
        ++k;
        break;
      }
    }
    if (k + 1 == n) continue;
    double u_applied = out.u;
    if (exp.valve_noise_rms > 0.0) u_applied += exp.valve_noise_rms * gauss.Next();
    if (!sim.Advance(x, u_applied, exp.dt, cache)) {
      res.diverged = true;
      res.message = "plant diverged at t = " + Num(t + exp.dt) + " s (y = " + Num(x.y) +
                    " m, v = " + Num(x.v) + " m/s, p = " + Num(x.p) + " Pa)";
      ++k;
      break;
    }
  }
  res.samples = k;
  if (res.diverged) {
    acc.SetDiverged();
    for (; k < n; ++k) {
      MetricsSample ms;
      ms.t = static_cast<double>(k) * exp.dt;
      ms.e = kDivergedError;
      ms.u = std::isfinite(u_last) ? u_last : 0.0;
      ms.saturated = true;
      ms.e_lo = -kDivergedError;
      ms.e_hi = kDivergedError;
      acc.Add(ms);
    }
  }
  res.metrics = acc.Finish();
  res.metrics.stopped_early = res.stopped_early;
  res.metrics.samples_simulated = res.samples;
  res.metrics.samples_planned = n;
  return res;
}

ClosedLoopResult Invalid(const std::string& why, const Experiment& exp, bool has_envelope) {
  ClosedLoopResult res;
  res.diverged = true;
  res.message = why;
  // Scored as |e| = kDivergedError over [t_step, t_end] (two samples: the trapezoid is exact).
  const Experiment safe;
  const bool times_ok = std::isfinite(exp.step_time) && std::isfinite(exp.duration) && exp.step_time >= 0.0 &&
                        exp.duration > exp.step_time;
  const double t_step = times_ok ? exp.step_time : safe.step_time;
  const double t_end = times_ok ? exp.duration : safe.duration;
  MetricsOptions mo;
  mo.settling_band = exp.metrics.settling_band;
  MetricsAccumulator acc(mo, t_step, t_end, 1.0, has_envelope);
  acc.SetDiverged();
  for (double t : {t_step, t_end}) {
    MetricsSample ms;
    ms.t = t;
    ms.e = kDivergedError;
    ms.u = 0.0;
    ms.saturated = true;
    ms.e_lo = -kDivergedError;
    ms.e_hi = kDivergedError;
    acc.Add(ms);
  }
  res.metrics = acc.Finish();
  return res;
}

}  // namespace

ClosedLoopResult RunClosedLoop(const PlantParams<double>& plant_params, const PlantParams<double>& model,
                               const ControllerSpec& spec, const Experiment& exp, TraceSink* trace,
                               const SimOptions& sim, const EarlyStop& stop) {
  const bool has_envelope = spec.kind() == ControllerKind::kPpcSmc;
  if (const ExperimentProblem xp = CheckExperiment(exp); !xp.ok()) {
    return Invalid("invalid experiment: " + xp.key + ": expected " + xp.expected + ", got " + Num(xp.got),
                   exp, has_envelope);
  }
  if (const GainsProblem gp = CheckGains(spec); !gp.ok()) {
    return Invalid("invalid gains: " + gp.key + ": expected " + gp.expected + ", got " +
                       (gp.got_text.empty() ? Num(gp.got) : gp.got_text),
                   exp, has_envelope);
  }
  const Plant<double> plant(plant_params);
  switch (spec.kind()) {
    case ControllerKind::kPpcSmc:
      return RunLoop(PpcSmc<double>(std::get<PpcSmcGains>(spec.gains), model, exp.dt, exp.step_time), plant,
                     exp, true, trace, sim, stop);
    case ControllerKind::kPiD:
      return RunLoop(PiD<double>(std::get<PiDGains>(spec.gains), model, exp.dt), plant, exp, false, trace,
                     sim, stop);
    case ControllerKind::kPdD2:
      return RunLoop(PdD2<double>(std::get<PdD2Gains>(spec.gains), model, exp.dt), plant, exp, false, trace,
                     sim, stop);
  }
  return Invalid("unknown controller", exp, has_envelope);
}

}  // namespace pneutune
