// SPDX-License-Identifier: MIT
// A subset of the generalization benchmark (tests/bench/generalization_bench.cpp) as a test:
// two tier-1 plants — every default-free parameter drawn away from Table 2, logs from the
// independent stage under a PD on the noisy measurement — fitted with the defaults from Table 2
// and held to the benchmark's criteria (generalization_cases.h): every log's free-run RMS within
// 1.25× the true plant's own replay RMS, σ2, T_air, K_air within 2 %, Fc within 5 %, u_bias
// within 2 mV. Plants 4 (plain sensor) and 7 (16-bit sensor) are two of the fastest in the
// benchmark's baseline (11–13 s of CPU each), both identified there.

#include <gtest/gtest.h>

#include <cstdio>

#include "generalization_cases.h"
#include "pneutune/identify/fit.h"

namespace pneutune::testing {
namespace {

class Generalization : public ::testing::TestWithParam<int> {};

TEST_P(Generalization, Tier1PlantIdentifiedFromTable2) {
  const GeneralizationCase c = MakeGeneralizationCase(1, GetParam());
  const FitOptions options = GeneralizationFitOptions(1);
  const std::vector<double> truth_rms = TruthReplayRms(c, options);
  // The truth replays its own logs at the sensor floor: 1 µm of noise (the RMS of 30,001 samples
  // has a standard error of 0.4 %), with LSB/√12 = 0.22 µm in quadrature on quantized plants
  // (1.024 µm), the two simulators' difference (nm) adding nothing visible; bounds ±3 %.
  for (double rms : truth_rms) {
    EXPECT_GT(rms, 0.97e-6);
    EXPECT_LT(rms, 1.055e-6);
  }
  const FitResult r = Fit(c.logs, PlantParams<double>{}, options);
  const GeneralizationVerdict v = JudgeGeneralization(c, r, truth_rms);
  std::printf(
      "%s: truth replay rms %.3f/%.3f/%.3f um, worst rms ratio %.3f, sigma2 %+.2f %%, T_air %+.2f %%, "
      "K_air %+.2f %%, Fc %+.2f %%, u_bias %+.2f mV; ok %d: %s\n",
      c.Name().c_str(), 1e6 * truth_rms[0], 1e6 * truth_rms[1], 1e6 * truth_rms[2], v.worst_rms_ratio,
      100 * v.sigma2_err, 100 * v.T_air_err, 100 * v.K_air_err, 100 * v.Fc_err, 1e3 * v.u_bias_err, r.ok,
      r.message.c_str());
  EXPECT_TRUE(r.ok) << r.message;
  EXPECT_TRUE(v.pass) << v.failed;
}

INSTANTIATE_TEST_SUITE_P(Plants, Generalization, ::testing::Values(4, 7));

}  // namespace
}  // namespace pneutune::testing
