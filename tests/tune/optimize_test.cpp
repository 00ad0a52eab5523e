// SPDX-License-Identifier: MIT
// The NLopt driver on analytic objectives: it finds known minima, honours constraints (as NLopt
// constraints and as penalties), never passes NaN to NLopt, is bit-reproducible for a seed, stops
// on request with the best-so-far, and resumes from a checkpoint state.

#include "pneutune/tune/optimize.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "pneutune/io/error.h"
#include "pneutune/tune/stop_signal.h"

namespace pneutune::tune {
namespace {

// Shifted quadratic on [-5, 5]^3 with its minimum 0.25 at c = (1.2, -0.7, 2.5).
Problem Quadratic() {
  Problem p;
  p.lower = {-5, -5, -5};
  p.upper = {5, 5, 5};
  p.x0 = {0, 0, 0};
  p.objective = [](const std::vector<double>& x) {
    const double c[3] = {1.2, -0.7, 2.5};
    double f = 0.25;
    for (int i = 0; i < 3; ++i) f += (i + 1) * (x[i] - c[i]) * (x[i] - c[i]);
    return Evaluation{f, {}, {}};
  };
  return p;
}

// 2-D Rosenbrock on [-2, 2]^2, minimum 0 at (1, 1).
Problem Rosenbrock() {
  Problem p;
  p.lower = {-2, -2};
  p.upper = {2, 2};
  p.x0 = {-1.2, 1.0};
  p.objective = [](const std::vector<double>& x) {
    const double a = 1 - x[0], b = x[1] - x[0] * x[0];
    return Evaluation{a * a + 100 * b * b, {}, {}};
  };
  return p;
}

TEST(OptimizeTest, GlobalPlusLocalFindsShiftedQuadraticMinimum) {
  OptimizeOptions o;
  o.global_algorithm = "GN_CRS2_LM";
  o.global_evals = 400;
  o.local_evals = 400;
  const OptimizeResult r = Optimize(Quadratic(), o);
  // BOBYQA is exact on a quadratic up to its xtol_rel = 1e-6 stop: |x - c| ~ 1e-6·|c| ≤ 3e-6.
  EXPECT_NEAR(r.x[0], 1.2, 1e-5);
  EXPECT_NEAR(r.x[1], -0.7, 1e-5);
  EXPECT_NEAR(r.x[2], 2.5, 1e-5);
  EXPECT_NEAR(r.best.cost, 0.25, 1e-9);  // cost error ~ 3·(1e-5)² = 3e-10
  EXPECT_TRUE(r.feasible);
  ASSERT_EQ(r.stages.size(), 2u);
  EXPECT_EQ(r.stages[0].algorithm, "GN_CRS2_LM");
  EXPECT_EQ(r.stages[0].evaluations, 400u);  // CRS2 runs its whole budget (no tolerances set)
  EXPECT_LE(r.evaluations, 801u);
  // + 1: the start point is evaluated before the global stage.
  EXPECT_EQ(r.evaluations, 1 + r.stages[0].evaluations + r.stages[1].evaluations);
}

TEST(OptimizeTest, RosenbrockWithEveryLocalAlgorithm) {
  // (COBYLA's linear models crawl along the curved valley; it is tested on a constrained
  // quadratic below.)
  for (const char* local : {"LN_BOBYQA", "LN_SBPLX", "LN_NELDERMEAD"}) {
    OptimizeOptions o;
    o.global_algorithm = "none";
    o.local_algorithm = local;
    o.local_evals = 5000;
    o.local_initial_step = 0.1;
    o.local_xtol_rel = 1e-10;
    const OptimizeResult r = Optimize(Rosenbrock(), o);
    // The valley is flat along x ≈ y: a cost of 1e-8 means |x - (1, 1)| ≲ 1e-3.
    EXPECT_LT(r.best.cost, 1e-8) << local;
    EXPECT_NEAR(r.x[0], 1.0, 1e-3) << local;
    EXPECT_NEAR(r.x[1], 1.0, 2e-3) << local;
  }
}

TEST(OptimizeTest, GlobalAlgorithmsLocateTheBasinOfAMultimodalFunction) {
  // Rastrigin-like in 2-D on [-4, 4]^2 shifted to (0.5, -1.5): many local minima (spacing 1),
  // global minimum 0. Each global algorithm followed by BOBYQA must end in the right basin.
  Problem p;
  p.lower = {-4, -4};
  p.upper = {4, 4};
  p.x0 = {3, 3};
  p.objective = [](const std::vector<double>& x) {
    const double c[2] = {0.5, -1.5};
    double f = 0;
    for (int i = 0; i < 2; ++i) {
      const double d = x[i] - c[i];
      f += d * d + 2.0 * (1 - std::cos(2 * M_PI * d));
    }
    return Evaluation{f, {}, {}};
  };
  for (const char* global : {"GN_CRS2_LM", "GN_DIRECT_L", "GN_ISRES", "GN_MLSL_LDS", "GN_ESCH"}) {
    OptimizeOptions o;
    o.global_algorithm = global;
    o.global_evals = 3000;
    o.local_evals = 300;
    o.local_initial_step = 0.01;
    const OptimizeResult r = Optimize(p, o);
    // The nearest other local minimum (one period away) costs ≈ 1.
    EXPECT_LT(r.best.cost, 1e-6) << global;
    EXPECT_NEAR(r.x[0], 0.5, 1e-3) << global;
    EXPECT_NEAR(r.x[1], -1.5, 1e-3) << global;
  }
}

// min (x - 2)² + (y - 1)² subject to x + y <= 2: the solution is (1.5, 0.5), cost 0.5.
Problem ConstrainedQuadratic() {
  Problem p;
  p.lower = {-3, -3};
  p.upper = {3, 3};
  p.x0 = {0, 0};
  p.num_constraints = 1;
  p.objective = [](const std::vector<double>& x) {
    Evaluation e;
    e.cost = (x[0] - 2) * (x[0] - 2) + (x[1] - 1) * (x[1] - 1);
    e.constraints = {x[0] + x[1] - 2};
    return e;
  };
  return p;
}

TEST(OptimizeTest, CobylaHonoursInequalityConstraintAsNloptConstraint) {
  OptimizeOptions o;
  o.global_algorithm = "none";
  o.local_algorithm = "LN_COBYLA";
  o.local_evals = 2000;
  o.local_xtol_rel = 1e-10;
  const OptimizeResult r = Optimize(ConstrainedQuadratic(), o);
  ASSERT_EQ(r.stages.size(), 1u);
  EXPECT_TRUE(r.stages[0].nlopt_constraints);
  EXPECT_TRUE(r.feasible);
  EXPECT_NEAR(r.x[0], 1.5, 1e-5);  // COBYLA's linear models are exact on a linear constraint
  EXPECT_NEAR(r.x[1], 0.5, 1e-5);
  EXPECT_LE(r.x[0] + r.x[1], 2.0);
}

TEST(OptimizeTest, PenaltyModeKeepsTheBestFeasiblePoint) {
  OptimizeOptions o;
  o.global_algorithm = "GN_CRS2_LM";
  o.global_evals = 1500;
  o.local_algorithm = "LN_SBPLX";
  o.local_evals = 1500;
  o.constraints = ConstraintMode::kPenalty;
  o.penalty_weight = 100.0;  // exact penalty: weight > Lagrange multiplier (1 here)
  const OptimizeResult r = Optimize(ConstrainedQuadratic(), o);
  EXPECT_FALSE(r.stages[0].nlopt_constraints);
  EXPECT_TRUE(r.feasible);
  EXPECT_LE(r.x[0] + r.x[1], 2.0);
  // The exact L1 penalty has its minimum at the constrained solution; SBPLX gets within ~1e-3.
  EXPECT_NEAR(r.best.cost, 0.5, 5e-3);
}

TEST(OptimizeTest, DefaultMlslIsReproducibleAndNeverWorseThanTheStart) {
  OptimizeOptions o;
  EXPECT_EQ(o.global_algorithm, "GN_MLSL_LDS");
  o.global_evals = 300;
  o.local_evals = 100;
  const OptimizeResult a = Optimize(Rosenbrock(), o), b = Optimize(Rosenbrock(), o);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.best.cost, b.best.cost);
  EXPECT_LE(a.best.cost, 24.2);  // f(x0) = f(-1.2, 1) = 24.2: the start is evaluated first
  EXPECT_LT(a.best.cost, 1e-6);  // and BOBYQA polishes the valley (as above)
}

TEST(OptimizeTest, NonFiniteCostsNeverReachNlopt) {
  Problem p = Quadratic();
  const Objective inner = p.objective;
  int nan_calls = 0;
  p.objective = [&](const std::vector<double>& x) {
    if (x[0] > 3.0) {  // a "diverged" region
      ++nan_calls;
      return Evaluation{std::numeric_limits<double>::quiet_NaN(), {}, {}};
    }
    return inner(x);
  };
  OptimizeOptions o;
  o.global_evals = 300;
  o.local_evals = 200;
  const OptimizeResult r = Optimize(p, o);
  EXPECT_GT(nan_calls, 0);  // the region was sampled...
  EXPECT_TRUE(std::isfinite(r.best.cost));
  EXPECT_NEAR(r.x[0], 1.2, 1e-3);  // ...and did not derail the search
}

TEST(OptimizeTest, SameSeedIsBitIdenticalAndAnotherSeedDiffers) {
  OptimizeOptions o;
  o.global_algorithm = "GN_CRS2_LM";  // random population: the seed matters
  o.global_evals = 200;
  o.local_evals = 50;
  o.seed = 42;
  const OptimizeResult a = Optimize(Rosenbrock(), o);
  const OptimizeResult b = Optimize(Rosenbrock(), o);
  EXPECT_EQ(a.x, b.x);  // bit for bit
  EXPECT_EQ(a.best.cost, b.best.cost);
  EXPECT_EQ(a.evaluations, b.evaluations);
  o.seed = 43;
  const OptimizeResult c = Optimize(Rosenbrock(), o);
  EXPECT_NE(a.x, c.x);  // CRS2's random population depends on the seed
}

TEST(OptimizeTest, StopRequestReturnsBestSoFar) {
  Problem p = Quadratic();
  const Objective inner = p.objective;
  int calls = 0;
  p.objective = [&](const std::vector<double>& x) {
    if (++calls == 100) RequestStop();
    return inner(x);
  };
  OptimizeOptions o;
  o.global_evals = 1000;
  o.local_evals = 100;
  CheckpointState last;
  o.checkpoint = [&](const CheckpointState& s) { last = s; };
  o.checkpoint_every = 1000;  // only the final write
  ClearStop();
  const OptimizeResult r = Optimize(p, o);
  ClearStop();
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.evaluations, 100u);  // the flag is checked before every evaluation
  EXPECT_EQ(r.stages.size(), 1u);  // no local stage after a stop
  EXPECT_EQ(r.stages[0].status, "FORCED_STOP");
  EXPECT_TRUE(std::isfinite(r.best.cost));
  EXPECT_EQ(last.stage, "global");
  EXPECT_EQ(last.best_x, r.x);
  EXPECT_EQ(last.evaluations, 100u);
}

