// SPDX-License-Identifier: MIT
// Acceptance figure of issue 5 on the default experiment (its own file: the one realistic run of
// the tune tests, ~10-20 s on 2 cores).

#include <gtest/gtest.h>

#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/tuner.h"

namespace pneutune::tune {
namespace {

// Acceptance (issue 5): on Table 2 and the default experiment (+1 mm at 1 s, 3 s, 1 µm noise),
// the tuned PPC-SMC reaches ITAE <= 0.5x that of the Table 2 gains (b0 = 20 reading), with the
// envelope held (|u| <= 5 V holds by the DAC clip). A reduced budget (300 + 100 evaluations,
// ~10-20 s on 2 cores).
TEST(TunerAcceptanceTest, TunedPpcSmcHalvesTable2Itae) {
  const PlantParams<double> plant;
  TuneOptions o;
  o.base = DefaultSpec("ppc-smc");  // Table 2 with the working SI reading b0 = 20
  o.optimizer.global_evals = 300;
  o.optimizer.local_evals = 100;
  const TuneResult r = Tune(plant, plant, o);
  ASSERT_TRUE(r.optimization.feasible);
  // Scenario 0 is +1 mm with noise seed 1: exactly the default experiment.
  ASSERT_EQ(r.scenarios.scenarios[0].step, 1e-3);
  ASSERT_EQ(r.scenarios.scenarios[0].noise_seed, 1u);
  const Metrics& tuned = r.best_detail.metrics[0];
  const Metrics& table2 = r.start_detail.metrics[0];
  EXPECT_LE(tuned.itae_m_s2, 0.5 * table2.itae_m_s2);
  for (const Metrics& m : r.best_detail.metrics) {
    EXPECT_FALSE(m.envelope_violated);
    EXPECT_FALSE(m.diverged);
  }
}

}  // namespace
}  // namespace pneutune::tune
