// SPDX-License-Identifier: MIT
// The one plant-validity check: what it accepts (Table 2, Fc = 0, an ideal valve) and that each
// impossible parameter is reported by its plant-file key, the first one only.

#include "pneutune/model/plant_validity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace pneutune {
namespace {

TEST(PlantValidity, Table2AndItsLimitCasesAreValid) {
  PlantParams<double> p;
  EXPECT_TRUE(CheckPlant(p).ok()) << CheckPlant(p).key;
  p.friction.Fc = 0.0;  // no Coulomb level: g = Fs·exp(...) still positive
  EXPECT_TRUE(CheckPlant(p).ok()) << CheckPlant(p).key;
  p.valve.T_air = 0.0;  // an ideal valve
  p.stage.k = 0.0;      // no spring
  p.friction.sigma1 = 0.0;
  p.friction.sigma2 = 0.0;
  EXPECT_TRUE(CheckPlant(p).ok()) << CheckPlant(p).key;
  // The plausibility limits' edges: the null at a DAC limit, the full pressure span.
  p.valve.u_bias = -5.0;
  EXPECT_TRUE(CheckPlant(p).ok()) << CheckPlant(p).key;
  p.valve.u_bias = 0.0;
  p.valve.K_air = kMaxPressureSpan / 5.0;
  EXPECT_TRUE(CheckPlant(p).ok()) << CheckPlant(p).key;
}

TEST(PlantValidity, EachImpossibleParameterIsNamed) {
  struct Case {
    std::string key, expected;
    std::function<void(PlantParams<double>&)> spoil;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Case> cases = {
      {"stage.m", "a number > 0", [](auto& p) { p.stage.m = 0.0; }},
      {"stage.S_d", "a number > 0", [](auto& p) { p.stage.S_d = -1e-4; }},
      {"stage.k", "a number >= 0", [](auto& p) { p.stage.k = -1.0; }},
      {"valve.T_air", "a finite number", [nan](auto& p) { p.valve.T_air = nan; }},
      {"valve.K_air", "a number > 0", [](auto& p) { p.valve.K_air = 0.0; }},
      {"valve.u_bias", "a finite number", [](auto& p) { p.valve.u_bias = INFINITY; }},
      {"valve.u_max", "a number > u_min (5)", [](auto& p) { p.valve.u_min = 5.0; }},
      {"valve.u_bias",
       "a number in [-u_max, -u_min] = [-5, 5] V (the valve's null, u = -u_bias, must be a command the DAC "
       "can give)",
       [](auto& p) { p.valve.u_bias = 100.0; }},
      {"valve.K_air",
       "a number <= 3200000 Pa/V (K_air·5 V at the full command must stay within 1.6e+07 Pa, 10 times a "
       "pneumatic supply pressure)",
       [](auto& p) { p.valve.K_air = 1e300; }},
      {"valve.K_air",
       "a number <= 1600000 Pa/V (K_air·10 V at the full command must stay within 1.6e+07 Pa, 10 times a "
       "pneumatic supply pressure)",
       [](auto& p) {
         p.valve.K_air = 2e6;  // plausible for ±5 V, not for a bias that makes u_eff reach 10 V
         p.valve.u_bias = 5.0;
       }},
      {"friction.sigma0", "a number > 0", [](auto& p) { p.friction.sigma0 = 0.0; }},
      {"friction.sigma2", "a number >= 0", [](auto& p) { p.friction.sigma2 = -1.0; }},
      {"friction.Fc", "a number >= 0", [](auto& p) { p.friction.Fc = -0.1; }},
      {"friction.Fs", "a number >= Fc (2)", [](auto& p) { p.friction.Fc = 2.0; }},
      {"friction.n", "a number > 0", [](auto& p) { p.friction.n = 0.0; }},
      {"friction.T", "a number >= 0", [](auto& p) { p.friction.T_inertia = -0.5; }},
      {"friction.tau_h0", "a number > 0", [](auto& p) { p.friction.tau_h0 = 0.0; }},
      {"friction.v_zero", "a number > 0", [](auto& p) { p.friction.v_zero = 0.0; }},
  };
  for (const Case& c : cases) {
    PlantParams<double> p;
    c.spoil(p);
    const PlantProblem problem = CheckPlant(p);
    EXPECT_EQ(problem.key, c.key);
    EXPECT_EQ(problem.expected, c.expected) << c.key;
  }
}

TEST(PlantValidity, TheFirstProblemIsReported) {
  PlantParams<double> p;
  p.friction.sigma0 = -1.0;
  p.stage.m = std::numeric_limits<double>::quiet_NaN();
  const PlantProblem problem = CheckPlant(p);
  EXPECT_EQ(problem.key, "stage.m");
  EXPECT_EQ(problem.expected, "a finite number");  // not also "a number > 0"
  EXPECT_TRUE(std::isnan(problem.got));
}

}  // namespace
}  // namespace pneutune