// An evaluation abandoned by a stop (the objective throws EvaluationStopped, as
// ClosedLoopObjective does between two scenarios) does not count and is not a candidate.
TEST(OptimizeTest, EvaluationStoppedMidwayDoesNotCount) {
  Problem p = Quadratic();
  const Objective inner = p.objective;
  int calls = 0;
  p.objective = [&](const std::vector<double>& x) {
    if (++calls == 100) {
      RequestStop();
      throw EvaluationStopped();
    }
    return inner(x);
  };
  OptimizeOptions o;
  o.global_evals = 1000;
  o.local_evals = 100;
  ClearStop();
  const OptimizeResult r = Optimize(p, o);
  ClearStop();
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.evaluations, 99u);
  EXPECT_EQ(calls, 100);
  EXPECT_EQ(r.stages.size(), 1u);
  EXPECT_TRUE(std::isfinite(r.best.cost));
}

TEST(OptimizeTest, CheckpointEveryNAndResumeReplaysTheJournalToTheUninterruptedResult) {
  OptimizeOptions o;
  o.global_evals = 120;
  o.local_evals = 300;
  std::vector<CheckpointState> states;
  o.checkpoint = [&](const CheckpointState& s) { states.push_back(s); };
  o.checkpoint_every = 50;
  const OptimizeResult full = Optimize(Quadratic(), o);
  ASSERT_GE(states.size(), 3u);
  EXPECT_EQ(states[0].evaluations, 50u);
  EXPECT_EQ(states[0].stage, "global");
  EXPECT_EQ(states[0].journal.size(), 50u);
  EXPECT_EQ(states.back().stage, "done");
  EXPECT_EQ(states.back().journal.size(), full.evaluations);

  // Resume from the checkpoint written at 100 evaluations (still in the global stage): the first
  // 100 come from the journal, the objective is asked only for the rest, and the run ends where the
  // uninterrupted one did, to the last bit.
  OptimizeOptions resumed = o;
  resumed.checkpoint = nullptr;
  resumed.resume = states[1];
  std::size_t calls = 0;
  Problem p = Quadratic();
  const Objective inner = p.objective;
  p.objective = [&](const std::vector<double>& x) {
    ++calls;
    return inner(x);
  };
  const OptimizeResult r = Optimize(p, resumed);
  EXPECT_TRUE(r.resumed);
  EXPECT_EQ(r.replayed, 100u);
  ASSERT_EQ(r.stages.size(), full.stages.size());
  EXPECT_EQ(r.stages[0].name, "global");
  for (std::size_t i = 0; i < r.stages.size(); ++i) {
    EXPECT_EQ(r.stages[i].evaluations, full.stages[i].evaluations) << i;
    EXPECT_EQ(r.stages[i].status, full.stages[i].status) << i;
  }
  EXPECT_EQ(r.evaluations, full.evaluations);
  EXPECT_EQ(calls, full.evaluations - 100u);
  EXPECT_EQ(r.x, full.x);
  EXPECT_EQ(r.best.cost, full.best.cost);

  // A journal that is not this problem's (another start point) is refused, not followed.
  OptimizeOptions foreign = resumed;
  foreign.resume->journal[0].x[0] = std::nextafter(foreign.resume->journal[0].x[0], 2.0);
  EXPECT_THROW(Optimize(Quadratic(), foreign), InputError);
}

