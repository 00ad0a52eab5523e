// SPDX-License-Identifier: MIT
// The objective's arithmetic (normalization, sum/max, constraints, penalties for diverged and
// NaN runs) on a fake runner, and thread-count invariance on the real closed loop.

#include "pneutune/tune/closed_loop_objective.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/stop_signal.h"

namespace pneutune::tune {
namespace {

struct Fixture {
  ControllerSpec spec = DefaultSpec("ppc-smc");
  ScenarioSet set = MakeScenarios(PlantParams<double>{}, ScenarioOptions{});  // ±1, ±3 mm
  DecisionSpace space;
  Fixture() {
    DecisionOptions o;
    o.step_pos_max = o.step_neg_max = 3e-3;
    space = DecisionSpace::Make("ppc-smc", NumericGains(spec), o);
  }
};

// ITAE proportional to |step| (a linear loop): 2e-6 m·s² per mm.
Metrics LinearMetrics(const Scenario& s) {
  Metrics m;
  m.itae_m_s2 = 2e-6 * std::abs(s.step) / 1e-3;
  m.time_in_saturation_s = std::abs(s.step) > 2e-3 ? 0.05 : 0.0;
  m.chattering_V = 1500.0;  // over a 3 s run: 500 V/s
  m.envelope_defined = true;
  m.envelope_min_margin_m = 1e-3;
  return m;
}

TEST(ClosedLoopObjectiveTest, NormalizedSumAndMax) {
  Fixture f;
  ObjectiveOptions o;
  const ClosedLoopObjective sum(
      f.space, f.spec, f.set,
      [](const ControllerSpec&, const Scenario& s, const EarlyStop&) { return LinearMetrics(s); }, o, 3.0,
      nullptr);
  const auto d = sum.EvaluateSpec(f.spec);
  // Normalized to 1 mm every scenario scores 2e-6; four of them.
  EXPECT_DOUBLE_EQ(d.eval.cost, 8e-6);
  for (double c : d.costs) EXPECT_DOUBLE_EQ(c, 2e-6);
  o.aggregate = Aggregate::kMax;
  o.normalize_by_step = false;
  const ClosedLoopObjective max(
      f.space, f.spec, f.set,
      [](const ControllerSpec&, const Scenario& s, const EarlyStop&) { return LinearMetrics(s); }, o, 3.0,
      nullptr);
  EXPECT_DOUBLE_EQ(max.EvaluateSpec(f.spec).eval.cost, 6e-6);  // the 3 mm step, unnormalized
}

// A stop requested in the middle of an optimizer's evaluation abandons it after the scenario
// running at the time (here the second of four): the optimizer's call throws, so the partial
// cost is never compared; the report's evaluation of a point (EvaluateSpec) runs to the end.
TEST(ClosedLoopObjectiveTest, StopRequestedMidEvaluationAbandonsIt) {
  Fixture f;
  ASSERT_EQ(f.set.scenarios.size(), 4u);
  int runs = 0;
  auto runner = [&runs](const ControllerSpec&, const Scenario& s, const EarlyStop&) {
    if (++runs == 2) RequestStop();
    return LinearMetrics(s);
  };
  const ClosedLoopObjective obj(f.space, f.spec, f.set, runner, ObjectiveOptions{}, 3.0, nullptr);
  ClearStop();
  const std::vector<double> u(f.space.size(), 0.5);
  EXPECT_THROW(obj(u), EvaluationStopped);
  EXPECT_EQ(runs, 2);
  runs = 0;
  EXPECT_DOUBLE_EQ(obj.EvaluateSpec(f.spec).eval.cost, 8e-6);  // still stop-requested: runs all four
  EXPECT_EQ(runs, 4);
  ClearStop();
}

TEST(ClosedLoopObjectiveTest, ConstraintValues) {
  Fixture f;
  ObjectiveOptions o;
  o.max_saturation_s = 0.1;
  o.max_chattering_V_per_s = 1000;
  const ClosedLoopObjective obj(
      f.space, f.spec, f.set,
      [](const ControllerSpec&, const Scenario& s, const EarlyStop&) { return LinearMetrics(s); }, o, 3.0,
      nullptr);
  const auto e = obj.EvaluateSpec(f.spec).eval;
  ASSERT_EQ(e.constraints.size(), 3u);
  EXPECT_EQ(e.constraints[0], -1.0);         // envelope held everywhere
  EXPECT_DOUBLE_EQ(e.constraints[1], -0.5);  // 0.05 s of 0.1 s
  EXPECT_DOUBLE_EQ(e.constraints[2], -0.5);  // 500 of 1000 V/s
}

TEST(ClosedLoopObjectiveTest, EnvelopeViolationIsGradedByDepth) {
  Fixture f;
  auto runner = [](const ControllerSpec&, const Scenario& s, const EarlyStop&) {
    Metrics m = LinearMetrics(s);
    if (s.step > 2e-3) {  // the +3 mm step overshoots through the envelope by 0.5 mm
      m.envelope_violated = true;
      m.envelope_min_margin_m = -0.5e-3;
    }
    return m;
  };
  const ClosedLoopObjective obj(f.space, f.spec, f.set, runner, ObjectiveOptions{}, 3.0, nullptr);
  // One of four scenarios + 0.5 mm depth per 1 mm.
  EXPECT_DOUBLE_EQ(obj.EvaluateSpec(f.spec).eval.constraints[0], 0.25 + 0.5);
}

TEST(ClosedLoopObjectiveTest, DivergedAndNaNRunsGetFinitePenalties) {
  Fixture f;
  auto runner = [](const ControllerSpec&, const Scenario& s, const EarlyStop&) {
    Metrics m = LinearMetrics(s);
    if (s.step == 1e-3) m.diverged = true;
    if (s.step == -1e-3) m.itae_m_s2 = std::numeric_limits<double>::quiet_NaN();
    if (s.step == 3e-3) m.chattering_V = std::numeric_limits<double>::infinity();
    return m;
  };
  ObjectiveOptions o;
  const ClosedLoopObjective obj(f.space, f.spec, f.set, runner, o, 3.0, nullptr);
  const auto d = obj.EvaluateSpec(f.spec);
  EXPECT_TRUE(std::isfinite(d.eval.cost));
  EXPECT_DOUBLE_EQ(d.costs[0], 10 * o.failure_cost);
  EXPECT_DOUBLE_EQ(d.costs[1], 10 * o.failure_cost);
  EXPECT_DOUBLE_EQ(d.costs[2], 10 * o.failure_cost);
  EXPECT_DOUBLE_EQ(d.costs[3], 2e-6);
  for (double g : d.eval.constraints) EXPECT_TRUE(std::isfinite(g));
  EXPECT_DOUBLE_EQ(d.eval.constraints[0], 0.75);  // three bad runs of four count as violations
}

TEST(ClosedLoopObjectiveTest, OneAndTwoThreadsGiveIdenticalBitsOnTheRealLoop) {
  Fixture f;
  Experiment x;
  x.duration = 0.5;  // short run: 0.3 s after the step is enough to exercise the whole law
  x.step_time = 0.2;
  x.metrics.steady_window = 0.1;
  const PlantParams<double> plant;
  ThreadPool one(1), two(2);
  const ClosedLoopObjective a(f.space, f.spec, f.set, ClosedLoopRunner(f.set, plant, x), ObjectiveOptions{},
                              x.duration, &one);
  const ClosedLoopObjective b(f.space, f.spec, f.set, ClosedLoopRunner(f.set, plant, x), ObjectiveOptions{},
                              x.duration, &two);
  const std::vector<double> u(f.space.size(), 0.37);
  const Evaluation ea = a(u), eb = b(u);
  EXPECT_EQ(ea.cost, eb.cost);
  EXPECT_EQ(ea.constraints, eb.constraints);
  EXPECT_GT(ea.cost, 0.0);
}

}  // namespace
}  // namespace pneutune::tune
