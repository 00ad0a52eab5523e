// SPDX-License-Identifier: MIT
// Identification generalization (issue 11 item 6): random plants around Table 2, three 3 s,
// 10 kHz PD step logs each from the independent stage (not pneutune's simulator, not its
// controller), 1 µm noise, 16-bit quantization on odd plants; fitted with the defaults from
// Table 2 (tier 2: τ_hp, τ_hn freed too). A plant counts as identified when every log's
// free-run RMS is within 1.25× the true plant's own replay RMS and σ2, T_air, K_air are within
// 2 %, Fc within 5 %, u_bias within 2 mV (generalization_cases.h).
//
// Prints one table row per plant as it finishes (τ_hp, τ_hn errors are reported, not judged) and a summary;
// counters: identified_fraction, median_s, worst_s (wall clock; cpu_s is the process CPU time of the fit,
// which is what a one-thread fit costs when the machine is shared). Select with environment variables:
//   PNEUTUNE_GEN_PLANTS   number of plants per tier (default 20)
//   PNEUTUNE_GEN_FIRST    first plant index (default 0)
//   PNEUTUNE_GEN_INDICES  comma-separated plant indices (overrides the two above)
//   PNEUTUNE_GEN_THREADS  FitOptions::num_threads per fit (default 1)
//   PNEUTUNE_GEN_OUT      file to which the rows are appended as well
// and the tier with --benchmark_filter=GeneralizationTier1 (or Tier2).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <sstream>
#include <string>
#include <vector>

#include "../identify/generalization_cases.h"
#include "pneutune/identify/fit.h"

namespace {

int EnvInt(const char* name, int fallback) {
  const char* s = std::getenv(name);
  return s != nullptr && *s != '\0' ? std::atoi(s) : fallback;
}

std::vector<int> SelectedPlants() {
  std::vector<int> ids;
  if (const char* list = std::getenv("PNEUTUNE_GEN_INDICES"); list != nullptr && *list != '\0') {
    std::stringstream ss(list);
    std::string item;
    while (std::getline(ss, item, ',')) {
      if (!item.empty()) ids.push_back(std::atoi(item.c_str()));
    }
    return ids;
  }
  const int first = EnvInt("PNEUTUNE_GEN_FIRST", 0), count = EnvInt("PNEUTUNE_GEN_PLANTS", 20);
  for (int i = first; i < first + count; ++i) ids.push_back(i);
  return ids;
}

// Prints to stdout and, if PNEUTUNE_GEN_OUT is set, appends to that file.
void Emit(const std::string& line) {
  std::fputs(line.c_str(), stdout);
  std::fflush(stdout);
  if (const char* out = std::getenv("PNEUTUNE_GEN_OUT"); out != nullptr && *out != '\0') {
    if (std::FILE* f = std::fopen(out, "a")) {
      std::fputs(line.c_str(), f);
      std::fclose(f);
    }
  }
}

std::string Format(const char* fmt, auto... args) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

double Median(std::vector<double> x) {
  if (x.empty()) return 0.0;
  std::sort(x.begin(), x.end());
  const std::size_t n = x.size();
  return n % 2 == 1 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

void RunTier(benchmark::State& state, int tier) {
  const std::vector<int> ids = SelectedPlants();
  const pneutune::FitOptions options =
      pneutune::testing::GeneralizationFitOptions(tier, std::max(1, EnvInt("PNEUTUNE_GEN_THREADS", 1)));
  std::vector<double> seconds, cpu_seconds;
  int identified = 0;
  for (auto _ : state) {
    seconds.clear();
    cpu_seconds.clear();
    identified = 0;
    Emit(Format("tier %d: %zu plants, free set %zu parameters, %d thread(s) per fit\n", tier, ids.size(),
                options.free.size(), options.num_threads));
    Emit(Format("%-6s %-4s %6s %-3s %7s %7s %7s %7s %7s %7s %8s %8s %8s  %-40s %s\n", "plant", "pass",
                "rms/x", "ok", "wall_s", "cpu_s", "sigma2%", "T_air%", "K_air%", "Fc%", "ubias_mV", "tau_hp%",
                "tau_hn%", "failed", "message"));
    for (int id : ids) {
      const pneutune::testing::GeneralizationCase c = pneutune::testing::MakeGeneralizationCase(tier, id);
      const std::vector<double> truth_rms = pneutune::testing::TruthReplayRms(c, options);
      const auto t0 = std::chrono::steady_clock::now();
      const std::clock_t c0 = std::clock();
      pneutune::FitResult r;
      std::string error;
      try {
        r = pneutune::Fit(c.logs, pneutune::PlantParams<double>{}, options);
      } catch (const std::exception& e) {
        error = e.what();
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
      seconds.push_back(wall);
      cpu_seconds.push_back(cpu);
      pneutune::testing::GeneralizationVerdict v;
      if (error.empty()) {
        v = pneutune::testing::JudgeGeneralization(c, r, truth_rms);
      } else {
        v.failed = "threw";
        r.message = error;
      }
      identified += v.pass ? 1 : 0;
      std::string message = r.message.substr(0, r.message.find('\n'));
      if (message.size() > 90) message = message.substr(0, 87) + "...";
      Emit(Format(
          "%-6s %-4s %6.2f %-3s %7.1f %7.1f %+7.2f %+7.2f %+7.2f %+7.2f %+8.2f %+8.1f %+8.1f  %-40s %s\n",
          c.Name().c_str(), v.pass ? "PASS" : "FAIL", v.worst_rms_ratio, r.ok ? "yes" : "no", wall, cpu,
          100.0 * v.sigma2_err, 100.0 * v.T_air_err, 100.0 * v.K_air_err, 100.0 * v.Fc_err,
          1e3 * v.u_bias_err, 100.0 * v.tau_hp_err, 100.0 * v.tau_hn_err,
          v.failed.empty() ? "-" : v.failed.c_str(), message.c_str()));
    }
    const double median = Median(seconds), median_cpu = Median(cpu_seconds);
    const double worst = seconds.empty() ? 0.0 : *std::max_element(seconds.begin(), seconds.end());
    const double worst_cpu =
        cpu_seconds.empty() ? 0.0 : *std::max_element(cpu_seconds.begin(), cpu_seconds.end());
    Emit(
        Format("tier %d summary: identified %d of %zu (%.0f %%), wall time median %.1f s, worst %.1f s; "
               "CPU time median %.1f s, worst %.1f s\n",
               tier, identified, ids.size(),
               ids.empty() ? 0.0 : 100.0 * identified / static_cast<double>(ids.size()), median, worst,
               median_cpu, worst_cpu));
    state.counters["plants"] = static_cast<double>(ids.size());
    state.counters["identified"] = identified;
    state.counters["identified_fraction"] = ids.empty() ? 0.0 : identified / static_cast<double>(ids.size());
    state.counters["median_s"] = median;
    state.counters["worst_s"] = worst;
    state.counters["median_cpu_s"] = median_cpu;
  }
}

void BM_GeneralizationTier1(benchmark::State& state) { RunTier(state, 1); }
void BM_GeneralizationTier2(benchmark::State& state) { RunTier(state, 2); }

}  // namespace

BENCHMARK(BM_GeneralizationTier1)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_GeneralizationTier2)->Iterations(1)->Unit(benchmark::kSecond);