TEST(OptimizeTest, TimeBudgetStopsTheRun) {
  Problem p = Quadratic();
  const Objective inner = p.objective;
  p.objective = [&](const std::vector<double>& x) {
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(2)) {
    }
    return inner(x);
  };
  OptimizeOptions o;
  o.global_evals = 100000;
  o.local_evals = 100000;
  o.max_time_s = 0.2;
  const OptimizeResult r = Optimize(p, o);
  // 2 ms per evaluation: at most ~100 evaluations fit in 0.2 s (+ one in flight per stage).
  EXPECT_LE(r.evaluations, 110u);
  EXPECT_LT(r.elapsed_s, 0.5);
  EXPECT_EQ(r.stages[0].status, "MAXTIME_REACHED");
}

TEST(OptimizeTest, ValidationRejectsBadOptions) {
  OptimizeOptions o;
  o.global_algorithm = "LD_MMA";  // gradient-based: not accepted
  EXPECT_THROW(Optimize(Quadratic(), o), InputError);
  o = {};
  o.local_algorithm = "GN_CRS2_LM";
  EXPECT_THROW(Optimize(Quadratic(), o), InputError);
  o = {};
  o.constraints = ConstraintMode::kNlopt;  // MLSL (the default) cannot take NLopt constraints
  EXPECT_THROW(Optimize(ConstrainedQuadratic(), o), InputError);
  o = {};
  o.global_evals = 0;
  EXPECT_THROW(Optimize(Quadratic(), o), InputError);
  Problem p = Quadratic();
  p.x0 = {9, 0, 0};  // outside the box
  EXPECT_THROW(Optimize(p, OptimizeOptions{}), InputError);
  p = Quadratic();
  p.upper[1] = p.lower[1];
  EXPECT_THROW(Optimize(p, OptimizeOptions{}), InputError);
}

