// SPDX-License-Identifier: MIT
#include "pneutune/identify/segment_starts.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "pneutune/sim/simulator.h"

namespace pneutune {
namespace {

/// Observer bandwidth [Hz]: fast enough to follow a stage whose parameters are tens of percent
/// off (it corrects the model's error in y within ~1/(2π·20 Hz) = 8 ms), slow enough that the
/// velocity it estimates from 1 µm of noise at 10 kHz is ~1e-5 m/s (the noise gain of a
/// critically damped second-order observer, σ·sqrt(ω³·Δt)).
constexpr double kObserverHz = 20.0;

/// Least-squares slope of y over the samples [k − w, k + w] (clipped to the log) [m/s].
double VelocityAt(const LogData& log, std::size_t k, std::size_t w) {
  const std::size_t a = k >= w ? k - w : 0, b = std::min(log.t.size() - 1, k + w);
  double st = 0, sy = 0;
  const double m = static_cast<double>(b - a + 1);
  for (std::size_t i = a; i <= b; ++i) {
    st += log.t[i];
    sy += log.y[i];
  }
  st /= m;
  sy /= m;
  double num = 0, den = 0;
  for (std::size_t i = a; i <= b; ++i) {
    num += (log.t[i] - st) * (log.y[i] - sy);
    den += (log.t[i] - st) * (log.t[i] - st);
  }
  return den > 0 ? num / den : 0.0;
}

/// The observer's state at every segment start of L, from x0 at the log's first sample.
std::vector<PlantState<double>> ObserverStates(const Plant<double>& plant, const Simulator<double>& sim,
                                               const ShootingLog& L, const PlantState<double>& x0) {
  const LogData& log = *L.log;
  const double w = 2.0 * M_PI * kObserverHz;
  std::vector<PlantState<double>> out(L.segs.size(), x0);
  PlantState<double> x = x0;
  StepCoefficients<double> cache;
  std::size_t next = 1;
  for (std::size_t k = 0; k + 1 < log.t.size() && next < L.segs.size(); ++k) {
    const double dt = log.t[k + 1] - log.t[k];
    if (!sim.Advance(x, log.u[k], dt, cache)) {
      x = RestState(plant, log.y[k + 1], plant.valve().SettledPressure(log.u[k]));
    }
    // Critically damped output injection on the double integrator y'' = a: gains 2ω, ω²
    // (a discrete alpha-beta filter; stable for ω·Δt < 1, i.e. any sample rate above 130 Hz).
    // Below 4·kObserverHz·π sample rate the bandwidth is lowered to 0.5/Δt (α = 1, β = 0.25).
    const double wd = std::min(w, 0.5 / dt);
    const double e = log.y[k + 1] - x.y;
    x.y += 2.0 * wd * dt * e;
    x.v += wd * wd * dt * e;
    if (k + 1 == L.segs[next].begin) out[next++] = x;
  }
  return out;
}

/// ½-less cost of segment s of L started from x0: Σ r² of its data residuals (every residual
/// sample, plain squares) plus, when `prev_end` is given, the squared continuity residuals
/// between prev_end and x0. `x_end` gets the simulated state at the segment's last sample.
/// +inf if the replay fails.
double SegmentCost(const ShootingSegments& segments, const Simulator<double>& sim, const ShootingLog& L,
                   std::size_t s, const PlantState<double>& x0, const PlantState<double>* prev_end,
                   PlantState<double>* x_end) {
  const Segment& seg = L.segs[s];
  const LogData& log = *L.log;
  const SegmentData d = segments.MakeSegmentData(L, s);
  const double inv = 1.0 / segments.config().y_scale;
  double c = 0.0;
  std::size_t next = 0;
  const std::size_t len = seg.end - seg.begin + 1;
  PlantState<double> last = x0;
  const SimStatus status = sim.Replay(x0, d.t, d.u, [&](std::size_t k, const PlantState<double>& x) {
    if (next < d.residual_at.size() && d.residual_at[next] == k) {
      const double r = (x.y - log.y[seg.begin + k]) * inv;
      c += r * r;
      ++next;
    }
    if (k + 1 == len) last = x;
  });
  if (!status.ok || !std::isfinite(c)) return std::numeric_limits<double>::infinity();
  if (prev_end != nullptr && s > 0) {
    const SegmentData dp = segments.MakeSegmentData(L, s - 1);
    const double a[kStateSize] = {prev_end->y, prev_end->v, prev_end->p, prev_end->z, prev_end->h};
    const double b[kStateSize] = {x0.y, x0.v, x0.p, x0.z, x0.h};
    for (int j = 0; j < kStateSize; ++j) {
      if (!dp.tied[j]) continue;
      const double r = (a[j] - b[j]) / dp.continuity_unit[j];
      c += r * r;
    }
  }
  if (x_end != nullptr) *x_end = last;
  return c;
}

}  // namespace

double InitializeSegmentStarts(ShootingSegments& segments, const PlantParams<double>& p, bool keep_current,
                               double ceiling) {
  const Plant<double> plant(p);
  const Simulator<double> sim(plant, segments.options().sim);
  double total = 0.0;
  for (const ShootingLog& L : segments.logs()) {
    const LogData& log = *L.log;
    const double p_settled = plant.valve().SettledPressure(log.u.front());
    const double y0 = L.condition.start_position;
    // The valve either settled on u_0 or cold (p = 0: a log started with the air supply).
    const double v0 = VelocityAt(log, 0, L.v_window);
    std::vector<PlantState<double>> firsts;
    for (double p0 : {p_settled, 0.0}) {
      firsts.push_back(L.first == SegmentStart::kRest ? RestState(plant, y0, p0)
                                                      : SlidingState(plant, y0, v0, p0));
    }
    if (keep_current) firsts.push_back(segments.StoredState(plant, L, 0));
    PlantState<double> first = firsts.front(), end = first;
    double cost = std::numeric_limits<double>::infinity();
    for (const PlantState<double>& x : firsts) {
      PlantState<double> e;
      const double c = SegmentCost(segments, sim, L, 0, x, nullptr, &e);
      if (c < cost) {
        cost = c;
        first = x;
        end = e;
      }
    }
    segments.Store(L, 0, first);
    total += cost;
    if (total >= ceiling) return total;
    if (L.segs.size() < 2) continue;
    const std::vector<PlantState<double>> observed =
        ObserverStates(plant, sim, L, segments.StoredState(plant, L, 0));
    for (std::size_t s = 1; s < L.segs.size(); ++s) {
      const PlantState<double> carried = end;
      std::vector<PlantState<double>> candidates = {carried, observed[s]};
      if (keep_current) candidates.push_back(segments.StoredState(plant, L, s));
      double best = std::numeric_limits<double>::infinity();
      PlantState<double> chosen = carried, chosen_end = carried;
      for (const PlantState<double>& x : candidates) {
        PlantState<double> e;
        const double c = SegmentCost(segments, sim, L, s, x, &carried, &e);
        if (c < best) {
          best = c;
          chosen = x;
          chosen_end = e;
        }
      }
      if (!std::isfinite(best)) {
        chosen =
            RestState(plant, log.y[L.segs[s].begin], plant.valve().SettledPressure(log.u[L.segs[s].begin]));
        SegmentCost(segments, sim, L, s, chosen, nullptr, &chosen_end);
      }
      segments.Store(L, s, chosen);
      end = chosen_end;
      total += best;
      if (total >= ceiling) return total;
    }
  }
  return total;
}

}  // namespace pneutune
