// SPDX-License-Identifier: MIT
// Identification speed (issue 4): the golden fit — 3 closed-loop logs × 3 s at 10 kHz (90,003
// samples), default free set (8 parameters), from Table 2, on one thread — with automatic
// differentiation (ceres::Jet through the simulator) and, for comparison, with central numeric
// differences (ceres::DynamicNumericDiffCostFunction). Target for the AD fit: ≤ 10 s.
// Counters: ceres_iterations, s_per_iteration, fit_seconds; the segment benchmarks give the cost
// of one Jacobian of one 0.25 s segment (2,500 steps) both ways. BM_FitGolden3x3sInverseModel:
// the same fit with the inverse-model residual (--method idim).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "../identify/synthetic_logs.h"
#include "pneutune/identify/fit.h"

namespace {

const std::vector<pneutune::LogData>& GoldenLogs() {
  static const std::vector<pneutune::LogData> logs = [] {
    std::vector<pneutune::LogData> l;
    const double steps[3] = {5e-3, -3e-3, 8e-3};
    for (int i = 0; i < 3; ++i) {
      l.push_back(pneutune::testing::ClosedLoopLog(pneutune::testing::GoldenTruth(), steps[i], 3.0, 1e-4,
                                                   1e-6, 21 + i));
    }
    return l;
  }();
  return logs;
}

void RunFit(benchmark::State& state, bool numeric, bool inverse = false) {
  pneutune::FitOptions o;
  o.num_threads = 1;
  o.numeric_diff = numeric;
  if (inverse) o.method = pneutune::FitMethod::kInverseModel;
  pneutune::FitResult r;
  for (auto _ : state) {
    r = pneutune::Fit(GoldenLogs(), pneutune::PlantParams<double>{}, o);
    if (!r.ok) state.SkipWithError(r.message.c_str());
  }
  state.counters["ceres_iterations"] = r.iterations;
  state.counters["s_per_iteration"] = r.iterations > 0 ? r.seconds / r.iterations : 0.0;
  state.counters["fit_seconds"] = r.seconds;
  state.counters["sigma2_rel_err"] =
      r.params.friction.sigma2 / pneutune::testing::GoldenTruth().friction.sigma2 - 1.0;
}

void BM_FitGolden3x3sAutoDiff(benchmark::State& state) { RunFit(state, false); }
void BM_FitGolden3x3sNumericDiff(benchmark::State& state) { RunFit(state, true); }
// The same logs with --method idim (fit_seconds includes scoring every log by output error).
void BM_FitGolden3x3sInverseModel(benchmark::State& state) { RunFit(state, false, true); }

// The peer comparison of the identification issue: sigma2, Fc, Fs, T_air, K_air fitted from +30 %
// on three 3 s, 10 kHz closed-loop logs of the Table 2 plant (steps +5, −3, +8 mm, 1 µm noise),
// the rest of the plant known. Arg: threads. Counters: fit_seconds, the worst relative error of
// the five parameters (the peer reaches 0.05 %), iterations.
void BM_FitFiveFromPlus30(benchmark::State& state) {
  static const std::vector<pneutune::LogData> logs = [] {
    std::vector<pneutune::LogData> l;
    const double steps[3] = {5e-3, -3e-3, 8e-3};
    for (int i = 0; i < 3; ++i) {
      l.push_back(pneutune::testing::ClosedLoopLog(pneutune::PlantParams<double>{}, steps[i], 3.0, 1e-4, 1e-6,
                                                   31 + i));
    }
    return l;
  }();
  // PNEUTUNE_PEER_LOGS_DIR set: the three logs go to <dir>/fit_five_{0,1,2}.csv (t,u,y) for the
  // Python peer (tests/bench/peer/run_fit_five_peer.sh).
  if (const char* dir = std::getenv("PNEUTUNE_PEER_LOGS_DIR"); dir != nullptr && *dir != '\0') {
    for (std::size_t i = 0; i < logs.size(); ++i) {
      const std::string path = std::string(dir) + "/fit_five_" + std::to_string(i) + ".csv";
      std::FILE* f = std::fopen(path.c_str(), "w");
      if (f == nullptr) {
        state.SkipWithError(("cannot write " + path).c_str());
        return;
      }
      std::fputs("t,u,y\n", f);
      for (std::size_t k = 0; k < logs[i].t.size(); ++k) {
        std::fprintf(f, "%.17g,%.17g,%.17g\n", logs[i].t[k], logs[i].u[k], logs[i].y[k]);
      }
      std::fclose(f);
    }
  }
  const pneutune::PlantParams<double> truth;
  pneutune::PlantParams<double> init = truth;
  init.friction.sigma2 *= 1.3;
  init.friction.Fc *= 1.3;
  init.friction.Fs *= 1.3;
  init.valve.T_air *= 1.3;
  init.valve.K_air *= 1.3;
  pneutune::FitOptions o;
  o.free = {"sigma2", "Fc", "Fs", "T_air", "K_air"};
  o.num_threads = static_cast<int>(state.range(0));
  pneutune::FitResult r;
  for (auto _ : state) {
    r = pneutune::Fit(logs, init, o);
    if (!r.ok) state.SkipWithError(r.message.c_str());
  }
  double worst = 0.0;
  for (const char* k : {"sigma2", "Fc", "dF", "T_air", "K_air"}) {
    worst = std::max(worst,
                     std::abs(pneutune::FreeKeyValue(r.params, k) / pneutune::FreeKeyValue(truth, k) - 1.0));
  }
  state.counters["fit_seconds"] = r.seconds;
  state.counters["worst_rel_err"] = worst;
  state.counters["ceres_iterations"] = r.iterations;
}

// One Jacobian of one 0.25 s segment (2,500 samples, 8 free parameters + 5 states + 5 next).
void RunSegment(benchmark::State& state, bool numeric) {
  const pneutune::LogData& log = GoldenLogs()[0];
  const pneutune::PlantParams<double> p;
  pneutune::SegmentData d;
  const std::size_t b = 10000, n = 2501;  // 1.0 … 1.25 s: the step
  d.t = std::span<const double>(log.t).subspan(b, n);
  d.u = std::span<const double>(log.u).subspan(b, n);
  d.y = std::span<const double>(log.y).subspan(b, n);
  for (std::uint32_t k = 0; k + 1 < n; ++k) d.residual_at.push_back(k);
  d.has_next = true;
  d.tied = {true, true, true, true, true};
  d.continuity_unit = {1e-8, 1e-6, 1.0, 1e-8, 1e-4};
  d.state_unit = {1e-3, 1e-2, 4.2e4, 2.7e-5, 1e-2};
  const pneutune::SegmentResidual r(p, pneutune::MakeFreeSet(pneutune::DefaultFreeKeys(), p, {}), d, {});
  const auto cost = numeric ? pneutune::MakeNumericSegmentCost(r) : pneutune::MakeSegmentCost(r);
  std::vector<double> theta(8, 0.0), xb = {log.y[b] / 1e-3, 0.0, 0.0, 0.0, 0.0}, xn(5, 0.0);
  const double* params[3] = {theta.data(), xb.data(), xn.data()};
  std::vector<double> res(static_cast<std::size_t>(r.num_residuals())), j0(res.size() * 8),
      j1(res.size() * 5), j2(res.size() * 5);
  double* jac[3] = {j0.data(), j1.data(), j2.data()};
  for (auto _ : state) {
    if (!cost->Evaluate(params, res.data(), jac)) state.SkipWithError("segment evaluation failed");
    benchmark::DoNotOptimize(j0.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long long>(n));
}

void BM_FitSegmentJacobianAutoDiff(benchmark::State& state) { RunSegment(state, false); }
void BM_FitSegmentJacobianNumericDiff(benchmark::State& state) { RunSegment(state, true); }

}  // namespace

BENCHMARK(BM_FitGolden3x3sAutoDiff)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_FitGolden3x3sNumericDiff)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_FitGolden3x3sInverseModel)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_FitFiveFromPlus30)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_FitSegmentJacobianAutoDiff)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FitSegmentJacobianNumericDiff)->Unit(benchmark::kMillisecond);