// A valley flat along x1 to 1e-4 of the cost: every point with x0 = 0.3 costs 1 within 1e-4, and
// the tie key (x1: "aggressiveness") prefers small x1. With a 1 % tie tolerance the result is the
// evaluated near-optimal point of the smallest x1; without one, the lowest cost.
Problem FlatValley() {
  Problem p;
  p.lower = {0, 0};
  p.upper = {1, 1};
  p.x0 = {0.9, 0.9};
  p.objective = [](const std::vector<double>& x) {
    Evaluation e{1.0 + (x[0] - 0.3) * (x[0] - 0.3) + 1e-4 * (x[1] - 0.8) * (x[1] - 0.8), {}, {}};
    e.tie_keys = {x[1]};
    return e;
  };
  return p;
}

TEST(OptimizeTest, TiesWithinToleranceGoToTheSmallestTieKey) {
  OptimizeOptions o;
  o.global_evals = 200;
  o.local_evals = 100;
  const OptimizeResult lowest = Optimize(FlatValley(), o);
  EXPECT_FALSE(lowest.tie_broken);
  EXPECT_NEAR(lowest.x[1], 0.8, 0.05);  // the lowest cost sits at x1 = 0.8
  o.tie_tolerance_rel = 0.01;
  const OptimizeResult tied = Optimize(FlatValley(), o);
  EXPECT_TRUE(tied.tie_broken);
  EXPECT_EQ(tied.lowest_x, lowest.x);  // same search, same lowest point
  EXPECT_LE(tied.best.cost, tied.lowest.cost * 1.01);
  EXPECT_LT(tied.x[1], 0.2);  // the flat direction was resolved toward small x1
  // It is the smallest x1 among the near-optimal points the search evaluated.
  for (const auto& x : tied.near_optimal) {
    const double f = 1.0 + (x[0] - 0.3) * (x[0] - 0.3) + 1e-4 * (x[1] - 0.8) * (x[1] - 0.8);
    if (f <= tied.lowest.cost * 1.01) {
      EXPECT_GE(x[1], tied.x[1]);
    }
    EXPECT_LE(f, tied.lowest.cost * 1.01 * (1 + 1e-6));  // 6 digits: the cost the search saw
  }
  EXPECT_GT(tied.near_optimal.size(), 10u);
}

