// SPDX-License-Identifier: MIT
// The tuner end to end on the real closed loop. Unit tests use a short experiment (0.6 s, step at
// 0.2 s) and small budgets; one test runs the default experiment for the acceptance figure.

#include "pneutune/tune/tuner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "pneutune/io/error.h"
#include "pneutune/io/params_json.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/stop_signal.h"

namespace pneutune::tune {
namespace {

// Table 2 with the working SI reading b0 = 20 (the library default).
ControllerSpec Table2Working() { return DefaultSpec("ppc-smc"); }

TuneOptions ShortOptions(const ControllerSpec& base) {
  TuneOptions o;
  o.base = base;
  o.experiment.duration = 0.6;
  o.experiment.step_time = 0.2;
  o.experiment.metrics.steady_window = 0.1;
  o.optimizer.global_evals = 120;
  o.optimizer.local_evals = 40;
  o.threads = 2;
  return o;
}

std::string Scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "pneutune_tuner_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

TEST(TunerTest, PpcSmcImprovesAndKeepsTheStructuralConstraints) {
  const PlantParams<double> plant;
  const TuneResult r = Tune(plant, plant, ShortOptions(Table2Working()));
  EXPECT_TRUE(r.optimization.feasible);
  EXPECT_LT(r.best_detail.eval.cost, 0.8 * r.start_detail.eval.cost);  // 160 evaluations find >20 %
  const auto& g = std::get<PpcSmcGains>(r.best.gains);
  EXPECT_LT(g.g_s, g.g_d);
  EXPECT_LT(g.p_inf, g.p0);
  EXPECT_GE(g.p0 * g.sigma_R, 1.1 * 3e-3 * (1 - 1e-12));
  for (const Metrics& m : r.best_detail.metrics) {
    EXPECT_FALSE(m.envelope_violated);
  }
  EXPECT_EQ(r.scenarios.scenarios.size(), 4u);
  // + 1: the start point is evaluated before the global stage.
  EXPECT_EQ(r.optimization.evaluations,
            1 + r.optimization.stages[0].evaluations + r.optimization.stages[1].evaluations);
}

TEST(TunerTest, SameSeedIsBitIdenticalAndThreadCountDoesNotMatter) {
  const PlantParams<double> plant;
  TuneOptions o = ShortOptions(Table2Working());
  o.optimizer.global_evals = 60;
  o.optimizer.local_evals = 20;
  o.threads = 1;
  const TuneResult a = Tune(plant, plant, o);
  o.threads = 2;
  const TuneResult b = Tune(plant, plant, o);
  EXPECT_EQ(a.optimization.x, b.optimization.x);  // bit for bit
  EXPECT_EQ(a.best_detail.eval.cost, b.best_detail.eval.cost);
  EXPECT_EQ(NumericGains(a.best), NumericGains(b.best));
  EXPECT_EQ(a.optimization.evaluations, b.optimization.evaluations);
  // With CRS2's random population the seed matters; the same seed still reproduces.
  o.optimizer.global_algorithm = "GN_CRS2_LM";
  const TuneResult c1 = Tune(plant, plant, o), c2 = Tune(plant, plant, o);
  EXPECT_EQ(c1.optimization.x, c2.optimization.x);
  o.optimizer.seed = 2;
  const TuneResult c = Tune(plant, plant, o);
  EXPECT_NE(c1.optimization.x, c.optimization.x);
}

TEST(TunerTest, BaselinesRunThroughTheSameTuner) {
  const PlantParams<double> plant;
  for (const char* name : {"pi-d", "pdd2"}) {
    TuneOptions o = ShortOptions(DefaultSpec(name));
    o.objective.max_chattering_V_per_s = 0;  // their default gains are far above 1000 V/s
    o.optimizer.global_evals = 80;
    o.optimizer.local_evals = 30;
    const TuneResult r = Tune(plant, plant, o);
    EXPECT_EQ(std::string(r.best.name()), name);
    EXPECT_LE(r.best_detail.eval.cost, r.start_detail.eval.cost) << name;
    EXPECT_EQ(r.space.size(), std::string(name) == "pi-d" ? 5u : 4u) << name;
    EXPECT_TRUE(std::isfinite(r.best_detail.eval.cost));
  }
}

TEST(TunerTest, InterruptedRunResumesFromItsCheckpoint) {
  const PlantParams<double> plant;
  const std::string ckpt = Scratch("resume.json");
  std::filesystem::remove(ckpt);
  TuneOptions o = ShortOptions(Table2Working());
  o.optimizer.global_evals = 100;
  o.optimizer.local_evals = 30;
  o.checkpoint_path = ckpt;
  o.checkpoint_every = 10;
  o.optimizer.progress_interval_s = 0;  // a progress call after every evaluation
  o.optimizer.progress = [](const ProgressInfo& p) {
    if (p.evaluations == 45) RequestStop();
  };
  ClearStop();
  const TuneResult stopped = Tune(plant, plant, o);
  ClearStop();
  ASSERT_TRUE(stopped.optimization.interrupted);
  EXPECT_EQ(stopped.optimization.evaluations, 45u);
  ASSERT_TRUE(std::filesystem::exists(ckpt));

  o.optimizer.progress = nullptr;
  std::string notice;
  o.notify = [&](const std::string& m) { notice = m; };
  const TuneResult resumed = Tune(plant, plant, o);
  EXPECT_TRUE(resumed.optimization.resumed);
  EXPECT_EQ(resumed.optimization.replayed, 45u);
  EXPECT_NE(notice.find("resuming " + ckpt + ": stopped in the global stage after 45 evaluations"),
            std::string::npos)
      << notice;
  ASSERT_EQ(resumed.optimization.stages.size(), 2u);
  EXPECT_EQ(resumed.optimization.stages[0].name, "global");  // the stage it stopped in, resumed

  // Bit for bit the run that was never stopped.
  TuneOptions fresh = o;
  fresh.checkpoint_path.clear();
  const TuneResult uninterrupted = Tune(plant, plant, fresh);
  EXPECT_EQ(resumed.optimization.evaluations, uninterrupted.optimization.evaluations);
  EXPECT_EQ(resumed.optimization.x, uninterrupted.optimization.x);
  EXPECT_EQ(resumed.best_detail.eval.cost, uninterrupted.best_detail.eval.cost);

  // A checkpoint of another problem is refused rather than silently reused, naming the first
  // field that differs: other steps, another reference.
  TuneOptions other = o;
  other.scenarios.steps = {1e-3};
  EXPECT_THROW(Tune(plant, plant, other), InputError);
  other = o;
  other.experiment.shape = ReferenceShape::kSmoothStep;
  try {
    Tune(plant, plant, other);
    ADD_FAILURE() << "a step-run checkpoint was resumed by a smooth-step run";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(ckpt + ": written for another run: problem.experiment.reference: "
                                                "\"step\" in the checkpoint, \"smooth-step\" in this run"),
              std::string::npos)
        << e.what();
  }
}

TEST(TunerTest, RobustScenarioSetAndTuningSection) {
  const PlantParams<double> plant;
  TuneOptions o = ShortOptions(Table2Working());
  o.scenarios.steps = {1e-3, -1e-3};
  o.scenarios.variation = ParseVariation("box:20x3");
  o.optimizer.global_evals = 20;
  o.optimizer.local_evals = 10;
  const TuneResult r = Tune(plant, plant, o);
  EXPECT_EQ(r.scenarios.plants.size(), 4u);  // nominal + 3
  EXPECT_EQ(r.scenarios.scenarios.size(), 8u);
  Provenance p;
  p.plant_path = "plant.json";
  p.tool_version = "test";
  const nlohmann::json t = TuningSection(r, o, p);
  EXPECT_EQ(t.at("per_scenario").size(), 8u);
  EXPECT_EQ(t.at("seed"), 1);
  EXPECT_EQ(t.at("optimizer").at("global"), "GN_MLSL_LDS");
  EXPECT_EQ(t.at("scenarios").at("variation"), "box");
  EXPECT_EQ(t.at("variables").size(), 7u);
  EXPECT_EQ(t.at("best_cost").get<double>(), r.best_detail.eval.cost);
}

// Issue 14: the same logs in another order fit plants equal to 15 digits, and the tuned gains
// moved 16 % on the flat optimum. A plant perturbed in the 15th digit must give the same gains to
// 3 significant digits (the search sees 6 digits of the cost; ties go to the less aggressive).
TEST(TunerTest, PlantPerturbedIn15thDigitGivesTheSameGains) {
  const PlantParams<double> plant =
      ReadPlantFile(std::string(PNEUTUNE_SOURCE_DIR) + "/data/plants/lab-stage-true.json").params;
  PlantParams<double> perturbed = plant;
  for (const char* key : {"sigma0", "sigma2", "Fc", "T_air", "K_air"}) {
    PlantParamRef(perturbed, PlantParamIndex(key)) *= 1 + 4e-15;
  }
  ASSERT_NE(perturbed.friction.sigma0, plant.friction.sigma0);
  // 1 s runs and 400 + 150 evaluations: with all digits of the cost the two searches part
  // (K 71.64 vs 71.79, g_d 10.98 vs 11.04 when this test was written); with 6 they do not.
  TuneOptions o = ShortOptions(Table2Working());
  o.experiment.duration = 1.0;
  o.experiment.step_time = 0.3;
  o.experiment.metrics.steady_window = 0.2;
  o.optimizer.global_evals = 400;
  o.optimizer.local_evals = 150;
  const TuneResult a = Tune(plant, plant, o), b = Tune(perturbed, perturbed, o);
  ASSERT_TRUE(a.optimization.feasible);
  const GainMap ga = NumericGains(a.best), gb = NumericGains(b.best);
  for (const auto& [key, value] : ga) {
    EXPECT_NEAR(gb.at(key), value, 5e-4 * std::abs(value)) << key;
  }
  EXPECT_NEAR(b.best_detail.eval.cost, a.best_detail.eval.cost, 1e-9 * a.best_detail.eval.cost);

  // The tuning section says how flat the optimum is and how the tie was broken.
  const nlohmann::json t = TuningSection(a, o, Provenance{});
  const nlohmann::json& f = t.at("flatness");
  EXPECT_EQ(f.at("tolerance_rel").get<double>(), 0.01);
  EXPECT_GE(f.at("points").get<std::size_t>(), 1u);
  EXPECT_EQ(f.at("variables").size(), a.space.size());
  for (const auto& [name, v] : f.at("variables").items()) {
    EXPECT_LE(v.at("min").get<double>(), v.at("max").get<double>()) << name;
    EXPECT_GE(v.at("spread_rel").get<double>(), 0.0) << name;
  }
  const nlohmann::json& tie = f.at("tie_break");
  EXPECT_LE(tie.at("chosen_chattering_V_per_s").get<double>(),
            tie.at("lowest_cost_chattering_V_per_s").get<double>());
  EXPECT_LE(tie.at("chosen_cost").get<double>(), 1.01 * tie.at("lowest_cost").get<double>());
}

// The same four logs in another order fit plants that agree to 11-15 digits (vs to 2e-11): the
// tuner's plant, rounded to 1e-3 of each standard error, is then the same bit for bit.
TEST(TunerTest, ResolvedPlantMakesFitsEqualWithinNoiseIdentical) {
  const PlantParams<double> a =
      ReadPlantFile(std::string(PNEUTUNE_SOURCE_DIR) + "/data/plants/lab-stage-true.json").params;
  PlantParams<double> b = a;
  PlantParamRef(b, PlantParamIndex("vs")) *= 1 + 2e-11;
  PlantParamRef(b, PlantParamIndex("sigma0")) *= 1 + 3e-14;
  PlantParamRef(b, PlantParamIndex("m")) *= 1 + 3e-15;  // no standard error: 10 digits
  const std::vector<std::pair<std::string, double>> se = {{"sigma0", 13.0}, {"vs", 0.0029}, {"dF", 3.5e-4}};
  // The other fit's standard errors differ in the 10th digit: the grid (a power of ten) does not.
  std::vector<std::pair<std::string, double>> se_b = se;
  for (auto& kv : se_b) kv.second *= 1 + 3e-10;
  const PlantParams<double> ra = ResolvedPlant(a, se, 1e-3, 10), rb = ResolvedPlant(b, se_b, 1e-3, 10);
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    EXPECT_EQ(PlantParamRef(ra, i), PlantParamRef(rb, i)) << kPlantParamNames[i].key;
    // Moved by at most half a quantum: 5e-4 standard errors, or 5e-10 relative.
    const double v = PlantParamRef(a, i);
    EXPECT_LE(std::abs(PlantParamRef(ra, i) - v), std::max(0.5e-3 * 13.0, 5e-10 * std::abs(v)))
        << kPlantParamNames[i].key;
  }
  EXPECT_NEAR(ra.friction.vs, a.friction.vs, 0.5e-3 * 0.0029);
}

TEST(TunerTest, InvalidOptionsFailBeforeAnySimulation) {
  const PlantParams<double> plant;
  TuneOptions o = ShortOptions(Table2Working());
  o.optimizer.global_algorithm = "GN_NOPE";
  EXPECT_THROW(Tune(plant, plant, o), InputError);
  o = ShortOptions(Table2Working());
  o.scenarios.steps = {0.05};  // needs p0 >= 0.092 m: fine; 0.08 m would need 0.147 m > 0.1 m
  EXPECT_NO_THROW(DecisionSpace::Make("ppc-smc", NumericGains(o.base), {{}, {}, {}, 0.05, 0, 1.1}));
  o.scenarios.steps = {0.08};
  EXPECT_THROW(Tune(plant, plant, o), InputError);
  o = ShortOptions(Table2Working());
  o.experiment.dt = -1;
  EXPECT_THROW(Tune(plant, plant, o), InputError);
}

}  // namespace
}  // namespace pneutune::tune
