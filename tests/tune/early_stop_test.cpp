// SPDX-License-Identifier: MIT
// The early stop of hopeless candidates (ObjectiveOptions::early_stop): a run stops on its own
// bound, a stopped evaluation ranks behind the incumbent, the optimizer's best stays a fully
// evaluated point, and the tuned gains do not depend on the thread count or on a resume.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "pneutune/sim/closed_loop.h"
#include "pneutune/tune/closed_loop_objective.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/optimize.h"
#include "pneutune/tune/stop_signal.h"
#include "pneutune/tune/tuner.h"

namespace pneutune::tune {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Experiment ShortExperiment() {
  Experiment x;
  x.duration = 0.6;
  x.step_time = 0.2;
  x.metrics.steady_window = 0.1;
  return x;
}

TEST(EarlyStopTest, InactiveStopLeavesTheRunBitIdentical) {
  const PlantParams<double> plant;
  const ControllerSpec spec = DefaultSpec("ppc-smc");
  const Experiment x = ShortExperiment();
  const ClosedLoopResult plain = RunClosedLoop(plant, plant, spec, x);
  EarlyStop never;
  never.itae_limit_m_s2 = 1e9;  // active, but never reached
  const ClosedLoopResult checked = RunClosedLoop(plant, plant, spec, x, nullptr, {}, never);
  EXPECT_FALSE(checked.stopped_early);
  EXPECT_EQ(plain.metrics.itae_m_s2, checked.metrics.itae_m_s2);
  EXPECT_EQ(plain.metrics.chattering_V, checked.metrics.chattering_V);
  EXPECT_EQ(plain.metrics.envelope_min_margin_m, checked.metrics.envelope_min_margin_m);
  EXPECT_EQ(plain.samples, checked.samples);
  EXPECT_EQ(plain.metrics.samples_simulated, plain.metrics.samples_planned);
}

TEST(EarlyStopTest, RunStopsOnceItsItaeExceedsTheLimit) {
  const PlantParams<double> plant;
  const ControllerSpec spec = DefaultSpec("pi-d");
  const Experiment x = ShortExperiment();
  const ClosedLoopResult full = RunClosedLoop(plant, plant, spec, x);
  ASSERT_GT(full.metrics.itae_m_s2, 0.0);
  EarlyStop stop;
  stop.itae_limit_m_s2 = 0.25 * full.metrics.itae_m_s2;
  const ClosedLoopResult cut = RunClosedLoop(plant, plant, spec, x, nullptr, {}, stop);
  EXPECT_TRUE(cut.stopped_early);
  EXPECT_TRUE(cut.metrics.stopped_early);
  EXPECT_LT(cut.samples, full.samples);
  EXPECT_EQ(cut.samples % stop.check_every, 1u);  // stopped right after a check
  EXPECT_GT(cut.metrics.itae_m_s2, stop.itae_limit_m_s2);
  EXPECT_LE(cut.metrics.itae_m_s2, full.metrics.itae_m_s2);  // a lower bound of the full ITAE
}

struct Fixture {
  ControllerSpec spec = DefaultSpec("ppc-smc");
  ScenarioSet set = MakeScenarios(PlantParams<double>{}, ScenarioOptions{});  // ±1, ±3 mm
  DecisionSpace space;
  Experiment x = ShortExperiment();
  PlantParams<double> plant;
  Fixture() {
    DecisionOptions o;
    o.step_pos_max = o.step_neg_max = 3e-3;
    space = DecisionSpace::Make("ppc-smc", NumericGains(spec), o);
  }
  ObjectiveOptions Options() const {
    ObjectiveOptions o;
    o.early_stop = true;
    return o;
  }
};

TEST(EarlyStopTest, HopelessCandidateStopsEarlyAndRanksBehindTheIncumbent) {
  Fixture f;
  ThreadPool one(1), two(2);
  const ClosedLoopObjective a(f.space, f.spec, f.set, ClosedLoopRunner(f.set, f.plant, f.x), f.Options(),
                              f.x.duration, &one);
  const ClosedLoopObjective b(f.space, f.spec, f.set, ClosedLoopRunner(f.set, f.plant, f.x), f.Options(),
                              f.x.duration, &two);
  const std::vector<double> start = f.space.Encode(NumericGains(f.spec));
  const Evaluation good = a.Bounded(start, kInf);  // no incumbent: a full evaluation
  EXPECT_FALSE(good.stopped);
  EXPECT_EQ(good.work, 1.0);
  EXPECT_EQ(good.cost, a(start).cost);  // the same as without early stop

  // Find a candidate whose full cost is hopeless against the start (more than 1.5× its cost).
  const ClosedLoopObjective plain(f.space, f.spec, f.set, ClosedLoopRunner(f.set, f.plant, f.x),
                                  ObjectiveOptions{}, f.x.duration, &one);
  std::vector<double> bad;
  for (double v : {0.0, 0.05, 0.1, 0.9, 1.0}) {
    std::vector<double> u(f.space.size(), v);
    if (plain(u).cost > 3.0 * good.cost) {
      bad = u;
      break;
    }
  }
  ASSERT_FALSE(bad.empty()) << "no hopeless corner of the box";
  const Evaluation full = plain(bad);
  const Evaluation cut = a.Bounded(bad, good.cost);
  EXPECT_TRUE(cut.stopped);
  EXPECT_LT(cut.work, 1.0);  // fewer samples than the full runs
  EXPECT_GT(cut.work, 0.0);
  EXPECT_GE(cut.cost, good.cost * 1.5);  // ranks behind the incumbent by the margin
  EXPECT_LE(cut.cost, std::max(full.cost, good.cost * 1.5));

  // The samples each run takes, and so the value, do not depend on the thread count.
  const Evaluation cut2 = b.Bounded(bad, good.cost);
  EXPECT_EQ(cut.cost, cut2.cost);
  EXPECT_EQ(cut.constraints, cut2.constraints);
  EXPECT_EQ(cut.tie_keys, cut2.tie_keys);
  EXPECT_EQ(cut.work, cut2.work);
}

// An analytic objective that stops like the closed loop: its "run" accumulates the cost in ten
// equal parts and stops once the part so far exceeds 1.5× the incumbent.
Evaluation BoundedQuadratic(const std::vector<double>& x, double incumbent, std::size_t* stops) {
  double full = 0.0;
  for (double v : x) full += (v - 0.3) * (v - 0.3);
  full += 0.01;
  Evaluation e;
  const double limit = std::isfinite(incumbent) ? 1.5 * incumbent : kInf;
  for (int k = 1; k <= 10; ++k) {
    const double so_far = full * k / 10.0;
    if (so_far > limit && k < 10) {
      e.cost = std::max(so_far, limit);
      e.stopped = true;
      e.work = k / 10.0;
      ++*stops;
      return e;
    }
  }
  e.cost = full;
  return e;
}

TEST(EarlyStopTest, OptimizersBestIsAFullyEvaluatedPoint) {
  std::size_t stops = 0;
  Problem p;
  p.lower = {0.0, 0.0};
  p.upper = {1.0, 1.0};
  p.x0 = {0.9, 0.9};
  p.bounded_objective = [&stops](const std::vector<double>& x, double inc) {
    return BoundedQuadratic(x, inc, &stops);
  };
  OptimizeOptions o;
  o.global_algorithm = "GN_CRS2_LM";
  o.global_evals = 200;
  o.local_evals = 60;
  o.tie_tolerance_rel = 0.01;
  const OptimizeResult r = Optimize(p, o);
  EXPECT_GT(stops, 0u);
  EXPECT_EQ(r.early_stops, stops);
  EXPECT_GT(r.work_saved_fraction, 0.0);
  EXPECT_FALSE(r.best.stopped);
  std::size_t none = 0;
  const Evaluation again = BoundedQuadratic(r.x, kInf, &none);
  EXPECT_EQ(r.best.cost, again.cost);  // the best's cost is its full cost
  EXPECT_NEAR(r.x[0], 0.3, 1e-3);
  EXPECT_NEAR(r.x[1], 0.3, 1e-3);
}

TuneOptions ShortTune() {
  TuneOptions o;
  o.base = DefaultSpec("ppc-smc");
  o.experiment = ShortExperiment();
  o.optimizer.global_evals = 120;
  o.optimizer.local_evals = 40;
  o.objective.early_stop = true;
  o.threads = 2;
  return o;
}

TEST(EarlyStopTest, SameGainsForOneAndTwoThreads) {
  const PlantParams<double> plant;
  TuneOptions o = ShortTune();
  const TuneResult two = Tune(plant, plant, o);
  o.threads = 1;
  const TuneResult one = Tune(plant, plant, o);
  EXPECT_GT(two.optimization.early_stops, 0u);
  EXPECT_EQ(one.optimization.early_stops, two.optimization.early_stops);
  EXPECT_EQ(one.optimization.work_saved_fraction, two.optimization.work_saved_fraction);
  EXPECT_EQ(one.optimization.x, two.optimization.x);
  EXPECT_EQ(one.best_detail.eval.cost, two.best_detail.eval.cost);
  EXPECT_FALSE(two.optimization.best.stopped);
  // The best is scored by a full evaluation (Evaluate, no incumbent) equal to what the search saw.
  EXPECT_FALSE(two.best_detail.eval.stopped);

  const nlohmann::json t = TuningSection(two, o, Provenance{});
  EXPECT_EQ(t["objective"]["early_stop"], true);
  EXPECT_EQ(t["objective"]["early_stop_margin"], 0.5);
  EXPECT_EQ(t["objective"]["early_stop_envelope"], true);
  EXPECT_EQ(t["early_stops"]["evaluations"], two.optimization.early_stops);
  EXPECT_GT(t["early_stops"]["samples_saved_fraction"].get<double>(), 0.0);
}

TEST(EarlyStopTest, ResumedRunReplaysStoppedEvaluationsBitForBit) {
  const PlantParams<double> plant;
  const auto dir = std::filesystem::temp_directory_path() / "pneutune_early_stop_test";
  std::filesystem::create_directories(dir);
  const std::string ckpt = (dir / "resume.json").string();
  std::filesystem::remove(ckpt);
  TuneOptions o = ShortTune();
  o.optimizer.global_evals = 100;
  o.optimizer.local_evals = 30;
  o.checkpoint_path = ckpt;
  o.checkpoint_every = 10;
  o.optimizer.progress_interval_s = 0;
  o.optimizer.progress = [](const ProgressInfo& p) {
    if (p.evaluations == 45) RequestStop();
  };
  ClearStop();
  const TuneResult stopped = Tune(plant, plant, o);
  ClearStop();
  ASSERT_TRUE(stopped.optimization.interrupted);
  o.optimizer.progress = nullptr;
  const TuneResult resumed = Tune(plant, plant, o);
  EXPECT_EQ(resumed.optimization.replayed, 45u);

  TuneOptions fresh = o;
  fresh.checkpoint_path.clear();
  const TuneResult uninterrupted = Tune(plant, plant, fresh);
  EXPECT_EQ(resumed.optimization.x, uninterrupted.optimization.x);
  EXPECT_EQ(resumed.best_detail.eval.cost, uninterrupted.best_detail.eval.cost);
  EXPECT_EQ(resumed.optimization.early_stops, uninterrupted.optimization.early_stops);
  EXPECT_EQ(resumed.optimization.work_saved_fraction, uninterrupted.optimization.work_saved_fraction);

  // A checkpoint written with early stop is refused by a run without it (another problem).
  TuneOptions off = o;
  off.objective.early_stop = false;
  EXPECT_THROW(Tune(plant, plant, off), std::exception);
  std::filesystem::remove(ckpt);
}

}  // namespace
}  // namespace pneutune::tune
