// SPDX-License-Identifier: MIT
// Output error by multiple shooting.
//
// Why multiple shooting rather than one replay per log: the stage integrates velocity, so a
// replay of logged u drifts by ∫δv dt from the log for any parameter error (1 mV of u_bias is
// ~0.6 mm after 3 s), and where the drift changes when the simulated stage sticks or slips the
// cost surface gets kinks and local minima. Short segments (0.25 s by default) restart from
// their own fitted state, so every simulated trajectory stays within a small drift of the data
// and the residuals are smooth functions of the parameters; continuity residuals
// (shooting_segments.h) pull the segment ends together. With the default weight 1 the defects
// at convergence are ~1 % of the noise (10 nm on 1 µm logs), so the fit follows the data as the
// output-error fit of the whole log would; but the segment states keep that much freedom each,
// and between them they take up part of the information on the parameters: on three 3 s
// closed-loop logs the estimates spread 2.4× (σ2) to 5× (ΔF) wider than a single-shooting
// fit's, and the standard errors say so. A stiffer weight from the start (10, 30) recovers that
// but makes the solver crawl (Levenberg–Marquardt: 100+ iterations on closed-loop logs with
// stick-slip hunting, 75 against 21 from +30 %; dogleg 41 against 17); from the converged fit it
// takes 2–3 (continuity_tightening.h, `--tighten`). A very weak weight (1e-3) decouples the
// segments: an L-step-ahead prediction-error fit, the right choice for long real logs whose
// model error would otherwise show as drift (EMPS). Segments also parallelise
// (FitOptions::num_threads) and keep each Jet sweep short.

#include "pneutune/identify/output_error_model.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "pneutune/identify/fit_solve.h"
#include "pneutune/identify/segment_starts.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/sim/simulator.h"

namespace pneutune {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Rms(const std::vector<double>& y, const std::vector<double>& yh) {
  double s = 0;
  for (std::size_t k = 0; k < y.size(); ++k) s += (y[k] - yh[k]) * (y[k] - yh[k]);
  return std::sqrt(s / static_cast<double>(y.size()));
}

}  // namespace

OutputErrorModel::OutputErrorModel(const std::vector<const LogData*>& logs, const PlantParams<double>& init,
                                   const FitOptions& opt, const std::vector<std::size_t>& index)
    : segments_(logs, init, opt, index) {}

void OutputErrorModel::CheckOptions(const FitOptions& opt) {
  if (opt.idim_cutoff_hz != 0.0) throw InputError("--idim-cutoff: applies to --method idim only");
}

IdentificationProblem OutputErrorModel::Build(const PlantParams<double>& p,
                                              const std::vector<FreeParameter>& set) {
  IdentificationProblem b;
  ceres::Problem::Options po;
  b.problem = std::make_unique<ceres::Problem>(po);
  b.set = set;
  b.theta.assign(set.size(), 0.0);
  auto& states = segments_.states();
  for (const ShootingLog& L : segments_.logs()) {
    for (std::size_t s = 0; s < L.segs.size(); ++s) {
      SegmentResidual r(p, set, segments_.MakeSegmentData(L, s), segments_.config());
      std::unique_ptr<ceres::CostFunction> cost =
          segments_.options().numeric_diff ? MakeNumericSegmentCost(r) : MakeSegmentCost(r);
      std::vector<double*> blocks;
      if (!set.empty()) blocks.push_back(b.theta.data());
      blocks.push_back(states[L.segs[s].state].data());
      if (s + 1 < L.segs.size()) blocks.push_back(states[L.segs[s + 1].state].data());
      b.blocks.push_back(b.problem->AddResidualBlock(cost.release(), nullptr, blocks));
      b.data_rows.push_back(r.num_data_residuals());
      b.cont_rows.push_back(r.num_continuity_residuals());
      b.start_blocks.push_back(states[L.segs[s].state].data());
    }
    for (std::size_t s = 0; s < L.segs.size(); ++s) {
      const std::vector<int> held = segments_.Held(L, s);
      if (!held.empty()) {
        b.problem->SetManifold(
            states[L.segs[s].state].data(),
            new ceres::SubsetManifold(StartBlockSize(ShootingSegments::StartOf(L, s)), held));
      }
    }
  }
  b.BoundTheta();
  return b;
}

