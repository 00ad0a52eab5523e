// SPDX-License-Identifier: MIT
// Do the fit's 95 % intervals mean what they say? One synthetic plant (the golden truth, every
// default-free parameter 20–40 % from Table 2), two closed-loop step logs (+3 mm, −2 mm, 2 s at
// 10 kHz, 1 µm noise) per noise seed, fitted with the defaults from Table 2; over the seeds,
// the fraction of 95 % intervals that contain the truth, per parameter of the default free set.
// For calibrated intervals it is 95 % up to the binomial spread (±3.4 % at 40 seeds); the
// identification issue asks 90–99 %.
//   PNEUTUNE_COVERAGE_SEEDS    number of seeds (default 40)
//   PNEUTUNE_COVERAGE_TIGHTEN  continuity tightening factor after the fit, as `fit --tighten`
//                              (default 0: none)
// Counters: coverage_<key> per parameter, coverage_all (all eight at once), verdict_ok_fraction.

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "../identify/synthetic_logs.h"
#include "pneutune/identify/continuity_tightening.h"
#include "pneutune/identify/fit.h"

namespace {

void BM_IntervalCoverage(benchmark::State& state) {
  const char* env = std::getenv("PNEUTUNE_COVERAGE_SEEDS");
  const int seeds = env != nullptr ? std::max(1, std::atoi(env)) : 40;
  const char* tighten_env = std::getenv("PNEUTUNE_COVERAGE_TIGHTEN");
  const double tighten = tighten_env != nullptr ? std::atof(tighten_env) : 0.0;
  const pneutune::PlantParams<double> truth = pneutune::testing::GoldenTruth();
  std::map<std::string, int> hit;
  int all = 0, ok = 0, n = 0;
  for (auto _ : state) {
    for (int seed = 1; seed <= seeds; ++seed) {
      std::vector<pneutune::LogData> logs = {
          pneutune::testing::ClosedLoopLog(truth, 3e-3, 2.0, 1e-4, 1e-6, 1000 + 2 * seed),
          pneutune::testing::ClosedLoopLog(truth, -2e-3, 2.0, 1e-4, 1e-6, 1001 + 2 * seed)};
      pneutune::FitOptions o;
      o.num_threads = 2;
      const pneutune::FitResult r =
          pneutune::TightenContinuity(logs, pneutune::Fit(logs, pneutune::PlantParams<double>{}, o), tighten);
      ++n;
      if (r.verdict == pneutune::FitVerdict::kOk) ++ok;
      bool every = true;
      std::string row = "seed " + std::to_string(seed) + ":";
      for (const auto& e : r.estimates) {
        const double t = pneutune::FreeKeyValue(truth, e.key);
        const bool in = std::isfinite(e.ci_lower) && e.ci_lower <= t && t <= e.ci_upper;
        hit[e.key] += in ? 1 : 0;
        every = every && in;
        row += " " + e.key + (in ? "+" : "-");
      }
      all += every ? 1 : 0;
      std::printf("%s  verdict %s\n", row.c_str(), pneutune::VerdictName(r.verdict));
      std::fflush(stdout);
    }
  }
  for (const auto& [k, h] : hit) state.counters["coverage_" + k] = static_cast<double>(h) / n;
  state.counters["coverage_all"] = static_cast<double>(all) / n;
  state.counters["verdict_ok_fraction"] = static_cast<double>(ok) / n;
}

}  // namespace

BENCHMARK(BM_IntervalCoverage)->Unit(benchmark::kSecond)->Iterations(1);
