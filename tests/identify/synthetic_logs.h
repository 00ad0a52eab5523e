// SPDX-License-Identifier: MIT
#pragma once
// Synthetic logs for identification tests: a "true" plant driven open loop by a command profile or
// closed loop by a simple PID on the noisy measurement, with seeded Gaussian LVDT noise.
// The logs follow the log convention (docs/file-formats.md): row k holds t_k, u_k (held on
// [t_k, t_k+1)) and y(t_k) + noise.

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "pneutune/io/log_csv.h"
#include "pneutune/model/plant.h"
#include "pneutune/sim/simulator.h"

namespace pneutune::testing {

/// The golden "true" plant: every default-free parameter 20–40 % away from Table 2.
inline PlantParams<double> GoldenTruth() {
  PlantParams<double> p;       // Table 2
  p.friction.sigma0 = 1.95e4;  // +30 %
  p.friction.sigma2 = 226.0;   // +30 %  (mechanical pole m/σ2 = 0.066 s)
  p.friction.Fc = 0.52;        // +30 %
  p.friction.Fs = 0.535;       // +30 %  (ΔF = 0.015 N)
  p.friction.vs = 0.013;       // +30 %
  p.valve.T_air = 0.104;       // +30 %
  p.valve.K_air = 3.15e4;      // −25 %
  p.valve.u_bias = 0.004;      // Table 2: 0 (a 4 mV valve null offset)
  return p;
}

inline void AddNoise(std::vector<double>& y, double sigma, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, sigma);
  for (double& v : y) v += n(rng);
}

/// Open loop: replays u(t) through the plant from rest (valve settled on u(0)).
inline LogData OpenLoopLog(const PlantParams<double>& truth, const std::function<double(double)>& u_of_t,
                           double duration, double dt, double noise, unsigned seed, std::string name = {}) {
  LogData log;
  log.path = std::move(name);
  const std::size_t n = static_cast<std::size_t>(std::lround(duration / dt)) + 1;
  for (std::size_t k = 0; k < n; ++k) {
    log.t.push_back(static_cast<double>(k) * dt);
    log.u.push_back(u_of_t(log.t.back()));
  }
  log.y.resize(n);
  const Plant<double> plant(truth);
  const Simulator<double> sim(plant);
  PlantState<double> x0;
  x0.p = plant.valve().SettledPressure(log.u[0]);
  x0.z = std::clamp(plant.PistonForce(x0.p), -truth.friction.Fs, truth.friction.Fs) / truth.friction.sigma0;
  sim.Replay(x0, log.t, log.u, [&](std::size_t k, const PlantState<double>& x) { log.y[k] = x.y; });
  AddNoise(log.y, noise, seed);
  log.median_dt = dt;
  return log;
}

/// One 1.5 s, 10 kHz open-loop log with 1 µm noise: a drive pulse of `amp` volts for 50 ms at
/// t = 0.3 s, then probing pulses that stick and slip the stage.
inline LogData ShortProbingLog(const PlantParams<double>& truth, unsigned seed, double amp = 0.5) {
  auto profile = [amp](double t) {
    if (t >= 0.3 && t < 0.35) return amp;
    if (t >= 0.35 && t < 0.37) return -0.5 * amp;
    if (t >= 0.8 && t < 0.9) return -0.1 * amp;
    if (t >= 1.1 && t < 1.2) return 0.12 * amp;
    return 0.0;
  };
  return OpenLoopLog(truth, profile, 1.5, 1e-4, 1e-6, seed, "short-" + std::to_string(seed));
}

/// A step-shaped open-loop command: a drive pulse of `amp` volts for `width` seconds at t = 1 s,
/// a braking pulse, then small probing pulses that stick and slip the stage at low speed.
inline std::function<double(double)> StepPulses(double amp, double width) {
  return [=](double t) {
    const double s = amp > 0 ? 1.0 : -1.0;
    if (t >= 1.0 && t < 1.0 + width) return amp;
    if (t >= 1.0 + width && t < 1.0 + width + 0.03) return -0.5 * amp;
    if (t >= 1.6 && t < 1.7) return 0.06 * s;
    if (t >= 2.0 && t < 2.1) return -0.05 * s;
    if (t >= 2.4 && t < 2.6) return 0.04 * s;
    return 0.0;
  };
}

/// An open-loop step log: StepPulses with the drive-pulse width found by bisection so that the
/// noise-free stage has moved by `step` at t = 1.5 s (±1 %); amplitude ±0.5 V.
inline LogData OpenLoopStepLog(const PlantParams<double>& truth, double step, double duration, double dt,
                               double noise, unsigned seed, std::string name = {}) {
  const double amp = step > 0 ? 0.5 : -0.5;
  auto travel = [&](double width) {
    const LogData l = OpenLoopLog(truth, StepPulses(amp, width), 1.5, dt, 0.0, seed);
    return l.y.back() - l.y.front();
  };
  double lo = 0.0, hi = 0.5;  // a 0.5 s pulse moves the stage by ~25 mm
  for (int i = 0; i < 40 && hi - lo > 1e-5; ++i) {
    const double mid = 0.5 * (lo + hi);
    (std::abs(travel(mid)) < std::abs(step) ? lo : hi) = mid;
  }
  return OpenLoopLog(truth, StepPulses(amp, 0.5 * (lo + hi)), duration, dt, noise, seed, std::move(name));
}

/// Closed loop: PID on the noisy measurement (filtered derivative), reference step of `step` m at
/// t = 1 s. Gains chosen for ~40° phase margin on the Table 2 plant (crossover ~6 rad/s).
inline LogData ClosedLoopLog(const PlantParams<double>& truth, double step, double duration, double dt,
                             double noise, unsigned seed, std::string name = {}) {
  LogData log;
  log.path = std::move(name);
  const std::size_t n = static_cast<std::size_t>(std::lround(duration / dt)) + 1;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0.0, noise);
  const Plant<double> plant(truth);
  const Simulator<double> sim(plant);
  PlantState<double> x;
  const double kp = 60.0, kd = 4.0, ki = 120.0, tf = 2e-3;  // V/m, V·s/m, V/(m·s), s
  double integ = 0.0, d_state = 0.0, y_prev = 0.0;
  StepCoefficients<double> cache;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const double ym = x.y + nd(rng);
    const double r = t >= 1.0 ? step : 0.0;
    const double e = r - ym;
    if (k > 0) d_state += (dt / (tf + dt)) * ((ym - y_prev) / dt - d_state);
    y_prev = ym;
    integ += ki * e * dt;
    integ = std::clamp(integ, -1.0, 1.0);
    const double u = std::clamp(kp * e - kd * d_state + integ, -5.0, 5.0);
    log.t.push_back(t);
    log.u.push_back(u);
    log.y.push_back(ym);
    if (k + 1 < n) sim.Advance(x, u, dt, cache);
  }
  log.median_dt = dt;
  return log;
}

}  // namespace pneutune::testing
