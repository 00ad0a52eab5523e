// SPDX-License-Identifier: MIT
#include "pneutune/identify/shooting_segments.h"

#include <algorithm>
#include <cmath>

#include "pneutune/identify/fit_logs.h"

namespace pneutune {
namespace {

constexpr std::size_t kMinSegmentSamples = 20;

double MedianDt(const LogData& log) {
  std::vector<double> d(log.t.size() - 1);
  for (std::size_t k = 0; k + 1 < log.t.size(); ++k) d[k] = log.t[k + 1] - log.t[k];
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

}  // namespace

ShootingSegments::ShootingSegments(const std::vector<const LogData*>& logs, const PlantParams<double>& init,
                                   const FitOptions& opt, const std::vector<std::size_t>& index)
    : opt_(opt) {
  cfg_.y_scale = opt.y_scale;
  cfg_.loss = opt.loss;
  cfg_.loss_scale = opt.loss_scale / opt.y_scale;
  cfg_.sim = opt.sim;
  ideal_valve_ = !(init.valve.T_air > 0.0);
  const double M = Plant<double>(init).Inertia();
  unit_ = {1e-3, 1e-2, std::max(std::abs(init.valve.K_air), 1e-9),
           std::max(init.friction.Fs / init.friction.sigma0, 1e-12), 1e-2};
  std::size_t n_states = 0;
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const LogData& log = *logs[i];
    ShootingLog L;
    L.log = &log;
    L.name = LogName(log, index.empty() ? i : index[i]);
    const std::size_t n = log.t.size();
    const double duration = log.t.back() - log.t.front();
    std::size_t n_seg = 1;
    if (opt.segment_length > 0.0) {
      n_seg = static_cast<std::size_t>(std::max(1.0, std::floor(duration / opt.segment_length + 0.5)));
    }
    n_seg = std::max<std::size_t>(1, std::min(n_seg, (n - 1) / kMinSegmentSamples));
    std::size_t prev = 0;
    for (std::size_t s = 0; s < n_seg; ++s) {
      Segment seg;
      seg.begin = prev;
      if (s + 1 == n_seg) {
        seg.end = n - 1;
      } else {
        const double tb = log.t.front() + duration * static_cast<double>(s + 1) / static_cast<double>(n_seg);
        seg.end = static_cast<std::size_t>(std::lower_bound(log.t.begin(), log.t.end(), tb) - log.t.begin());
      }
      seg.state = n_states++;
      prev = seg.end;
      L.segs.push_back(seg);
    }
    L.v_window =
        std::max<std::size_t>(2, static_cast<std::size_t>(std::lround(opt.velocity_window / MedianDt(log))));
    L.condition = AssessLog(log);
    const bool rest = opt.initial_state == InitialState::kRest ||
                      (opt.initial_state == InitialState::kAuto && L.condition.starts_at_rest);
    L.first = rest ? SegmentStart::kRest : SegmentStart::kMoving;
    logs_.push_back(std::move(L));
  }
  states_.assign(n_states, std::array<double, kStateSize>{});
  const double seg_len = opt.segment_length > 0 ? opt.segment_length : 1.0;
  const double tau_v = std::min(seg_len, M / std::max(init.friction.sigma2, 1e-12));
  const double y_s = opt.y_scale;
  base_cont_ = {y_s, y_s / tau_v,
                y_s * init.friction.sigma2 / (4.0 * init.stage.S_d * std::max(init.valve.T_air, 1e-6)), y_s,
                y_s * init.friction.sigma2 / (std::max(init.friction.Fs, 1e-12) * seg_len)};
}

PlantState<double> ShootingSegments::StoredState(const Plant<double>& plant, const ShootingLog& L,
                                                 std::size_t s) const {
  return StartStateFromBlock(plant, StartOf(L, s), states_[L.segs[s].state].data(), unit_);
}

void ShootingSegments::Store(const ShootingLog& L, std::size_t s, const PlantState<double>& x) {
  auto& st = states_[L.segs[s].state];
  switch (StartOf(L, s)) {
    case SegmentStart::kRest:
      st = {x.y / unit_[0], x.p / unit_[2], 0, 0, 0};
      break;
    case SegmentStart::kMoving:
      st = {x.y / unit_[0], x.v / unit_[1], x.p / unit_[2], 0, 0};
      break;
    case SegmentStart::kState:
      st = {x.y / unit_[0], x.v / unit_[1], x.p / unit_[2], x.z / unit_[3], x.h / unit_[4]};
      break;
  }
}

SegmentData ShootingSegments::MakeSegmentData(const ShootingLog& L, std::size_t s) const {
  const Segment& seg = L.segs[s];
  const LogData& log = *L.log;
  SegmentData d;
  const std::size_t len = seg.end - seg.begin + 1;
  d.t = std::span<const double>(log.t).subspan(seg.begin, len);
  d.u = std::span<const double>(log.u).subspan(seg.begin, len);
  d.y = std::span<const double>(log.y).subspan(seg.begin, len);
  const bool last = s + 1 == L.segs.size();
  const std::size_t stop = last ? seg.end : seg.end - 1;
  const std::size_t dec = static_cast<std::size_t>(opt_.decimation);
  for (std::size_t k = seg.begin; k <= stop; ++k) {
    if (k % dec == 0 || k + 1 == log.t.size())
      d.residual_at.push_back(static_cast<std::uint32_t>(k - seg.begin));
  }
  d.start = StartOf(L, s);
  d.state_unit = unit_;
  d.has_next = !last;
  if (d.has_next) {
    const double w = opt_.continuity_weight *
                     std::sqrt(static_cast<double>(std::max<std::size_t>(1, d.residual_at.size())));
    for (int j = 0; j < kStateSize; ++j) {
      d.tied[j] = !(j == 2 && ideal_valve_);
      d.continuity_unit[j] = base_cont_[j] / w;
    }
  }
  return d;
}

std::vector<int> ShootingSegments::Held(const ShootingLog& L, std::size_t s) const {
  std::vector<int> held;
  if (ideal_valve_) held.push_back(StartBlockP(StartOf(L, s)));
  return held;
}

int ShootingSegments::InitialStateDof() const {
  int dof = 0;
  for (const ShootingLog& L : logs_) dof += StartBlockSize(L.first) - (ideal_valve_ ? 1 : 0);
  return dof;
}

}  // namespace pneutune
