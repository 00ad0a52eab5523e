// SPDX-License-Identifier: MIT
// A stand-in for `pneutune-tune simulate … --as-log` that needs only the closed-loop parts of the
// core library (models, controllers, experiment, metrics, the plant and gains readers, the CSV
// writer), so that it builds with clang and libc++ where Ceres and NLopt, built against
// libstdc++, cannot follow. It accepts exactly the flags data/logs/regenerate.cmake passes and
// writes the log as the real command does (t, r, u, y with the measured y, std::to_chars), so
// regenerate.cmake and tests/cli/data_logs_reproducible.cmake run with it as TUNE unchanged.
//   simulate_as_log simulate --plant P --model M --gains G --step S --noise N --quantization Q
//                   --seed K --as-log --quiet --out F
// Exit status: 0 written, 1 the run diverged, 2 bad arguments or input files.

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "pneutune/io/csv_writer.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/params_json.h"
#include "pneutune/sim/closed_loop.h"

namespace {

class LogTrace : public pneutune::TraceSink {
 public:
  explicit LogTrace(const std::string& path) : csv_(path, {"t", "r", "u", "y"}) {}
  void Add(const pneutune::TraceRow& x) override { csv_.Row({x.t, x.r, x.u, x.y_meas}); }
  void Commit() { csv_.Commit(); }

 private:
  pneutune::CsvWriter csv_;
};

double Number(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE) {
    throw std::runtime_error(flag + ": expected a number, got '" + text + "'");
  }
  return x;
}

int Run(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) != "simulate") throw std::runtime_error("expected 'simulate' first");
  std::map<std::string, std::string> v;
  bool as_log = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--as-log") {
      as_log = true;
    } else if (a == "--quiet") {
    } else if ((a == "--plant" || a == "--model" || a == "--gains" || a == "--step" || a == "--noise" ||
                a == "--quantization" || a == "--seed" || a == "--out") &&
               i + 1 < argc) {
      v[a] = argv[++i];
    } else {
      throw std::runtime_error("unsupported argument '" + a + "'");
    }
  }
  for (const char* required : {"--plant", "--gains", "--out"}) {
    if (!v.count(required)) throw std::runtime_error(std::string("missing ") + required);
  }
  if (!as_log) throw std::runtime_error("only --as-log output is supported");
  const pneutune::PlantFile plant = pneutune::ReadPlantFile(v["--plant"]);
  const pneutune::PlantFile model = v.count("--model") ? pneutune::ReadPlantFile(v["--model"]) : plant;
  const pneutune::GainsFile gains = pneutune::ReadGainsFile(v["--gains"]);
  pneutune::Experiment x;
  if (v.count("--step")) x.step = Number("--step", v["--step"]);
  if (v.count("--noise")) x.lvdt_noise_rms = Number("--noise", v["--noise"]);
  if (v.count("--quantization")) x.lvdt_quantization = Number("--quantization", v["--quantization"]);
  if (v.count("--seed")) {
    char* end = nullptr;
    x.seed = std::strtoull(v["--seed"].c_str(), &end, 10);
    if (*end != '\0') throw std::runtime_error("--seed: expected an integer, got '" + v["--seed"] + "'");
  }
  LogTrace trace(v["--out"]);
  const pneutune::ClosedLoopResult res =
      pneutune::RunClosedLoop(plant.params, model.params, gains.spec, x, &trace);
  trace.Commit();
  if (res.diverged) {
    std::fprintf(stderr, "simulate_as_log: diverged: %s\n", res.message.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "simulate_as_log: %s\n", e.what());
    return 2;
  }
}
