// Closed-loop speed: one 3 s run at 10 kHz (30,001 samples) of each controller on the Table 2
// plant with 1 µm RMS LVDT noise, no trace — what the tuner pays per scenario evaluation.
// Target for PPC-SMC: ≤ 5 ms per run. items/s = samples/s.

#include <benchmark/benchmark.h>

#include "pneutune/control/gains.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/closed_loop.h"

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

}  // namespace

BENCHMARK(BM_ClosedLoopPpcSmc3s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPiD3s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPdD2_3s)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClosedLoopPlantOnly3s)->Unit(benchmark::kMillisecond);