std::string OutputErrorModel::FirstFailure(const PlantParams<double>& p) const {
  const auto& states = segments_.states();
  for (const ShootingLog& L : segments_.logs()) {
    for (std::size_t s = 0; s < L.segs.size(); ++s) {
      SegmentResidual r(p, {}, segments_.MakeSegmentData(L, s), segments_.config());
      std::vector<double> res(static_cast<std::size_t>(r.num_residuals()));
      const double* next = s + 1 < L.segs.size() ? states[L.segs[s + 1].state].data() : nullptr;
      if (!r.Evaluate<double, double>(nullptr, states[L.segs[s].state].data(), next, res.data())) {
        return L.name + ": the model cannot be simulated at the starting parameters from t = " +
               FormatDouble(L.log->t[L.segs[s].begin]) + " s (it diverges or leaves the state limits)";
      }
    }
  }
  return {};
}

std::vector<StagePlan> OutputErrorModel::Stages(const std::vector<std::string>& free,
                                                FitStrategy strategy) const {
  return PlanStages(free, strategy);
}

double OutputErrorModel::ResetStarts(const PlantParams<double>& p, double ceiling) {
  return InitializeSegmentStarts(segments_, p, false, ceiling);
}

void OutputErrorModel::RefreshStarts(const PlantParams<double>& p) {
  InitializeSegmentStarts(segments_, p, true);
}

std::vector<double> OutputErrorModel::SavedStarts() const {
  std::vector<double> out;
  out.reserve(segments_.states().size() * kStateSize);
  for (const auto& st : segments_.states()) out.insert(out.end(), st.begin(), st.end());
  return out;
}

void OutputErrorModel::RestoreStarts(const std::vector<double>& saved) {
  auto it = saved.begin();
  for (auto& st : segments_.states()) {
    std::copy(it, it + kStateSize, st.begin());
    it += kStateSize;
  }
}

std::vector<LogFitStats> OutputErrorModel::Score(const PlantParams<double>& p, std::vector<std::string>&) {
  std::vector<LogFitStats> out;
  const Plant<double> plant(p);
  const Simulator<double> sim(plant, segments_.options().sim);
  const auto& states = segments_.states();
  for (const ShootingLog& L : segments_.logs()) {
    const LogData& log = *L.log;
    LogFitStats st;
    st.path = log.path;
    st.samples = log.t.size();
    st.duration = log.t.back() - log.t.front();
    st.median_dt = log.median_dt;
    st.y_segments.assign(log.t.size(), kNaN);
    for (std::size_t s = 0; s < L.segs.size(); ++s) {
      SegmentResidual r(p, {}, segments_.MakeSegmentData(L, s), segments_.config());
      std::vector<double> res(static_cast<std::size_t>(r.num_residuals()));
      std::vector<double> ys(L.segs[s].end - L.segs[s].begin + 1, kNaN);
      const double* next = s + 1 < L.segs.size() ? states[L.segs[s + 1].state].data() : nullptr;
      PlantState<double> x_end;
      if (r.Evaluate<double, double>(nullptr, states[L.segs[s].state].data(), next, res.data(), &x_end,
                                     ys.data())) {
        const std::size_t stop = s + 1 < L.segs.size() ? ys.size() - 1 : ys.size();
        for (std::size_t k = 0; k < stop; ++k) st.y_segments[L.segs[s].begin + k] = ys[k];
        if (s + 1 < L.segs.size()) {
          st.max_defect_y =
              std::max(st.max_defect_y, std::abs(x_end.y - segments_.StoredState(plant, L, s + 1).y));
        }
      }
    }
    st.fit_percent_segments = FitPercent(log.y, st.y_segments);
    st.rms_segments = Rms(log.y, st.y_segments);
    st.y_free.assign(log.t.size(), kNaN);
    const SimStatus status =
        sim.Replay(segments_.StoredState(plant, L, 0), log.t, log.u,
                   [&](std::size_t k, const PlantState<double>& x) { st.y_free[k] = x.y; });
    st.free_run_ok = status.ok;
    if (!status.ok) st.message = "free-run replay: " + status.message;
    st.fit_percent = FitPercent(log.y, st.y_free);
    st.rms = Rms(log.y, st.y_free);
    st.noise_floor = L.condition.noise_floor;
    st.floor_ratio = st.rms / std::hypot(st.noise_floor, segments_.options().model_floor);
    st.starts_at_rest = L.condition.starts_at_rest;
    st.start = DescribeStart(L.condition) + (L.first == SegmentStart::kRest
                                                 ? "; started at rest (y0, p0 fitted)"
                                                 : "; started in motion (y0, v0, p0 fitted)");
    out.push_back(std::move(st));
  }
  return out;
}

}  // namespace pneutune
