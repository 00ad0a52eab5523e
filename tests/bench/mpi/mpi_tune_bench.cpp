// SPDX-License-Identifier: MIT
// MPI tuning throughput: one PPC-SMC evaluation (the default ±1/±3 mm scenarios on the default
// 3 s experiment) spread over the ranks, and the cost of one round alone (broadcast of the gains +
// gather of the metrics records, with scenario runs that do nothing) for 4 and for 204 scenarios
// (--robust fit with 50 plants: 51 plants × 4 steps). Run under the launcher; rank 0 runs the
// benchmarks, the other ranks serve its rounds:
//   mpirun -np 1 pneutune_mpi_bench        mpirun -np 2 pneutune_mpi_bench
// Threads per rank: PNEUTUNE_BENCH_THREADS (default 1), so -np 2 uses two cores as 2 threads do.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "pneutune/tune/closed_loop_objective.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/mpi_evaluator.h"
#include "pneutune/tune/mpi_session.h"

namespace {

using namespace pneutune;
using namespace pneutune::tune;

MpiScenarioDispatch* g_dispatch = nullptr;  // the phase's dispatch (rank 0)
ControllerSpec g_spec;

void BM_MpiEvaluation(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(g_dispatch->Run(g_spec).size());
  state.counters["ranks"] = g_dispatch->world().size;
  state.counters["evals/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MpiEvaluation)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_MpiRound(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(g_dispatch->Run(g_spec).size());
  state.counters["ranks"] = g_dispatch->world().size;
}
BENCHMARK(BM_MpiRound)->Name("BM_MpiRound/4")->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpiRound)->Name("BM_MpiRound/204")->UseRealTime()->Unit(benchmark::kMicrosecond);

Metrics Nothing(const ControllerSpec&, const Scenario&, const EarlyStop&) { return Metrics{}; }

// One phase: every rank builds the same dispatch; rank 0 runs the benchmarks matching `filter`.
// (Google Benchmark's default reporter does not survive a second run: one explicit reporter.)
void Phase(const MpiWorld& w, const ScenarioSet& set, const ScenarioRunner& runner, ThreadPool& pool,
           benchmark::BenchmarkReporter& reporter, const std::string& filter) {
  MpiScenarioDispatch dispatch(w, g_spec, set, runner, &pool);
  if (w.root()) {
    g_dispatch = &dispatch;
    benchmark::RunSpecifiedBenchmarks(&reporter, filter);
    dispatch.Finish();
    g_dispatch = nullptr;
  } else {
    dispatch.Serve();
  }
  // Per rank (the machine may be shared: CPU time is what the rank itself needed).
  const MpiRoundStats& st = dispatch.stats();
  const double n = st.rounds > 0 ? static_cast<double>(st.rounds) : 1.0;
  std::fprintf(stderr,
               "%s rank %d/%d: %zu rounds, %zu scenarios each; per round: compute %.3f ms wall, %.3f ms CPU; "
               "broadcast + gather %.3f ms wall\n",
               filter.c_str(), w.rank, w.size, st.rounds,
               MpiScenarioDispatch::ScenariosOf(set.scenarios.size(), w.rank, w.size).size(),
               1e3 * st.compute_s / n, 1e3 * st.compute_cpu_s / n, 1e3 * st.communicate_s / n);
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession session;
  const MpiWorld w = session.world();
  benchmark::Initialize(&argc, argv);
  const char* t = std::getenv("PNEUTUNE_BENCH_THREADS");
  ThreadPool pool(t ? static_cast<std::size_t>(std::atoi(t)) : 1);
  g_spec = DefaultSpec("ppc-smc");
  const PlantParams<double> plant;
  const ScenarioSet four = MakeScenarios(plant, ScenarioOptions{});
  const Experiment x;
  benchmark::ConsoleReporter reporter;
  Phase(w, four, ClosedLoopRunner(four, plant, x), pool, reporter, "^BM_MpiEvaluation/");
  Phase(w, four, Nothing, pool, reporter, "^BM_MpiRound/4/");
  ScenarioOptions robust;
  robust.variation = ParseVariation("box:20x50");
  const ScenarioSet many = MakeScenarios(plant, robust);
  Phase(w, many, Nothing, pool, reporter, "^BM_MpiRound/204/");
  benchmark::Shutdown();
  return 0;
}
