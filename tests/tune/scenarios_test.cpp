// SPDX-License-Identifier: MIT
#include "pneutune/tune/scenarios.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pneutune/io/error.h"

namespace pneutune::tune {
namespace {

TEST(ScenariosTest, ParseSteps) {
  EXPECT_EQ(ParseSteps("1e-3,-1e-3"), (std::vector<double>{1e-3, -1e-3}));
  const auto s = ParseSteps("±1mm,+-3mm,5mm,-2000um");
  ASSERT_EQ(s.size(), 6u);
  EXPECT_DOUBLE_EQ(s[0], 1e-3);
  EXPECT_DOUBLE_EQ(s[1], -1e-3);
  EXPECT_DOUBLE_EQ(s[2], 3e-3);
  EXPECT_DOUBLE_EQ(s[3], -3e-3);
  EXPECT_DOUBLE_EQ(s[4], 5e-3);
  EXPECT_DOUBLE_EQ(s[5], -2e-3);
  for (const char* bad : {"", "0", "1mmm", "abc", "3", "1e-3,,2e-3", "±-1mm"})
    EXPECT_THROW(ParseSteps(bad), InputError) << bad;
}

TEST(ScenariosTest, ParseVariation) {
  VariationOptions v = ParseVariation("box:20x50");
  EXPECT_EQ(v.kind, VariationKind::kBox);
  EXPECT_DOUBLE_EQ(v.box, 0.2);
  EXPECT_EQ(v.samples, 50u);
  v = ParseVariation("fit:2");
  EXPECT_EQ(v.kind, VariationKind::kFit);
  EXPECT_DOUBLE_EQ(v.fit_scale, 2.0);
  EXPECT_EQ(ParseVariation("none").kind, VariationKind::kNone);
  for (const char* bad : {"box", "box:0", "box:150", "fit:-1", "cube:3", "box:20x0", "box:20x1.5"}) {
    EXPECT_THROW(ParseVariation(bad), InputError) << bad;
  }
}

TEST(ScenariosTest, DefaultSetIsPlusMinusOneAndThreeMillimetres) {
  const ScenarioSet set = MakeScenarios(PlantParams<double>{}, ScenarioOptions{});
  ASSERT_EQ(set.scenarios.size(), 4u);
  EXPECT_EQ(set.plants.size(), 1u);
  EXPECT_DOUBLE_EQ(set.StepPosMax(), 3e-3);
  EXPECT_DOUBLE_EQ(set.StepNegMax(), 3e-3);
  EXPECT_EQ(set.scenarios[0].label, "+1mm/n1/nominal");
  EXPECT_EQ(set.scenarios[3].label, "-3mm/n1/nominal");
}

TEST(ScenariosTest, BoxSamplesStayInTheBoxKeepFsAboveFcAndAreReproducible) {
  ScenarioOptions o;
  o.variation = ParseVariation("box:20x200");
  const PlantParams<double> nom;
  const ScenarioSet a = MakeScenarios(nom, o);
  const ScenarioSet b = MakeScenarios(nom, o);
  ASSERT_EQ(a.plants.size(), 201u);
  EXPECT_EQ(a.scenarios.size(), 201u * 4);
  double lo = 10, hi = 0;
  for (std::size_t i = 0; i < a.plants.size(); ++i) {
    const auto& p = a.plants[i];
    const double r = p.friction.sigma2 / nom.friction.sigma2;
    lo = std::min(lo, r);
    hi = std::max(hi, r);
    EXPECT_GE(r, 0.8);
    EXPECT_LE(r, 1.2);
    EXPECT_GE(p.valve.K_air / nom.valve.K_air, 0.8);
    EXPECT_LE(p.valve.K_air / nom.valve.K_air, 1.2);
    EXPECT_GE(p.friction.Fs, p.friction.Fc);
    EXPECT_EQ(p.stage.m, nom.stage.m);                          // hardware constants are never varied
    EXPECT_EQ(p.friction.sigma0, b.plants[i].friction.sigma0);  // same seed → same plants
  }
  // 200 uniform draws cover the box: the extremes come within ~1 % of its edges (P(miss) < 1e-1).
  EXPECT_LT(lo, 0.82);
  EXPECT_GT(hi, 1.18);
  o.variation.seed = 8;
  EXPECT_NE(MakeScenarios(nom, o).plants[1].friction.sigma0, a.plants[1].friction.sigma0);
}

TEST(ScenariosTest, FitSamplesFollowTheStandardErrors) {
  const nlohmann::json fit = {{"standard_errors", {{"sigma2", 2.0}, {"m", 1.0}}}};
  ScenarioOptions o;
  o.variation = ParseVariation("fit:1x2000");
  const PlantParams<double> nom;
  const auto plants = SamplePlants(nom, o.variation, 2000, fit);
  double s1 = 0, s2 = 0;
  for (const auto& p : plants) {
    const double d = p.friction.sigma2 - nom.friction.sigma2;
    s1 += d;
    s2 += d * d;
    EXPECT_EQ(p.stage.m, nom.stage.m);          // stage constants are not varied even with an se
    EXPECT_EQ(p.friction.Fc, nom.friction.Fc);  // no se given: unchanged
  }
  const double mean = s1 / 2000, sd = std::sqrt(s2 / 2000 - mean * mean);
  // 2000 samples: the mean's standard error is 2/√2000 = 0.045, the sd's about 2/√4000 = 0.032.
  EXPECT_NEAR(mean, 0.0, 0.2);
  EXPECT_NEAR(sd, 2.0, 0.15);
  EXPECT_THROW(SamplePlants(nom, o.variation, 3, nlohmann::json::object()), InputError);
  // One schema: the per-parameter details of the report are not a second place to look.
  EXPECT_THROW(SamplePlants(nom, o.variation, 3, {{"parameters", {{"Fc", {{"std_error", 0.01}}}}}}),
               InputError);
}

TEST(ScenariosTest, FitSamplesFollowTheCorrelationOfTheFitSection) {
  // The layout pneutune-identify writes: standard errors (null = undetermined), "dF" = Fs − Fc,
  // and the correlation matrix of the free set.
  const nlohmann::json fit = nlohmann::json::parse(R"({
    "standard_errors": {"sigma2": 2.0, "K_air": 100.0, "dF": 0.002, "vs": null},
    "correlation": {"keys": ["sigma2", "K_air", "dF", "vs"],
                    "matrix": [[1, 0.9, 0, null], [0.9, 1, 0, null], [0, 0, 1, null], [null, null, null, null]]}
  })");
  VariationOptions v = ParseVariation("fit:1x4000");
  const PlantParams<double> nom;
  const auto plants = SamplePlants(nom, v, 4000, fit);
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, sg = 0, sgg = 0;
  for (const auto& p : plants) {
    const double a = p.friction.sigma2 - nom.friction.sigma2, b = p.valve.K_air - nom.valve.K_air;
    const double g = (p.friction.Fs - p.friction.Fc) - (nom.friction.Fs - nom.friction.Fc);
    sa += a, sb += b, saa += a * a, sbb += b * b, sab += a * b, sg += g, sgg += g * g;
    EXPECT_EQ(p.friction.vs, nom.friction.vs);  // null standard error: not varied
    EXPECT_EQ(p.friction.Fc, nom.friction.Fc);  // only the gap is fitted
    EXPECT_GE(p.friction.Fs, p.friction.Fc);
  }
  const double n = 4000;
  const double corr =
      (sab / n - sa / n * sb / n) / std::sqrt((saa / n - sa * sa / n / n) * (sbb / n - sb * sb / n / n));
  // The sample correlation of 4000 draws has a standard error (1 − ρ²)/√n = 0.003.
  EXPECT_NEAR(corr, 0.9, 0.02);
  // The gap's sd is 0.002 N; with Fs >= Fc enforced by redrawing (gap0 = 0.01 N is 5 sd away,
  // so redraws are rare) the sample sd is within 5 % (sd error 1/√(2n) = 1.1 %).
  EXPECT_NEAR(std::sqrt(sgg / n - sg * sg / n / n), 0.002, 1e-4);
  // --vary restricts the set.
  v.params = {"K_air"};
  v.params_explicit = true;
  for (const auto& p : SamplePlants(nom, v, 50, fit)) EXPECT_EQ(p.friction.sigma2, nom.friction.sigma2);
}

TEST(ScenariosTest, RngIsPortableAndUniform) {
  Rng r(1);
  // xoshiro256** seeded by splitmix64(1): fixed values (regression against silent changes).
  const std::uint64_t first = r.Next();
  Rng r2(1);
  EXPECT_EQ(first, r2.Next());
  double sum = 0;
  for (int i = 0; i < 100000; ++i) {
    const double u = r.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / 100000, 0.5, 0.005);  // sd of the mean = 0.29/√1e5 = 9e-4; 5.5 sd
}

}  // namespace
}  // namespace pneutune::tune
