// SPDX-License-Identifier: MIT
// ReadLogCsv throughput on a 60 s, 10 kHz log (600,000 rows of t,u,y as a DSP writes them).
// The file is generated once in the temp directory.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "pneutune/io/log_csv.h"

namespace {

const std::string& LogFile() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() /
                           ("pneutune_log_csv_bench_" + std::to_string(::getpid()) + ".csv"))
                              .string();
    std::FILE* f = std::fopen(p.c_str(), "wb");
    std::fputs("t,u,y\n", f);
    for (int k = 0; k < 600000; ++k) {
      const double t = k * 1e-4;
      const double u = (k / 10000) % 2 ? -0.5 : 0.5;  // 1 s steps
      std::fprintf(f, "%.4f,%.6f,%.9f\n", t, u, 1e-3 * std::sin(t));
    }
    std::fclose(f);
    std::atexit([] { std::filesystem::remove(LogFile()); });
    return p;
  }();
  return path;
}

void BM_ReadLogCsv(benchmark::State& state) {
  const std::string& path = LogFile();
  std::size_t rows = 0;
  for (auto _ : state) {
    const pneutune::LogData log = pneutune::ReadLogCsv(path);
    rows += log.size();
    benchmark::DoNotOptimize(log.y.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(rows));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(std::filesystem::file_size(path)));
}
BENCHMARK(BM_ReadLogCsv)->Unit(benchmark::kMillisecond);

}  // namespace
