// SPDX-License-Identifier: MIT
// PDD2 on the linear mass-spring-damper model (the Ishii et al. baseline): the pole-placement
// design, stability of the starting gains on the Table 2 plant, and the Coulomb-friction
// steady-state error a controller without integral action must show.

#include "pneutune/control/pdd2.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "pneutune/io/gains_json.h"
#include "pneutune/sim/closed_loop.h"

namespace pneutune {
namespace {

ControllerSpec Start() {
  return ReadGainsFile(std::string(PNEUTUNE_SOURCE_DIR) + "/data/gains/start-pdd2.json").spec;
}

TEST(PdD2, PolePlacementGivesATriplePole) {
  const PlantParams<double> p;
  const double w = 30.0;
  const PdD2Gains g = PdD2PolePlacement(p, 218.0, w);
  // T_air·s³ + (1 + a·T_air + b·Kdd)s² + (a + b·Kd)s + b·Kp evaluated at s = −ω and its first
  // two derivatives vanish for a triple root.
  const double a = 218.0 / 15.0, b = 4 * 198e-6 * 4.2e4 / 15.0, ta = 0.08;
  const double c3 = ta, c2 = 1 + a * ta + b * g.Kdd, c1 = a + b * g.Kd, c0 = b * g.Kp;
  const double s = -w;
  EXPECT_NEAR(((c3 * s + c2) * s + c1) * s + c0, 0.0, 1e-9 * c0);
  EXPECT_NEAR((3 * c3 * s + 2 * c2) * s + c1, 0.0, 1e-9 * c1);
  EXPECT_NEAR(6 * c3 * s + 2 * c2, 0.0, 1e-9 * c2);
  // The shipped starting gains are this design rounded to 3–4 digits.
  const PdD2Gains start = std::get<PdD2Gains>(Start().gains);
  EXPECT_NEAR(start.Kp, g.Kp, 1e-3 * g.Kp);
  EXPECT_NEAR(start.Kd, g.Kd, 1e-3 * g.Kd);
  EXPECT_NEAR(start.Kdd, g.Kdd, 1e-2 * g.Kdd);
}

TEST(PdD2, StartGainsAreStableOnTable2) {
  for (double step : {1e-3, -1e-3, 5e-3, -8e-3}) {
    Experiment x;
    x.step = step;
    const ClosedLoopResult r = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{}, Start(), x);
    EXPECT_FALSE(r.diverged) << r.message;
    EXPECT_TRUE(r.metrics.settled) << step;
    // No integral action: the stage sticks once Kp·|e| no longer beats the breakaway force,
    // |e| ≤ Fs/(4·S_d·K_air·Kp) = 0.41/(33.26·974) = 12.7 µm (the bristles take part of the
    // force, so it can stop earlier). 1 µm of noise on top.
    const double e_max = 0.41 / (4 * 198e-6 * 4.2e4 * 974.0);
    EXPECT_LT(r.metrics.steady_state_error_m, e_max + 1e-6) << step;
    EXPECT_GT(r.metrics.steady_state_error_m, 1e-6) << step;  // and there is one
  }
}

TEST(PdD2, ClipsToTheDacRange) {
  const PlantParams<double> p;
  const PdD2<double> c(std::get<PdD2Gains>(Start().gains), p, 1e-4);
  auto s = c.Rest(0.0);
  const ControllerOutput<double> out = c.Step(s, 0.0, 0.1, 0.0, 0.0, 0.0);  // 0.1 m error → 97 V
  EXPECT_TRUE(out.saturated);
  EXPECT_EQ(out.u, 5.0);
  const ControllerOutput<double> nan_out = c.Step(s, 0.0, std::nan(""), 0.0, 0.0, 0.0);
  EXPECT_EQ(nan_out.u, -5.0);  // a NaN demand is clipped, never passed on
}

}  // namespace
}  // namespace pneutune