// A perturbation in the 15th digit of the objective (what a plant equal to 15 digits gives) does
// not change a single decision of the search once it sees 6 significant digits.
TEST(OptimizeTest, CostDigitsMakeTheSearchBlindToThe15thDigit) {
  OptimizeOptions o;
  o.global_evals = 300;
  o.local_evals = 100;
  o.cost_digits = 6;
  o.tie_tolerance_rel = 0.01;
  Problem a = FlatValley();
  Problem b = FlatValley();
  b.objective = [](const std::vector<double>& x) {
    Evaluation e = FlatValley().objective(x);
    e.cost *= 1 + 3e-15;
    return e;
  };
  const OptimizeResult ra = Optimize(a, o), rb = Optimize(b, o);
  EXPECT_EQ(ra.x, rb.x);
  EXPECT_EQ(ra.evaluations, rb.evaluations);
  // The cost the search saw has 6 significant digits.
  char digits6[32];
  std::snprintf(digits6, sizeof digits6, "%.5e", ra.best.cost);
  EXPECT_EQ(ra.best.cost, std::strtod(digits6, nullptr));
}

TEST(OptimizeTest, ConstraintResolutionNeverMakesAViolationFeasible) {
  Problem p = Quadratic();
  p.num_constraints = 1;
  p.objective = [](const std::vector<double>& x) {
    return Evaluation{x[0] * x[0] + 1.0, {1e-9 - x[0] * 0.0}, {}};  // violated by 1e-9 everywhere
  };
  OptimizeOptions o;
  o.global_evals = 20;
  o.local_evals = 10;
  o.constraint_resolution = 1e-6;
  const OptimizeResult r = Optimize(p, o);
  EXPECT_FALSE(r.feasible);
  EXPECT_EQ(r.best.constraints[0], 1e-6);  // rounded up
  EXPECT_TRUE(r.near_optimal.empty());
}

TEST(OptimizeTest, ObjectiveExceptionPropagatesAfterStopping) {
  Problem p = Quadratic();
  p.objective = [](const std::vector<double>&) -> Evaluation { throw std::runtime_error("boom"); };
  EXPECT_THROW(Optimize(p, OptimizeOptions{}), std::runtime_error);
}

}  // namespace
}  // namespace pneutune::tune
