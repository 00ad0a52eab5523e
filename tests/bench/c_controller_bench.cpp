// SPDX-License-Identifier: MIT
// Time per step of the exported C controller (docs/deployment.md, "Deploying to the DSP"): the files that
// `export --c-source` writes for the shipped gains with the Table 2 model copy (built by
// tests/CMakeLists.txt), fed the inputs of one recorded C++ closed loop on the Table 2 plant (+1 mm
// step at 1 s, 1 µm RMS LVDT noise, 30,001 samples: 1 s at rest, the step, 2 s settling), so that it
// does exactly the work it does in the loop. Goal for PPC-SMC in double: ≤ 0.5 µs per step.
// items/s = steps/s. The C++ controller's share of the same loop: BM_ClosedLoopPpcSmcControllerShare3s.

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "c_cases.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/params_json.h"
#include "pneutune/sim/closed_loop.h"
#include "pneutune/sim/experiment.h"

namespace {

struct Input {
  double t, r, rd, rdd, y;
};

std::vector<Input> RecordedInputs(const char* gains) {
  const std::string data = std::string(PNEUTUNE_SOURCE_DIR) + "/data/";
  const pneutune::PlantParams<double> plant =
      pneutune::ReadPlantFile(data + "plants/paper-table2.json").params;
  const pneutune::ControllerSpec spec = pneutune::ReadGainsFile(data + "gains/" + gains).spec;
  const pneutune::Experiment exp;
  pneutune::VectorTrace trace;
  pneutune::RunClosedLoop(plant, plant, spec, exp, &trace);
  const pneutune::Reference ref(exp);
  std::vector<Input> in;
  for (const pneutune::TraceRow& row : trace.rows) {
    const pneutune::ReferenceValue rv = ref.At(row.t);
    in.push_back({row.t, rv.r, rv.rd, rv.rdd, row.y_meas});
  }
  return in;
}

void RunSteps(benchmark::State& state, pneutune::dsp_test::CController c, const char* gains) {
  const std::vector<Input> in = RecordedInputs(gains);
  for (auto _ : state) {
    c.Reset(in.front().r);
    double sum = 0.0;
    for (const Input& x : in) sum += c.Step(x.t, x.r, x.rd, x.rdd, x.y);
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long long>(in.size()));
  // Seconds per step (rate inverted), printed in the unit of the time columns.
  state.counters["per_step"] = benchmark::Counter(static_cast<double>(state.iterations() * in.size()),
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_CControllerStepPpcSmc(benchmark::State& s) {
  RunSteps(s, PNEUTUNE_DSP_CONTROLLER(dsp_ppc_d), "default-ppc-smc.json");
}
void BM_CControllerStepPpcSmcFloat(benchmark::State& s) {
  RunSteps(s, PNEUTUNE_DSP_CONTROLLER(dsp_ppc_f), "default-ppc-smc.json");
}
void BM_CControllerStepPiD(benchmark::State& s) {
  RunSteps(s, PNEUTUNE_DSP_CONTROLLER(dsp_pid_d), "start-pi-d.json");
}
void BM_CControllerStepPdD2(benchmark::State& s) {
  RunSteps(s, PNEUTUNE_DSP_CONTROLLER(dsp_pdd2_d), "start-pdd2.json");
}

}  // namespace

BENCHMARK(BM_CControllerStepPpcSmc)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CControllerStepPpcSmcFloat)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CControllerStepPiD)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CControllerStepPdD2)->Unit(benchmark::kMillisecond);
