// SPDX-License-Identifier: MIT
// Open-loop replay speed: one 3 s log at 10 kHz (30,000 samples) through Simulator::Replay on the
// Table 2 plant, with double (tuning, replay) and with ceres::Jet (identification).
// items/s = samples/s; the ns_per_sample counter is 1e9 / items_per_second. Standalone:
// g++ -O2 -std=c++20 -Iinclude -I/usr/include/eigen3 tests/bench/replay_bench.cpp
//     -lbenchmark_main -lbenchmark -lpthread

#include <benchmark/benchmark.h>
#include <ceres/jet.h>

#include <cstddef>
#include <vector>

#include "pneutune/model/plant.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/simulator.h"

namespace {

constexpr double kDt = 1e-4;             // 10 kHz log
constexpr std::size_t kSamples = 30000;  // 3 s

struct CommandLog {
  std::vector<double> t, u;
};

// u = +1 V on [0, 1) s, −1 V on [1, 2) s, 0 V after: accelerates, reverses, stops.
const CommandLog& StepLog() {
  static const CommandLog log = [] {
    CommandLog l;
    l.t.resize(kSamples);
    l.u.resize(kSamples);
    for (std::size_t k = 0; k < kSamples; ++k) {
      l.t[k] = static_cast<double>(k) * kDt;
      l.u[k] = k < 10000 ? 1.0 : (k < 20000 ? -1.0 : 0.0);
    }
    return l;
  }();
  return log;
}

template <typename T>
void RunReplay(benchmark::State& state, const pneutune::PlantParams<T>& params) {
  const pneutune::Plant<T> plant(params);
  const pneutune::Simulator<T> sim(plant, pneutune::SimOptions{});
  const CommandLog& log = StepLog();
  std::vector<T> y(kSamples);
  for (auto _ : state) {
    const pneutune::SimStatus status =
        sim.Replay(pneutune::PlantState<T>{}, log.t, log.u,
                   [&](std::size_t k, const pneutune::PlantState<T>& x) { y[k] = x.y; });
    if (!status.ok) state.SkipWithError(status.message.c_str());
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(kSamples));
  state.counters["ns_per_sample"] =
      benchmark::Counter(static_cast<double>(kSamples),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["y_end_mm"] = 1e3 * pneutune::ValueOf(y.back());
}

void BM_Replay_double(benchmark::State& state) { RunReplay(state, pneutune::PlantParams<double>{}); }

// The identification case: a Jet with 14 derivative slots, the default free set (sigma0, sigma2,
// Fc, Fs, vs, T_air, K_air, u_bias) seeded as the first 8 of them.
void BM_Replay_Jet14(benchmark::State& state) {
  using Jet = ceres::Jet<double, 14>;
  pneutune::PlantParams<Jet> p = pneutune::CastParams<Jet>(pneutune::PlantParams<double>{});
  const char* free_keys[] = {"sigma0", "sigma2", "Fc", "Fs", "vs", "T_air", "K_air", "u_bias"};
  int slot = 0;
  for (const char* key : free_keys)
    pneutune::PlantParamRef(p, pneutune::PlantParamIndex(key)).v[slot++] = 1.0;
  RunReplay(state, p);
}

BENCHMARK(BM_Replay_double)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Replay_Jet14)->Unit(benchmark::kMillisecond);

}  // namespace

// main() comes from benchmark::benchmark_main (one executable for all benchmarks).
