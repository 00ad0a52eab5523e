// SPDX-License-Identifier: MIT
// The decision-variable map: bounds, log scaling, and the structural constraints of PPC-SMC
// (0 < g_s < g_d, p_inf < p0, the step inside the envelope, σ in (0, 1)) hold at every point
// of the unit box, including its corners.

#include "pneutune/tune/decision_vars.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pneutune/io/error.h"
#include "pneutune/tune/scenarios.h"

namespace pneutune::tune {
namespace {

GainMap Table2() {
  return {{"K", 20},       {"g_s", 99},   {"g_d", 100},     {"T_LPF", 0.01},  {"p0", 0.02},
          {"p_inf", 0.01}, {"lambda", 1}, {"sigma_L", 0.6}, {"sigma_R", 0.6}, {"rdd_max", 5},
          {"f_s", 218},    {"b0", 20},    {"h_d", 100}};
}

TEST(DecisionVarsTest, ParseBound) {
  const Bound b = ParseBound("K=1:100");
  EXPECT_EQ(b.name, "K");
  EXPECT_EQ(b.lower, 1.0);
  EXPECT_EQ(b.upper, 100.0);
  EXPECT_EQ(ParseBound("p0=-1e-3:2.5e-2").lower, -1e-3);
  for (const char* bad : {"K", "K=1", "K=1:", "=1:2", "K=a:2", "K=5:5", "K=6:5", "K=1:inf"}) {
    EXPECT_THROW(ParseBound(bad), InputError) << bad;
  }
}

TEST(DecisionVarsTest, DefaultPpcSmcSpaceHasTheIssuesSevenVariables) {
  DecisionOptions o;
  o.step_pos_max = 3e-3;
  o.step_neg_max = 3e-3;
  const DecisionSpace s = DecisionSpace::Make("ppc-smc", Table2(), o);
  std::vector<std::string> names;
  for (const auto& v : s.vars()) names.push_back(v.name);
  EXPECT_EQ(names,
            (std::vector<std::string>{"K", "g_d", "g_s_ratio", "T_LPF", "p0", "p_inf_ratio", "lambda"}));
}

TEST(DecisionVarsTest, EncodeDecodeRoundTripsTable2) {
  DecisionOptions o;
  o.step_pos_max = 3e-3;
  o.step_neg_max = 1e-3;
  const DecisionSpace s = DecisionSpace::Make("ppc-smc", Table2(), o);
  const GainMap g = s.Decode(s.Encode(Table2()));
  for (const auto& [k, v] : Table2())
    EXPECT_NEAR(g.at(k), v, 1e-12 * std::abs(v)) << k;  // exp/log round trip
}

TEST(DecisionVarsTest, StructuralConstraintsHoldAtEveryCorner) {
  DecisionOptions o;
  o.step_pos_max = 5e-3;
  o.step_neg_max = 3e-3;
  o.free = {"sigma_L", "sigma_R", "b0", "h_d"};
  const DecisionSpace s = DecisionSpace::Make("ppc-smc", Table2(), o);
  const std::size_t n = s.size();
  ASSERT_EQ(n, 11u);
  // All 2^11 corners plus random interior points.
  Rng rng(3);
  for (std::size_t k = 0; k < (1u << n) + 2000; ++k) {
    std::vector<double> u(n);
    for (std::size_t i = 0; i < n; ++i) u[i] = k < (1u << n) ? double((k >> i) & 1u) : rng.Uniform();
    const GainMap g = s.Decode(u);
    EXPECT_GT(g.at("g_s"), 0.0);
    EXPECT_LT(g.at("g_s"), g.at("g_d"));
    EXPECT_LT(g.at("p_inf"), g.at("p0"));
    EXPECT_GT(g.at("p_inf"), 0.0);
    EXPECT_GT(g.at("sigma_L"), 0.0);
    EXPECT_LT(g.at("sigma_L"), 1.0);
    EXPECT_GT(g.at("sigma_R"), 0.0);
    EXPECT_LT(g.at("sigma_R"), 1.0);
    // The largest steps start inside the envelope with the 10 % margin.
    EXPECT_GE(g.at("p0") * g.at("sigma_R"), 1.1 * 5e-3 * (1 - 1e-12));
    EXPECT_GE(g.at("p0") * g.at("sigma_L"), 1.1 * 3e-3 * (1 - 1e-12));
    EXPECT_LE(g.at("p0"), 0.1);
    for (const auto& v : s.vars()) {
      if (v.name == "g_s_ratio" || v.name == "p_inf_ratio" || v.name == "p0") continue;
      EXPECT_GE(g.at(v.name), v.lower * (1 - 1e-12)) << v.name;
      EXPECT_LE(g.at(v.name), v.upper * (1 + 1e-12)) << v.name;
    }
  }
}

TEST(DecisionVarsTest, LogScaleMapsTheMidpointToTheGeometricMean) {
  DecisionOptions o;
  o.bounds = {ParseBound("K=1:100")};
  const DecisionSpace s = DecisionSpace::Make("ppc-smc", Table2(), o);
  std::vector<double> u(s.size(), 0.5);
  EXPECT_NEAR(s.Decode(u).at("K"), 10.0, 1e-12);
  u[0] = 0.0;
  EXPECT_NEAR(s.Decode(u).at("K"), 1.0, 1e-14);
  u[0] = 1.0;
  EXPECT_NEAR(s.Decode(u).at("K"), 100.0, 1e-12);
}

TEST(DecisionVarsTest, FixKeepsBaseValueAndRatio) {
  DecisionOptions o;
  o.fixed = {"g_s_ratio", "lambda"};
  const DecisionSpace s = DecisionSpace::Make("ppc-smc", Table2(), o);
  EXPECT_EQ(s.size(), 5u);
  const GainMap g = s.Decode(std::vector<double>(s.size(), 1.0));
  EXPECT_EQ(g.at("lambda"), 1.0);
  EXPECT_NEAR(g.at("g_s") / g.at("g_d"), 0.99, 1e-15);  // the base ratio follows g_d
}

TEST(DecisionVarsTest, BadNamesAndBoundsAreInputErrors) {
  DecisionOptions o;
  o.bounds = {ParseBound("g_s=1:50")};
  try {
    DecisionSpace::Make("ppc-smc", Table2(), o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("g_s_ratio"), std::string::npos) << e.what();
  }
  o.bounds = {ParseBound("g_s_ratio=0.5:1.5")};  // a ratio must stay inside (0, 1)
  EXPECT_THROW(DecisionSpace::Make("ppc-smc", Table2(), o), InputError);
  o.bounds = {ParseBound("K=-1:5")};  // log scale needs > 0
  EXPECT_THROW(DecisionSpace::Make("ppc-smc", Table2(), o), InputError);
  o = {};
  o.free = {"nonsense"};
  EXPECT_THROW(DecisionSpace::Make("ppc-smc", Table2(), o), InputError);
  o = {};
  o.fixed = {"b0"};  // not a default variable
  EXPECT_THROW(DecisionSpace::Make("ppc-smc", Table2(), o), InputError);
  EXPECT_THROW(DecisionSpace::Make("lqr", Table2(), {}), InputError);
  o = {};
  o.step_pos_max = 0.08;  // needs p0 >= 1.1·0.08/0.6 = 0.147 m > the 0.1 m upper bound
  EXPECT_THROW(DecisionSpace::Make("ppc-smc", Table2(), o), InputError);
  o.bounds = {ParseBound("p0=0.01:0.2")};
  EXPECT_NO_THROW(DecisionSpace::Make("ppc-smc", Table2(), o));
}

TEST(DecisionVarsTest, BaselineSpaces) {
  const GainMap pid = {{"Kp", 6.75}, {"Ki", 33.75}, {"Kd", 0.305}, {"g_d", 100},
                       {"f_s", 218}, {"T_LPF", 0},  {"h_d", 100}};
  const DecisionSpace s = DecisionSpace::Make("pi-d", pid, {});
  EXPECT_EQ(s.size(), 5u);  // Kp, Ki, Kd, g_d, h_d
  const GainMap back = s.Decode(s.Encode(pid));
  EXPECT_NEAR(back.at("Kp"), 6.75, 1e-12);
  EXPECT_EQ(back.at("T_LPF"), 0.0);  // untouched
  const GainMap pdd2 = {{"Kp", 974}, {"Kd", 90.9}, {"Kdd", 2.27}, {"h_d", 300}};
  EXPECT_EQ(DecisionSpace::Make("pdd2", pdd2, {}).size(), 4u);  // Kp, Kd, Kdd, h_d
  DecisionOptions o;
  o.free = {"T_LPF"};
  EXPECT_EQ(DecisionSpace::Make("pi-d", pid, o).size(), 6u);
  EXPECT_THROW(DecisionSpace::Make("pdd2", pdd2, o), InputError);  // PDD2 has no T_LPF
}

}  // namespace
}  // namespace pneutune::tune
