// SPDX-License-Identifier: MIT
// Closed-loop speed: one 3 s run at 10 kHz (30,001 samples) of each controller on the Table 2
// plant with 1 µm RMS LVDT noise, no trace — what the tuner pays per scenario evaluation.
// Target for PPC-SMC: ≤ 5 ms per run. items/s = samples/s.

#include <benchmark/benchmark.h>

#include <vector>

#include "pneutune/control/gains.h"
#include "pneutune/control/ppc_smc.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/closed_loop.h"
#include "pneutune/sim/gaussian_noise.h"

namespace {

void RunController(benchmark::State& state, const pneutune::ControllerSpec& spec) {
  const pneutune::PlantParams<double> plant;
  const pneutune::Experiment exp;  // 0.1 ms, 3 s, +1 mm step at 1 s, 1 µm noise
  for (auto _ : state) {
    const pneutune::ClosedLoopResult r = pneutune::RunClosedLoop(plant, plant, spec, exp);
    if (r.diverged) state.SkipWithError(r.message.c_str());
    benchmark::DoNotOptimize(r.metrics.itae_m_s2);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long long>(exp.Samples()));
}

void BM_ClosedLoopPpcSmc3s(benchmark::State& state) { RunController(state, {pneutune::PpcSmcGains{}}); }
void BM_ClosedLoopPiD3s(benchmark::State& state) { RunController(state, {pneutune::PiDGains{}}); }
void BM_ClosedLoopPdD2_3s(benchmark::State& state) { RunController(state, {pneutune::PdD2Gains{}}); }

// The plant alone under the same experiment (open loop, u = 0 until the step, then 1 V): the
// floor any closed loop pays for Simulator::Advance.
void BM_ClosedLoopPlantOnly3s(benchmark::State& state) {
  const pneutune::Simulator<double> sim{pneutune::Plant<double>(pneutune::PlantParams<double>{})};
  for (auto _ : state) {
    pneutune::PlantState<double> x;
    pneutune::StepCoefficients<double> cache;
    for (int k = 0; k < 30000; ++k) sim.Advance(x, k < 10000 ? 0.0 : 1.0, 1e-4, cache);
    benchmark::DoNotOptimize(x.y);
  }
  state.SetItemsProcessed(state.iterations() * 30000LL);
}

// The shares of BM_ClosedLoopPpcSmc3s, each replayed on the signals of one recorded PPC-SMC run
// so that it does exactly the work it does inside the loop: the plant stepping the loop's own
// commands (a settling stage near rest and in stiction, dearer per step than the open-loop
// move above), the controller (pseudo-differentiator, law, inner loop with its model copy) fed
// the loop's own measurements, and the LVDT noise draws. What is left of the loop's time is
// metrics, reference and bookkeeping.
const std::vector<pneutune::TraceRow>& RecordedPpcSmcRun() {
  static const std::vector<pneutune::TraceRow> rows = [] {
    pneutune::VectorTrace trace;
    pneutune::RunClosedLoop(pneutune::PlantParams<double>{}, pneutune::PlantParams<double>{},
                            {pneutune::PpcSmcGains{}}, pneutune::Experiment{}, &trace);
    return trace.rows;
  }();
  return rows;
}

void BM_ClosedLoopPpcSmcPlantShare3s(benchmark::State& state) {
  const std::vector<pneutune::TraceRow>& rows = RecordedPpcSmcRun();
  const pneutune::Simulator<double> sim{pneutune::Plant<double>(pneutune::PlantParams<double>{})};
  const pneutune::Experiment exp;
  for (auto _ : state) {
    pneutune::PlantState<double> x;
    pneutune::StepCoefficients<double> cache;
    for (std::size_t k = 0; k + 1 < rows.size(); ++k) sim.Advance(x, rows[k].u, exp.dt, cache);
    // Same commands from the same start: the replay ends where the loop did.
    if (x.y != rows.back().y) state.SkipWithError("plant replay left the recorded run");
    benchmark::DoNotOptimize(x.y);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long long>(rows.size() - 1));
}

void BM_ClosedLoopPpcSmcControllerShare3s(benchmark::State& state) {
  const std::vector<pneutune::TraceRow>& rows = RecordedPpcSmcRun();
  const pneutune::Experiment exp;
  const pneutune::PpcSmc<double> ctrl(pneutune::PpcSmcGains{}, pneutune::PlantParams<double>{}, exp.dt,
                                      exp.step_time);
  for (auto _ : state) {
    pneutune::PpcSmcState<double> st = ctrl.Rest(0.0);
    double u_last = 0.0;
    for (const pneutune::TraceRow& row : rows) u_last = ctrl.Step(st, row.t, row.r, 0.0, 0.0, row.y_meas).u;
    // A step reference has ṙ = r̈ = 0, so these are the loop's own inputs and its last command.
    if (u_last != rows.back().u) state.SkipWithError("controller replay left the recorded run");
    benchmark::DoNotOptimize(u_last);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long long>(rows.size()));
}

void BM_ClosedLoopNoiseShare3s(benchmark::State& state) {
  const pneutune::Experiment exp;
  for (auto _ : state) {
    pneutune::GaussianNoise noise(exp.seed);
    double sum = 0.0;
    for (std::size_t k = 0; k < exp.Samples(); ++k) sum += noise.Next();
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long long>(exp.Samples()));
}

}  // namespace

BENCHMARK(BM_ClosedLoopPpcSmc3s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPiD3s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPdD2_3s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPlantOnly3s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPpcSmcPlantShare3s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPpcSmcControllerShare3s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopNoiseShare3s)->Unit(benchmark::kMillisecond);
