// SPDX-License-Identifier: MIT
// Tuning throughput (issue 5): one objective evaluation (the default ±1/±3 mm scenarios on the
// default 3 s experiment) on 1 and 2 threads, and whole tuning runs with the fast and default
// budgets. Rates are reported as counters "evals/s". Run e.g.
//   pneutune_bench --benchmark_filter=Tune
// (the whole-run benchmarks take ~30 s and ~60 s each). The *_early_stop variants run the same
// tuning with ObjectiveOptions::early_stop on and report the share of evaluations stopped early
// ("early_share") and the fraction of closed-loop samples they saved ("samples_saved"); their time
// against the plain run's is what the early stop buys.

#include <benchmark/benchmark.h>

#include "pneutune/tune/closed_loop_objective.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/tuner.h"

namespace {

using namespace pneutune;
using namespace pneutune::tune;

ControllerSpec Start() { return DefaultSpec("ppc-smc"); }

void BM_TuneEvaluation(benchmark::State& state) {
  const PlantParams<double> plant;
  const ScenarioSet set = MakeScenarios(plant, ScenarioOptions{});
  const ControllerSpec base = Start();
  DecisionOptions dopt;
  dopt.step_pos_max = set.StepPosMax();
  dopt.step_neg_max = set.StepNegMax();
  const DecisionSpace space = DecisionSpace::Make("ppc-smc", NumericGains(base), dopt);
  const Experiment x;
  ThreadPool pool(static_cast<std::size_t>(state.range(0)));
  const ClosedLoopObjective obj(space, base, set, ClosedLoopRunner(set, plant, x), ObjectiveOptions{},
                                x.duration, &pool);
  const std::vector<double> u = space.Encode(NumericGains(base));
  for (auto _ : state) benchmark::DoNotOptimize(obj(u).cost);
  state.counters["evals/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["runs/s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * set.scenarios.size()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_TuneEvaluation)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_TuneRun(benchmark::State& state, const char* budget, bool early_stop) {
  const PlantParams<double> plant;
  TuneOptions o;
  o.base = Start();
  o.objective.early_stop = early_stop;
  const Budget b = BudgetPreset(budget);
  o.optimizer.global_evals = b.global_evals;
  o.optimizer.local_evals = b.local_evals;
  o.threads = static_cast<std::size_t>(state.range(0));
  std::size_t evals = 0;
  double ratio = 0, stopped = 0, saved = 0, best = 0;
  for (auto _ : state) {
    const TuneResult r = Tune(plant, plant, o);
    evals += r.optimization.evaluations;
    stopped += static_cast<double>(r.optimization.early_stops);
    saved += r.optimization.work_saved_fraction;
    best = r.best_detail.eval.cost;
    ratio = r.best_detail.metrics[0].itae_m_s2 / r.start_detail.metrics[0].itae_m_s2;
  }
  state.counters["evals"] = static_cast<double>(evals) / static_cast<double>(state.iterations());
  state.counters["evals/s"] = benchmark::Counter(static_cast<double>(evals), benchmark::Counter::kIsRate);
  state.counters["itae_ratio_1mm"] = ratio;  // tuned / Table 2 on the default experiment
  state.counters["best_cost"] = best;        // to compare the runs with and without early stop
  state.counters["early_share"] = evals > 0 ? stopped / static_cast<double>(evals) : 0.0;
  state.counters["samples_saved"] = saved / static_cast<double>(state.iterations());
}
BENCHMARK_CAPTURE(BM_TuneRun, fast, "fast", false)
    ->Arg(2)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_TuneRun, fast_early_stop, "fast", true)
    ->Arg(2)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_TuneRun, default, "default", false)
    ->Arg(2)
    ->Arg(1)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_TuneRun, default_early_stop, "default", true)
    ->Arg(2)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kSecond);

}  // namespace
