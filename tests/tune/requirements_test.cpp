// SPDX-License-Identifier: MIT
// Step-response requirements: the --require text, each requirement judged on a run, the
// constraints they add to the objective, and the PPC-SMC funnel set from them.

#include "pneutune/tune/requirements.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "pneutune/io/error.h"
#include "pneutune/tune/closed_loop_objective.h"
#include "pneutune/tune/decision_vars.h"
#include "pneutune/tune/gain_map.h"

namespace pneutune::tune {
namespace {

TEST(Requirements, ParsesAnEngineersUnits) {
  const Requirements r = ParseRequirements("settle=0.2,band=20um,overshoot=5%");
  EXPECT_EQ(*r.settle_s, 0.2);
  EXPECT_DOUBLE_EQ(*r.band_m, 20e-6);
  EXPECT_DOUBLE_EQ(*r.overshoot, 0.05);
  EXPECT_EQ(r.Names(), (std::vector<std::string>{"settle", "band", "overshoot"}));
  EXPECT_DOUBLE_EQ(*ParseRequirements("settle=150ms").settle_s, 0.15);
  EXPECT_DOUBLE_EQ(*ParseRequirements("band=0.02mm").band_m, 20e-6);
  EXPECT_DOUBLE_EQ(*ParseRequirements("band=500nm").band_m, 5e-7);
  EXPECT_DOUBLE_EQ(*ParseRequirements("band=2e-5").band_m, 2e-5);
  EXPECT_EQ(*ParseRequirements("overshoot=0").overshoot, 0.0);
  const Requirements only = ParseRequirements("overshoot=0.1");
  EXPECT_FALSE(only.settle_s || only.band_m);
  EXPECT_EQ(only.ToText(), "overshoot=10%");
  EXPECT_EQ(r.ToText(), "settle=0.2s,band=20um,overshoot=5%");
  const Requirements back = ParseRequirements(r.ToText());
  EXPECT_EQ(back.ToText(), r.ToText());
}

TEST(Requirements, BadTextNamesTheItem) {
  auto message = [](const std::string& text) {
    try {
      ParseRequirements(text);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("settle=0.2,bandwidth=3").find("unknown requirement 'bandwidth'"), std::string::npos);
  EXPECT_NE(message("settle").find("'settle': expected KEY=VALUE"), std::string::npos);
  EXPECT_NE(message("settle=fast").find("'settle=fast': expected a number"), std::string::npos);
  EXPECT_NE(message("band=0um").find("band > 0"), std::string::npos);
  EXPECT_NE(message("overshoot=100%").find("0 <= overshoot < 100%"), std::string::npos);
  EXPECT_NE(message("settle=1,settle=2").find("'settle' given twice"), std::string::npos);
  EXPECT_NE(message("").find("expected e.g."), std::string::npos);
  EXPECT_NE(message("band=20uu").find("expected a number"), std::string::npos);
}

Metrics StepRun(double settling, bool settled, double sse, double overshoot) {
  Metrics m;
  m.settling_time_s = settling;
  m.settled = settled;
  m.steady_state_error_m = sse;
  m.overshoot_m = overshoot;
  return m;
}

TEST(Requirements, EachIsJudgedOnTheRun) {
  const Requirements r = ParseRequirements("settle=0.2,band=20um,overshoot=5%");
  const auto held = CheckRequirements(r, StepRun(0.15, true, 5e-6, 0.04e-3), -1e-3);  // 4 % of a 1 mm step
  ASSERT_EQ(held.size(), 3u);
  for (const auto& c : held) EXPECT_TRUE(c.held()) << c.name;
  EXPECT_DOUBLE_EQ(held[0].g(), 0.15 / 0.2 - 1.0);
  EXPECT_DOUBLE_EQ(held[2].value, 0.04);
  const auto missed = CheckRequirements(r, StepRun(2.0, false, 30e-6, 0.06e-3), 1e-3);
  EXPECT_EQ(missed[0].value, std::numeric_limits<double>::infinity());  // never settled
  EXPECT_FALSE(missed[1].held());
  EXPECT_FALSE(missed[2].held());
  Metrics diverged = StepRun(0.1, true, 0.0, 0.0);
  diverged.diverged = true;
  for (const auto& c : CheckRequirements(r, diverged, 1e-3)) EXPECT_FALSE(c.held()) << c.name;
  // overshoot=0: the constraint divides by the 0.1 % floor, so it stays finite and graded.
  const auto none = CheckRequirements(ParseRequirements("overshoot=0"), StepRun(0, true, 0, 0.01e-3), 1e-3);
  EXPECT_DOUBLE_EQ(none[0].g(), 0.01 / 1e-3 - 1.0);
  const auto verdicts =
      JudgeRequirements(r, {StepRun(0.15, true, 5e-6, 0.0), StepRun(0.25, true, 5e-6, 0.0)}, {1e-3, 3e-3});
  EXPECT_EQ(verdicts[0].held_runs, 1u);
  EXPECT_FALSE(verdicts[0].held());
  EXPECT_DOUBLE_EQ(verdicts[0].worst, 0.25);
  EXPECT_EQ(verdicts[0].Text(), "settling time <= 0.2 s: MISSED (worst 0.25 s, 1 of 2 runs)");
  EXPECT_EQ(verdicts[1].Text(), "steady-state error <= 20 um: held (worst 5 um, 2 of 2 runs)");
}

TEST(Requirements, TheSettlingTimeNamesItsBand) {
  const Requirements r = ParseRequirements("settle=0.2,band=20um");
  auto run = [](double band_fraction, double band_m) {
    Metrics m = StepRun(0.15, true, 5e-6, 0.0);
    m.settling_band = band_fraction;
    m.settling_band_m = band_m;
    return m;
  };
  // One absolute band for every run.
  EXPECT_EQ(JudgeRequirements(r, {run(0, 20e-6), run(0, 20e-6)}, {1e-3, 3e-3})[0].Text(),
            "settling time <= 0.2 s: held (worst 0.15 s, 2 of 2 runs, ±20 um band)");
  // 2 % of steps of 1 and 3 mm: a range, and the fraction.
  const auto two = JudgeRequirements(r, {run(0.02, 20e-6), run(0.02, 60e-6)}, {1e-3, 3e-3});
  EXPECT_EQ(two[0].Text(),
            "settling time <= 0.2 s: held (worst 0.15 s, 2 of 2 runs, ±2 % band = ±20 to ±60 um)");
  EXPECT_EQ(two[1].band, "");  // the steady-state error has no band of its own to name
  EXPECT_EQ(SettlingBandText(run(0.02, 20e-6)), "±2 % band = ±20 um");
  EXPECT_EQ(SettlingBandText(run(0, 50e-6), "µm"), "±50 µm band");
}

TEST(Requirements, AreConstraintsOfTheObjective) {
  const ControllerSpec spec = DefaultSpec("ppc-smc");
  const ScenarioSet set = MakeScenarios(PlantParams<double>{}, ScenarioOptions{});  // ±1, ±3 mm
  DecisionOptions d;
  d.step_pos_max = d.step_neg_max = 3e-3;
  const DecisionSpace space = DecisionSpace::Make("ppc-smc", NumericGains(spec), d);
  ObjectiveOptions o;
  o.requirements = ParseRequirements("settle=0.2,overshoot=5%");
  // Settling grows with |step|: 0.1 s per mm; overshoot 2 % of every step.
  auto runner = [](const ControllerSpec&, const Scenario& s, const EarlyStop&) {
    Metrics m = StepRun(100.0 * std::abs(s.step), true, 0.0, 0.02 * std::abs(s.step));
    m.envelope_defined = true;
    m.envelope_min_margin_m = 1e-3;
    return m;
  };
  const ClosedLoopObjective obj(space, spec, set, runner, o, 3.0, nullptr);
  EXPECT_EQ(ConstraintNames(o),
            (std::vector<std::string>{"envelope", "saturation", "chattering", "settle", "overshoot"}));
  const auto e = obj.EvaluateSpec(spec).eval;
  ASSERT_EQ(e.constraints.size(), 5u);
  EXPECT_DOUBLE_EQ(e.constraints[3], 0.3 / 0.2 - 1.0);  // the ±3 mm steps settle in 0.3 s
  EXPECT_DOUBLE_EQ(e.constraints[4], 0.02 / 0.05 - 1.0);
}

TEST(Requirements, SetThePpcSmcFunnel) {
  GainMap base = NumericGains(DefaultSpec("ppc-smc"));
  DecisionOptions d;
  d.step_pos_max = d.step_neg_max = 3e-3;
  d.funnel_band_m = 20e-6;
  d.funnel_settle_s = 0.2;
  const DecisionSpace space = DecisionSpace::Make("ppc-smc", base, d);
  for (const auto& v : space.vars()) {
    EXPECT_NE(v.name, "p_inf_ratio");
    EXPECT_NE(v.name, "lambda");
  }
  // b0 is searched, its range widened by 10 mm/p_inf (p_inf = 20 µm/(2·0.6)): s grows as 1/p.
  const auto b0 =
      std::find_if(space.vars().begin(), space.vars().end(), [](const VarSpec& v) { return v.name == "b0"; });
  ASSERT_NE(b0, space.vars().end());
  EXPECT_DOUBLE_EQ(b0->upper, 1000.0 * 1e-2 / (20e-6 / 1.2));
  const auto factor = std::find_if(space.vars().begin(), space.vars().end(),
                                   [](const VarSpec& v) { return v.name == "lambda_factor"; });
  ASSERT_NE(factor, space.vars().end());
  const std::size_t fi = static_cast<std::size_t>(factor - space.vars().begin());
  for (double u : {0.0, 0.3, 1.0}) {
    std::vector<double> x(space.size(), u);
    x[fi] = 0.0;  // λ factor 1: the slowest funnel the settling time allows
    const GainMap g = space.Decode(x);
    const double sigma = std::max(g.at("sigma_L"), g.at("sigma_R"));
    EXPECT_DOUBLE_EQ(g.at("p_inf"), 20e-6 / (2.0 * sigma));
    // p(t) = (p0 − p_inf)·e^(−λt) + p_inf: at the settling time the envelope is the band.
    const double p_at = (g.at("p0") - g.at("p_inf")) * std::exp(-g.at("lambda") * 0.2) + g.at("p_inf");
    EXPECT_NEAR(sigma * p_at, 20e-6, 1e-12 * 20e-6 * std::log(g.at("p0") / g.at("p_inf")));
    EXPECT_GT(g.at("lambda"), 0.0);
    // Any other factor closes it faster: inside the band at the settling time and after.
    x[fi] = std::max(u, 0.5);
    const GainMap f = space.Decode(x);
    const double pf = (f.at("p0") - f.at("p_inf")) * std::exp(-f.at("lambda") * 0.2) + f.at("p_inf");
    EXPECT_LT(sigma * pf, 20e-6);
    EXPECT_GT(f.at("lambda"), g.at("lambda"));
  }
  // The start point is the slowest funnel.
  EXPECT_EQ(space.Encode(base)[fi], 0.0);
  DecisionOptions freed = d;
  freed.free = {"lambda"};
  EXPECT_THROW(DecisionSpace::Make("ppc-smc", base, freed), InputError);
  DecisionOptions wide = d;
  wide.funnel_band_m = 5e-3;  // wider than the largest step: nothing to narrow into
  EXPECT_THROW(DecisionSpace::Make("ppc-smc", base, wide), InputError);
  // Other controllers have no funnel: the requirements only constrain them.
  EXPECT_NO_THROW(DecisionSpace::Make("pi-d", NumericGains(DefaultSpec("pi-d")), d));
}

}  // namespace
}  // namespace pneutune::tune

namespace pneutune::tune {
namespace {

TEST(Requirements, TightestReachedIsTheLimitScaledByTheLowestConstraint) {
  const Requirements req = ParseRequirements("settle=0.2s,band=20um,overshoot=5%");
  // g = worst/limit − 1: a lowest g of 0.35 on settle means some gain set settled every scenario in 0.27 s.
  EXPECT_DOUBLE_EQ(*TightestReached(req, "settle", 0.35), 0.2 * 1.35);
  EXPECT_DOUBLE_EQ(*TightestReached(req, "band", -0.5), 10e-6);  // held with room: half the band
  EXPECT_DOUBLE_EQ(*TightestReached(req, "overshoot", 1.0), 0.1);
  EXPECT_FALSE(TightestReached(req, "settle", kRequirementCap));  // every evaluated set diverged
  EXPECT_FALSE(TightestReached(ParseRequirements("overshoot=0%"), "overshoot", 0.5));  // scaled per step
  EXPECT_FALSE(TightestReached(ParseRequirements("band=20um"), "settle", 0.1));        // not required
}

}  // namespace
}  // namespace pneutune::tune
