// SPDX-License-Identifier: MIT
// Fit: options, bad logs, identifiability reporting, robust loss, decimation, validation, output.
// Small problems (one or two 1.5 s logs, few free parameters) so the file runs in seconds; the
// golden three-log fits are in fit_golden_test.cpp and fit_golden_closed_loop_test.cpp.

#include "pneutune/identify/fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pneutune/io/error.h"
#include "synthetic_logs.h"

namespace pneutune {
namespace {

using testing::GoldenTruth;
using testing::OpenLoopLog;
using testing::ShortProbingLog;
using testing::StepPulses;

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// The starting plant: the truth with the free parameters reset to Table 2, so each test measures
// the fit of those parameters alone and not the error of the ones held.
PlantParams<double> InitFrom(const PlantParams<double>& truth, const std::vector<std::string>& free) {
  PlantParams<double> init = truth;
  const PlantParams<double> table2;
  for (const auto& k : free)
    SetFreeKeyValue(init, CanonicalFreeKey(k, "test"), FreeKeyValue(table2, CanonicalFreeKey(k, "test")));
  return init;
}

FitOptions Quick(std::vector<std::string> free) {
  FitOptions o;
  o.free = std::move(free);
  return o;
}

TEST(FitOptions, ValidateNamesTheOption) {
  FitOptions o;
  o.segment_length = -1;
  EXPECT_NE(ErrorOf([&] { o.Validate(); }).find("segment_length"), std::string::npos);
  o = FitOptions{};
  o.decimation = 0;
  EXPECT_NE(ErrorOf([&] { o.Validate(); }).find("decimation"), std::string::npos);
  o = FitOptions{};
  o.loss_scale = 0;
  EXPECT_NE(ErrorOf([&] { o.Validate(); }).find("loss_scale"), std::string::npos);
  o = FitOptions{};
  o.free = {};
  EXPECT_NE(ErrorOf([&] { o.Validate(); }).find("at least one"), std::string::npos);
  o.free = {"sigma2", "bogus"};
  EXPECT_NE(ErrorOf([&] { o.Validate(); }).find("'bogus'"), std::string::npos);
  o.free = {"sigma2"};
  o.bounds["Fc"] = {0.1, 1.0};
  EXPECT_NE(ErrorOf([&] { o.Validate(); }).find("--bound Fc"), std::string::npos);
  o = FitOptions{};
  o.sim.max_step = 0;
  EXPECT_NE(ErrorOf([&] { o.Validate(); }).find("max_step"), std::string::npos);
}

TEST(FitBadLogs, ClearMessagesNoCrash) {
  const PlantParams<double> init;
  const FitOptions o = Quick({"sigma2", "K_air"});
  LogData flat = ShortProbingLog(GoldenTruth(), 1);
  std::fill(flat.u.begin(), flat.u.end(), 0.2);
  flat.path = "flat.csv";
  const std::string e1 = ErrorOf([&] { Fit({flat}, init, o); });
  EXPECT_NE(e1.find("flat.csv"), std::string::npos) << e1;
  EXPECT_NE(e1.find("no excitation"), std::string::npos) << e1;

  LogData shorty = ShortProbingLog(GoldenTruth(), 1);
  shorty.t.resize(40);
  shorty.u.resize(40);
  shorty.y.resize(40);
  EXPECT_NE(ErrorOf([&] { Fit({shorty}, init, o); }).find("too short"), std::string::npos);

  // A 1 mV command never breaks the stage away (12 mV of u is Fs): y moves by far less than 10 µm.
  LogData stuck = OpenLoopLog(
      GoldenTruth(), [](double t) { return t > 0.5 ? 1e-3 : 0.0; }, 1.0, 1e-4, 0.0, 1);
  EXPECT_NE(ErrorOf([&] { Fit({stuck}, init, o); }).find("does not move"), std::string::npos);

  LogData nan = ShortProbingLog(GoldenTruth(), 1);
  nan.y[500] = std::nan("");
  EXPECT_NE(ErrorOf([&] { Fit({nan}, init, o); }).find("not finite"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { Fit({}, init, o); }).find("no logs"), std::string::npos);
}

TEST(FitBadLogs, ModelThatCannotFollowFailsWithAMessage) {
  // y is a 3 Hz sine unrelated to u (whose pulses would move the stage by millimetres): no
  // parameter set explains it, so the free-run fit stays far below 50 % and the fit fails.
  LogData log = ShortProbingLog(GoldenTruth(), 2);
  for (std::size_t k = 0; k < log.size(); ++k) log.y[k] = 2e-3 * std::sin(2 * M_PI * 3.0 * log.t[k]);
  log.path = "unrelated.csv";
  FitOptions o = Quick({"sigma2", "K_air", "u_bias"});
  o.max_iterations = 30;
  const FitResult r = Fit({log}, PlantParams<double>{}, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("unrelated.csv"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("does not follow"), std::string::npos) << r.message;
  ASSERT_EQ(r.logs.size(), 1u);
  EXPECT_LT(r.logs[0].fit_percent, 50.0);
}

TEST(FitBadLogs, DivergingStartIsReportedNotThrown) {
  // A 15 g stage on almost no viscous friction, K_air 70 times too large (still within the plant
  // file's limit of 16 MPa at 5 V): 0.5 V drives it past the simulator's 100 m/s limit. (K_air
  // 4.2e8 once did it alone; it is now refused as an implausible plant before any fit.)
  PlantParams<double> init;
  init.valve.K_air = 3e6;
  init.stage.m = 0.015;
  init.friction.sigma2 = 1e-3;
  const FitResult r = Fit({ShortProbingLog(GoldenTruth(), 3)}, init, Quick({"K_air"}));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("cannot be simulated"), std::string::npos) << r.message;
}

TEST(FitIdentifiability, ForceScaleAmbiguityIsNamed) {
  // S_d and K_air enter only as the product 4·S_d·K_air: freeing both leaves one direction the
  // logs cannot see. The report must name them instead of failing.
  const std::vector<std::string> free = {"sigma2", "S_d", "K_air"};
  PlantParams<double> init = InitFrom(GoldenTruth(), free);
  init.stage.S_d *= 1.2;  // start the product 4·S_d·K_air away from the truth too
  const FitResult r = Fit({ShortProbingLog(GoldenTruth(), 4)}, init, Quick(free));
  ASSERT_TRUE(r.ok) << r.message;
  auto find = [&](const std::string& k) {
    for (const auto& e : r.estimates) {
      if (e.key == k) return e;
    }
    return ParameterEstimate{};
  };
  EXPECT_FALSE(find("S_d").determined);
  EXPECT_FALSE(find("K_air").determined);
  EXPECT_TRUE(find("sigma2").determined);
  EXPECT_NE(find("K_air").note.find("S_d"), std::string::npos) << find("K_air").note;
  // The product is still fitted: 4·S_d·K_air of the truth (m is fixed, so the force scale is set).
  const double prod = r.params.stage.S_d * r.params.valve.K_air;
  // The product's relative standard error with 1 µm noise is ~1e-4 (K_air's in the golden fits):
  // 1e-3 is 10 of them.
  EXPECT_NEAR(prod / (198e-6 * 3.15e4), 1.0, 1e-3);
  EXPECT_NE(FormatFitReport(r).find("NOT DETERMINED"), std::string::npos);
}

TEST(FitIdentifiability, StribeckVelocityWithoutStribeckDropIsNamed) {
  // With Fs = Fc (ΔF fixed at 0) the Stribeck term vanishes and vs has no effect at all.
  // (Only the film state h, which relaxes to h_ss = 0, couples vs to y at all.)
  PlantParams<double> truth = GoldenTruth();
  truth.friction.Fs = truth.friction.Fc;
  const std::vector<std::string> free = {"sigma2", "K_air", "vs"};
  PlantParams<double> init = InitFrom(truth, free);
  const FitResult r = Fit({ShortProbingLog(truth, 5)}, init, Quick(free));
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(r.undetermined, (std::vector<std::string>{"vs"}));
  EXPECT_FALSE(r.estimates[2].note.empty());
  // Either no standard error at all, or one larger than the parameter itself.
  EXPECT_FALSE(r.estimates[2].std_error < r.estimates[2].value) << r.estimates[2].std_error;
  EXPECT_TRUE(r.estimates[0].determined);
  EXPECT_TRUE(std::isfinite(r.estimates[0].std_error));
}

TEST(FitRobustLoss, HuberResistsLvdtSpikes) {
  // 30 spikes of +0.3 mm (LVDT glitches) on a log with 1 µm noise. The plain least-squares fit is
  // pulled by them; the Huber fit (threshold 5 µm = 5 σ of the noise) is not.
  const PlantParams<double> truth = GoldenTruth();
  LogData log = ShortProbingLog(truth, 6);
  std::mt19937_64 rng(42);
  std::uniform_int_distribution<std::size_t> pick(0, log.size() - 1);
  for (int i = 0; i < 30; ++i) log.y[pick(rng)] += 3e-4;
  const std::vector<std::string> free = {"sigma2", "K_air", "u_bias"};
  const PlantParams<double> init = InitFrom(truth, free);
  FitOptions plain = Quick(free);
  FitOptions huber = plain;
  huber.loss = RobustLoss::kHuber;
  huber.loss_scale = 5e-6;
  const FitResult a = Fit({log}, init, plain);
  const FitResult b = Fit({log}, init, huber);
  ASSERT_TRUE(b.ok) << b.message;
  const double err_plain = std::abs(a.params.valve.u_bias - truth.valve.u_bias);
  const double err_huber = std::abs(b.params.valve.u_bias - truth.valve.u_bias);
  // With Huber, u_bias comes back to within 4 standard errors of the spike-free fit (its standard
  // error with 1 µm noise is ~1e-6 V); the spikes move the plain fit by several times more.
  EXPECT_LT(err_huber, 4.0 * b.estimates[2].std_error);
  EXPECT_GT(err_plain, 3.0 * err_huber);
}

TEST(FitDecimation, EveryTenthSampleGivesTheSameEstimate) {
  const PlantParams<double> truth = GoldenTruth();
  const LogData log = ShortProbingLog(truth, 7);
  const std::vector<std::string> free = {"sigma2", "K_air", "T_air", "u_bias"};
  FitOptions full = Quick(free);
  FitOptions dec = full;
  dec.decimation = 10;
  const FitResult a = Fit({log}, InitFrom(truth, free), full);
  const FitResult b = Fit({log}, InitFrom(truth, free), dec);
  ASSERT_TRUE(a.ok && b.ok);
  for (std::size_t i = 0; i < a.estimates.size(); ++i) {
    // Decimation by 10 keeps 1/10 of the noise samples: standard errors grow by sqrt(10) ≈ 3.2,
    // so the two estimates differ by a few standard errors of the decimated fit at most.
    EXPECT_NEAR(a.estimates[i].value, b.estimates[i].value, 4.0 * b.estimates[i].std_error)
        << a.estimates[i].key;
    EXPECT_GT(b.estimates[i].std_error, 2.0 * a.estimates[i].std_error) << a.estimates[i].key;
  }
}

TEST(FitDecimation, FewerResidualsThanUnknownsIsRefused) {
  // A 1.5 s log at 10 kHz (15001 samples) keeps 2 y residuals at --decimate 100000 (its first and
  // last sample), and 6 at 3000: neither is more than 4 free parameters + 3 initial-state values,
  // so the fit would interpolate them (cost 0) instead of estimating anything.
  const PlantParams<double> truth = GoldenTruth();
  LogData log = ShortProbingLog(truth, 7);
  log.path = "probe.csv";
  const std::vector<std::string> free = {"sigma2", "K_air", "T_air", "u_bias"};
  for (const int k : {100000, 3000}) {
    FitOptions o = Quick(free);
    o.decimation = k;
    const std::string e = ErrorOf([&] { Fit({log}, InitFrom(truth, free), o); });
    EXPECT_NE(e.find("--decimate " + std::to_string(k) + ":"), std::string::npos) << e;
    EXPECT_NE(e.find("probe.csv"), std::string::npos) << e;
    EXPECT_NE(e.find("7 unknowns"), std::string::npos) << e;
  }
}

TEST(FitVerdict, NothingDeterminedIsNeverOk) {
  // A fit that converged and explains its log to the floor, but determines none of its
  // parameters (what a decimation to a handful of residuals gave: cost 0, σ̂ = 0).
  FitResult r;
  r.ok = true;
  r.termination = "CONVERGENCE: Gradient tolerance reached.";
  r.logs.resize(1);
  r.logs[0].floor_ratio = 1.0;
  for (const char* key : {"sigma2", "Fc"}) {
    ParameterEstimate e;
    e.key = key;
    e.determined = false;
    e.note = "covariance not available";
    r.estimates.push_back(e);
  }
  JudgeFit(r);
  EXPECT_EQ(r.verdict, FitVerdict::kNotTrusted);
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_NE(r.problems[0].find("none of the 2 free parameters is determined"), std::string::npos)
      << r.problems[0];
  // One determined parameter is enough: the others are reported, but do not withhold "ok".
  r.estimates[0].determined = true;
  JudgeFit(r);
  EXPECT_EQ(r.verdict, FitVerdict::kOk);
}

TEST(FitValidation, HeldOutLogAndOutputSection) {
  const PlantParams<double> truth = GoldenTruth();
  const std::vector<std::string> free = {"sigma2", "K_air", "T_air", "Fc", "u_bias"};
  const FitResult r =
      Fit({ShortProbingLog(truth, 8), ShortProbingLog(truth, 9, -0.4)}, InitFrom(truth, free), Quick(free));
  ASSERT_TRUE(r.ok) << r.message;
  for (const auto& l : r.logs) {
    EXPECT_GT(l.fit_percent, 99.5);
    EXPECT_LT(l.rms, 1.1e-6);  // the noise is 1 µm RMS; fitting 5 parameters barely lowers it
  }
  // A held-out log with a different drive: the fitted model explains it to the noise level.
  const LogFitStats v = ScoreLog(ShortProbingLog(truth, 10, 0.7), r.params, Quick({"sigma2"}));
  EXPECT_TRUE(v.free_run_ok);
  EXPECT_GT(v.fit_percent, 99.5);
  EXPECT_LT(v.rms, 2e-6);  // 1 µm noise, a fitted model: RMS within 2 × the noise
  const nlohmann::json j = FitSectionJson(r, "pneutune-identify test");
  for (const char* key : {"free", "estimates", "standard_errors", "correlation", "logs", "termination",
                          "date", "tool", "cost", "iterations", "undetermined"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["free"].size(), 5u);
  EXPECT_EQ(j["correlation"]["matrix"].size(), 5u);
  EXPECT_NEAR(j["correlation"]["matrix"][1][1].get<double>(), 1.0, 1e-12);
  const std::string report = FormatFitReport(r);
  EXPECT_NE(report.find("95 % interval"), std::string::npos);
  EXPECT_NE(report.find("correlation"), std::string::npos);
}

TEST(FitStages, FilmParametersGetTheirOwnLastStage) {
  const std::vector<std::string> free = {"sigma2", "K_air", "vb"};
  const FitResult r = Fit({ShortProbingLog(GoldenTruth(), 11)}, InitFrom(GoldenTruth(), free), Quick(free));
  ASSERT_TRUE(r.ok) << r.message;
  // The plan's stages, without the contests around them (design-start race heats, pole swaps).
  std::vector<std::string> names;
  for (const auto& s : r.stages) {
    if (s.name.find("(race: ") == std::string::npos && s.name.rfind("pole swap", 0) != 0)
      names.push_back(s.name);
  }
  ASSERT_GE(names.size(), 2u);
  EXPECT_EQ(names[0], "1/2 valve+viscous+Coulomb");
  EXPECT_EQ(names.back(), "2/2 +film");
  // vb moves friction by at most Fs − Fc = 15 mN: the report must say whether it is seen; either
  // way the stage ran and the determined parameters are at the truth (4 standard errors).
  EXPECT_NEAR(r.params.friction.sigma2, 226.0, 4.0 * r.estimates[0].std_error);
}

TEST(FitPercent, Definition) {
  const std::vector<double> y = {0.0, 1.0, 2.0, 3.0};
  EXPECT_DOUBLE_EQ(FitPercent(y, y), 100.0);
  const std::vector<double> mean(4, 1.5);
  EXPECT_NEAR(FitPercent(y, mean), 0.0, 1e-12);  // predicting the mean scores 0 %
  std::vector<double> bad = y;
  bad[2] = std::nan("");
  EXPECT_TRUE(std::isnan(FitPercent(y, bad)));
}

TEST(FitPercent, ConstantSignalHasNone) {
  // 0.001 summed 2000 times is not 2 exactly: y − mean is a few ulp, not 0, and dividing by its
  // square gave −1e15 %. A constant y, zero or not, has no fit %.
  std::vector<double> y_hat(2000);
  for (std::size_t k = 0; k < y_hat.size(); ++k) y_hat[k] = 1e-6 * static_cast<double>(k % 7);
  EXPECT_TRUE(std::isnan(FitPercent(std::vector<double>(2000, 0.001), y_hat)));
  EXPECT_TRUE(std::isnan(FitPercent(std::vector<double>(2000, 0.0), y_hat)));
  EXPECT_TRUE(std::isnan(FitPercent(std::vector<double>(2000, -3.7), y_hat)));
  // A real variation, however small against the offset (1 nm steps at 1 mm), still has one.
  std::vector<double> y(2000, 0.001);
  for (std::size_t k = 1000; k < y.size(); ++k) y[k] += 1e-9;
  EXPECT_DOUBLE_EQ(FitPercent(y, y), 100.0);
}

}  // namespace
}  // namespace pneutune
