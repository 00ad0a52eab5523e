// SPDX-License-Identifier: MIT
// The MPI dispatch's bookkeeping without a launcher (rank 0 of 1): the round-robin split covers
// every scenario exactly once for any rank count, a dispatched evaluation gives the objective's
// bits, and only rank 0 may drive rounds. The multi-rank runs are the ctest cli.optimize_mpi.

#include "pneutune/tune/mpi_evaluator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "pneutune/io/error.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/stop_signal.h"

namespace pneutune::tune {
namespace {

TEST(MpiScenarioDispatchTest, RoundRobinCoversEveryScenarioOnce) {
  for (std::size_t n : {1u, 4u, 7u, 204u}) {
    for (int size : {1, 2, 3, 16, 300}) {
      std::vector<int> owner(n, -1);
      std::size_t most = 0;
      for (int r = 0; r < size; ++r) {
        const auto idx = MpiScenarioDispatch::ScenariosOf(n, r, size);
        most = std::max(most, idx.size());
        for (std::size_t i : idx) {
          ASSERT_LT(i, n);
          EXPECT_EQ(owner[i], -1) << "scenario " << i << " on two ranks";
          owner[i] = r;
        }
      }
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(owner[i], static_cast<int>(i % size));
      EXPECT_EQ(most, MpiScenarioDispatch::MaxPerRank(n, size));
    }
  }
}

TEST(MpiScenarioDispatchTest, LauncherlessProcessIsRankZeroOfOne) {
  if (LaunchedByMpi()) GTEST_SKIP() << "this test binary was started by an MPI launcher";
  const MpiWorld w = CurrentMpiWorld();
  EXPECT_EQ(w.rank, 0);
  EXPECT_EQ(w.size, 1);
  EXPECT_TRUE(w.root());
  EXPECT_FALSE(w.parallel());
}

TEST(MpiScenarioDispatchTest, DispatchedEvaluationMatchesTheLocalLoopBitForBit) {
  const ControllerSpec spec = DefaultSpec("ppc-smc");
  const PlantParams<double> plant;
  ScenarioOptions so;
  so.steps = {1e-3, -2e-3};
  const ScenarioSet set = MakeScenarios(plant, so);
  Experiment x;
  x.duration = 0.4;
  x.step_time = 0.1;
  x.metrics.steady_window = 0.1;
  DecisionOptions dopt;
  dopt.step_pos_max = set.StepPosMax();
  dopt.step_neg_max = set.StepNegMax();
  const DecisionSpace space = DecisionSpace::Make("ppc-smc", NumericGains(spec), dopt);
  const ScenarioRunner runner = ClosedLoopRunner(set, plant, x);
  ThreadPool pool(2);
  const ClosedLoopObjective local(space, spec, set, runner, ObjectiveOptions{}, x.duration, &pool);
  ClosedLoopObjective dispatched(space, spec, set, runner, ObjectiveOptions{}, x.duration, nullptr);
  MpiScenarioDispatch dispatch(MpiWorld{}, spec, set, runner, &pool);
  dispatched.SetDispatch([&dispatch](const ControllerSpec& s, const std::vector<EarlyStop>& stops) {
    return dispatch.Run(s, stops);
  });

  std::vector<double> u = space.Encode(NumericGains(spec));
  u[0] = 0.3;  // a candidate other than the start
  const auto a = local.Evaluate(u);
  const auto b = dispatched.Evaluate(u);
  ASSERT_EQ(a.metrics.size(), b.metrics.size());
  for (std::size_t i = 0; i < a.metrics.size(); ++i) {
    EXPECT_EQ(a.metrics[i].itae_m_s2, b.metrics[i].itae_m_s2);
    EXPECT_EQ(a.metrics[i].chattering_V, b.metrics[i].chattering_V);
  }
  EXPECT_EQ(std::memcmp(&a.eval.cost, &b.eval.cost, sizeof(double)), 0);
  EXPECT_EQ(a.eval.constraints, b.eval.constraints);
  EXPECT_EQ(dispatch.stats().rounds, 1u);
  dispatch.Finish();
  dispatch.Finish();  // idempotent
}

TEST(MpiScenarioDispatchTest, OnlyRankZeroDrivesRounds) {
  const ControllerSpec spec = DefaultSpec("pi-d");
  const ScenarioSet set = MakeScenarios(PlantParams<double>{}, ScenarioOptions{});
  const ScenarioRunner runner = [](const ControllerSpec&, const Scenario&, const EarlyStop&) {
    return Metrics{};
  };
  MpiScenarioDispatch worker(MpiWorld{1, 2}, spec, set, runner, nullptr);
  EXPECT_THROW(worker.Run(spec), InputError);
  EXPECT_THROW(MpiScenarioDispatch(MpiWorld{2, 2}, spec, set, runner, nullptr), InputError);
  // A candidate of another controller has other gain keys.
  MpiScenarioDispatch root(MpiWorld{}, spec, set, runner, nullptr);
  EXPECT_THROW(root.Run(DefaultSpec("ppc-smc")), InputError);
}

TEST(StopSignalTest, PropagateKeepsTheFirstSignal) {
  ClearStop();
  PropagateStop(0);
  EXPECT_FALSE(StopRequested());
  PropagateStop(15);
  EXPECT_EQ(StopSignal(), 15);
  PropagateStop(2);
  EXPECT_EQ(StopSignal(), 15);
  ClearStop();
}

}  // namespace
}  // namespace pneutune::tune
