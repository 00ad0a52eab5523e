// SPDX-License-Identifier: MIT
// Tests of tune/deploy_check.h on logs the closed-loop simulator makes in memory: the right
// controller agrees, one constant off parts at the first sample where the u differ, a log at
// another period is flagged, a float firmware agrees within the measured bound, and the refusals.

#include "pneutune/tune/deploy_check.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "pneutune/io/error.h"
#include "pneutune/io/params_json.h"
#include "pneutune/sim/closed_loop.h"
#include "pneutune/tune/deploy_report.h"

namespace pneutune::tune {
namespace {

const std::string kSrc = PNEUTUNE_SOURCE_DIR;

PlantParams<double> Plant() { return ReadPlantFile(kSrc + "/data/plants/paper-table2.json").params; }

GainsFile Gains(const std::string& file) { return ReadGainsFile(kSrc + "/data/gains/" + file); }

Experiment ShortRun(double dt = 1e-4) {
  Experiment x;
  x.dt = dt;
  x.duration = 0.5;
  x.step_time = 0.2;
  return x;
}

// The log `simulate --as-log` writes (t, r, u, y_meas), in memory and at full precision.
LogData SimLog(const ControllerSpec& spec, const Experiment& x) {
  VectorTrace trace;
  const ClosedLoopResult res = RunClosedLoop(Plant(), Plant(), spec, x, &trace);
  EXPECT_FALSE(res.diverged) << res.message;
  LogData log;
  log.path = "sim.csv";
  for (const TraceRow& row : trace.rows) {
    log.t.push_back(row.t);
    log.r.push_back(row.r);
    log.u.push_back(row.u);
    log.y.push_back(row.y_meas);
  }
  log.median_dt = x.dt;
  return log;
}

DeployCheckOptions AtReference() {
  DeployCheckOptions o;
  o.reset_at_reference = true;  // simulate resets its controller at the reference
  return o;
}

TEST(CheckDeploy, TheRightControllerAgreesExactly) {
  for (const char* file : {"default-ppc-smc.json", "start-pi-d.json", "start-pdd2.json"}) {
    const GainsFile g = Gains(file);
    const LogData log = SimLog(g.spec, ShortRun());
    const DeployCheckResult r = CheckDeploy(log, g, Plant(), Plant(), AtReference());
    EXPECT_EQ(r.verdict, DeployVerdict::kAgrees) << file << "\n" << DeployCheckText(r);
    EXPECT_EQ(r.u.max_abs_du, 0.0) << file;
    EXPECT_FALSE(r.rate_mismatch) << file;
    EXPECT_TRUE(r.behaves) << file;
    EXPECT_DOUBLE_EQ(r.step_time, 0.2);
    EXPECT_DOUBLE_EQ(r.step, 1e-3);
  }
}

TEST(CheckDeploy, OneConstantOffPartsAtTheFirstDifferentU) {
  const GainsFile g = Gains("default-ppc-smc.json");
  GainsFile off = g;
  std::get<PpcSmcGains>(off.spec.gains).K *= 1.01;
  const LogData right = SimLog(g.spec, ShortRun());
  const LogData wrong = SimLog(off.spec, ShortRun());
  std::size_t first = 0;
  while (first < right.size() && right.u[first] == wrong.u[first]) ++first;
  ASSERT_LT(first, right.size());
  const DeployCheckResult r = CheckDeploy(wrong, g, Plant(), Plant(), AtReference());
  EXPECT_EQ(r.verdict, DeployVerdict::kControllerDiffers);
  EXPECT_TRUE(r.u.differs);
  EXPECT_EQ(r.u.first_index, first);
  EXPECT_DOUBLE_EQ(r.u.first_t, wrong.t[first]);
  EXPECT_NE(DeployCheckText(r).find("controller DIFFERS at sample " + std::to_string(first)),
            std::string::npos);
}

TEST(CheckDeploy, ALogAtTwiceThePeriodIsFlaggedWithBothPeriods) {
  const GainsFile g = Gains("default-ppc-smc.json");  // untuned: the default 1e-4 s
  const LogData log = SimLog(g.spec, ShortRun(2e-4));
  const DeployCheckResult r = CheckDeploy(log, g, Plant(), Plant(), AtReference());
  EXPECT_EQ(r.verdict, DeployVerdict::kControllerDiffers);
  EXPECT_TRUE(r.rate_mismatch);
  EXPECT_TRUE(r.matches_at_log_rate);
  EXPECT_DOUBLE_EQ(r.controller_dt, 1e-4);
  EXPECT_EQ(r.dt_source, "the experiment default");
  const std::string text = DeployCheckText(r);
  EXPECT_NE(text.find("sampled every 0.0002 s (5000 Hz) but the controller was built for 0.0001 s"),
            std::string::npos)
      << text;
}

TEST(CheckDeploy, TheTunedPeriodComesFromTheTuningSection) {
  GainsFile g = Gains("default-ppc-smc.json");
  g.extra["tuning"] = {{"experiment", {{"dt_s", 2e-4}}}};
  const LogData log = SimLog(g.spec, ShortRun(2e-4));
  const DeployCheckResult r = CheckDeploy(log, g, Plant(), Plant(), AtReference());
  EXPECT_EQ(r.verdict, DeployVerdict::kAgrees) << DeployCheckText(r);
  EXPECT_NE(r.dt_source.find("tuning.experiment.dt_s"), std::string::npos);
  g.extra["tuning"]["experiment"]["dt_s"] = -1.0;
  EXPECT_THROW(CheckDeploy(log, g, Plant(), Plant(), AtReference()), InputError);
}

TEST(CheckDeploy, AFloatFirmwareAgreesWithinTheMeasuredBound) {
  // Each u of a double run rounded to float (the log of the exported float C controller itself is
  // checked in tests/cli/check_deploy_float.cmake).
  const GainsFile g = Gains("default-ppc-smc.json");
  LogData log = SimLog(g.spec, ShortRun());
  double max_rounding = 0.0;
  for (double& u : log.u) {
    const double f = static_cast<float>(u);
    max_rounding = std::max(max_rounding, std::abs(f - u));
    u = f;
  }
  ASSERT_GT(max_rounding, 0.0);
  DeployCheckOptions o = AtReference();
  o.precision = FirmwarePrecision::kFloat;
  const DeployCheckResult r = CheckDeploy(log, g, Plant(), Plant(), o);
  EXPECT_EQ(r.verdict, DeployVerdict::kAgrees) << DeployCheckText(r);
  EXPECT_GT(r.tolerance.float_bound, max_rounding);
  EXPECT_NEAR(r.u.max_abs_du, max_rounding, 1e-12);
  // The same log claimed to be a double firmware's: the float rounding is far beyond its digits.
  const DeployCheckResult d = CheckDeploy(log, g, Plant(), Plant(), AtReference());
  EXPECT_EQ(d.verdict, DeployVerdict::kControllerDiffers);
}

TEST(CheckDeploy, ASmoothStepUsesTheSimulatorsQuintic) {
  const GainsFile g = Gains("default-ppc-smc.json");
  Experiment x = ShortRun();
  x.shape = ReferenceShape::kSmoothStep;
  const LogData log = SimLog(g.spec, x);
  DeployCheckOptions o = AtReference();
  o.reference = ReferenceShape::kSmoothStep;
  const DeployCheckResult r = CheckDeploy(log, g, Plant(), Plant(), o);
  EXPECT_EQ(r.verdict, DeployVerdict::kAgrees) << DeployCheckText(r);
  EXPECT_DOUBLE_EQ(r.step_time, 0.2);
  // Checked as a step (ṙ = r̈ = 0), the controller parts during the ramp.
  const DeployCheckResult s = CheckDeploy(log, g, Plant(), Plant(), AtReference());
  EXPECT_TRUE(s.u.differs);
}

TEST(CheckDeploy, Refusals) {
  const GainsFile g = Gains("default-ppc-smc.json");
  const LogData log = SimLog(g.spec, ShortRun());
  LogData no_r = log;
  no_r.r.clear();
  EXPECT_THROW(CheckDeploy(no_r, g, Plant(), Plant(), AtReference()), InputError);
  LogData flat = log;
  std::fill(flat.r.begin(), flat.r.end(), 0.0);
  EXPECT_THROW(CheckDeploy(flat, g, Plant(), Plant(), AtReference()), InputError);
  DeployCheckOptions o = AtReference();
  o.reference = ReferenceShape::kTrajectory;
  EXPECT_THROW(CheckDeploy(log, g, Plant(), Plant(), o), InputError);
  o = AtReference();
  o.dt = 0.0;
  EXPECT_THROW(CheckDeploy(log, g, Plant(), Plant(), o), InputError);
  o = AtReference();
  o.step_time = 7.0;
  EXPECT_THROW(CheckDeploy(log, g, Plant(), Plant(), o), InputError);
}

TEST(DeployCheckJson, HasTheVerdictAndNoNonFiniteNumbers) {
  const GainsFile g = Gains("default-ppc-smc.json");
  GainsFile off = g;
  std::get<PpcSmcGains>(off.spec.gains).K *= 1.01;
  const DeployCheckResult r = CheckDeploy(SimLog(off.spec, ShortRun()), g, Plant(), Plant(), AtReference());
  const nlohmann::json j = DeployCheckJson(r);
  EXPECT_EQ(j["verdict"], "controller differs");
  EXPECT_EQ(j["u"]["first_difference"]["sample"], r.u.first_index);
  const std::string text = j.dump();
  EXPECT_EQ(text.find("nan"), std::string::npos);
  EXPECT_EQ(text.find("inf"), std::string::npos);
}

}  // namespace
}  // namespace pneutune::tune
