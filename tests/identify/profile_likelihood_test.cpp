// SPDX-License-Identifier: MIT
// Profile-likelihood intervals (profile_likelihood.h): on a well-determined fit they must be the
// Jacobian intervals, each end must lie where the refitted cost has risen by Δ·s², and a bound
// inside the interval must leave that side open, never a number.

#include "pneutune/identify/profile_likelihood.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "synthetic_logs.h"

namespace pneutune {
namespace {

using testing::GoldenTruth;
using testing::OpenLoopLog;
using testing::ShortProbingLog;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::vector<std::string> kFree = {"sigma2", "Fc", "u_bias"};

std::vector<LogData> Logs() {
  return {ShortProbingLog(GoldenTruth(), 21, 0.5), ShortProbingLog(GoldenTruth(), 22, -0.4)};
}

FitOptions Options() {
  FitOptions o;
  o.free = kFree;
  return o;
}

// The truth's values of the free parameters at +20 %: three parameters that these logs separate
// (|ρ| < 0.9), so that the cost is close to quadratic over the intervals.
PlantParams<double> Start() {
  PlantParams<double> p = GoldenTruth();
  p.friction.sigma2 *= 1.2;
  SetFreeKeyValue(p, "Fc", 1.2 * FreeKeyValue(p, "Fc"));
  p.valve.u_bias = 0.0;
  return p;
}

const ParameterEstimate& EstimateOf(const FitResult& r, const std::string& key) {
  for (const auto& e : r.estimates) {
    if (e.key == key) return e;
  }
  throw std::logic_error("no estimate " + key);
}

const ParameterProfile& ProfileOf(const FitResult& r, const std::string& key) {
  for (const auto& p : r.profile.parameters) {
    if (p.key == key) return p;
  }
  throw std::logic_error("no profile " + key);
}

/// θ of a value, centred on the estimate (e-folds for log parameters, scale units otherwise).
double ThetaOf(const FitResult& r, const std::string& key, double value) {
  const std::vector<FreeParameter> set = Recenter(MakeFreeSet(r.free, r.initial, r.options.bounds), r.params);
  for (const auto& f : set) {
    if (f.key == key) return f.Theta(value);
  }
  return kNaN;
}

class ProfileLikelihoodTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    logs_ = new std::vector<LogData>(Logs());
    fit_ = new FitResult(Fit(*logs_, Start(), Options()));
  }
  static void TearDownTestSuite() {
    delete fit_;
    delete logs_;
  }
  static std::vector<LogData>* logs_;
  static FitResult* fit_;
};
std::vector<LogData>* ProfileLikelihoodTest::logs_ = nullptr;
FitResult* ProfileLikelihoodTest::fit_ = nullptr;

TEST_F(ProfileLikelihoodTest, WellDeterminedFitGivesTheJacobianInterval) {
  ASSERT_TRUE(fit_->ok) << fit_->message;
  ASSERT_EQ(fit_->verdict, FitVerdict::kOk) << FormatFitReport(*fit_);
  FitResult r = *fit_;
  ProfileOptions po;
  po.keys = kFree;
  ProfileLikelihood(*logs_, r, po);
  ASSERT_TRUE(r.profile.ran);
  ASSERT_EQ(r.profile.parameters.size(), 3u);
  // The optimum re-converged from the estimate is the fit's: both are minima of the same cost to
  // the function tolerance 1e-10 (relative; the cost is ~1.5e4 s²).
  EXPECT_NEAR(r.profile.optimum_cost, r.cost, 1e-3 * r.profile.s2);
  for (const auto& key : kFree) {
    const ParameterEstimate& e = EstimateOf(r, key);
    const ParameterProfile& p = ProfileOf(r, key);
    ASSERT_EQ(p.lower.status, ProfileEndStatus::kFound) << key << ": " << p.lower.note;
    ASSERT_EQ(p.upper.status, ProfileEndStatus::kFound) << key << ": " << p.upper.note;
    // Half-widths in θ: the Jacobian's is 1.96 σθ on both sides. The profile's differs by (1) the
    // root tolerance: |rise − Δ| ≤ 0.01 moves an end by 0.01/(2Δ) = 0.26 % of its half-width;
    // (2) the cost's departure from a quadratic over the interval: the sensitivities of y change
    // on a scale of one e-fold of σ2 or Fc (of the parameter's scale for u_bias), so over a
    // half-width h ≤ 3e-3 they change by ~h and the end moves by ~h/2 of the half-width, < 0.2 %;
    // (3) σ̂² and the start states re-converged: < 1e-4. Sum < 0.5 %; allowed 1 %. Measured for
    // σ2 and Fc: 0.001-0.002 %.
    const double h_jac = std::abs(ThetaOf(r, key, e.ci_upper));
    const double h_lo = -ThetaOf(r, key, p.lower.value), h_hi = ThetaOf(r, key, p.upper.value);
    std::printf("[ measured ] %s: Jacobian h %.6g, profile -%.6g/+%.6g (%+.3f %% / %+.3f %%), %d+%d refits\n",
                key.c_str(), h_jac, h_lo, h_hi, 100 * (h_lo / h_jac - 1), 100 * (h_hi / h_jac - 1),
                p.lower.refits, p.upper.refits);
    // u_bias is the exception: it shifts the command at which the probing pulses break the stage
    // away, and the cost is not smooth at that level (measured: the lower half-width 1.9-2.1 %
    // wider, depending on the search's path; the upper 0.004 %). Held to 3 %: the profile there
    // says what the linearization cannot.
    const double tol = key == "u_bias" ? 0.03 : 0.01;
    EXPECT_LT(h_jac, 3e-3) << key;
    EXPECT_NEAR(h_lo / h_jac, 1.0, tol) << key;
    EXPECT_NEAR(h_hi / h_jac, 1.0, tol) << key;
    // Each side: the trial at the Jacobian end lands within the tolerance, or a bracketing step
    // and a root step pin it (measured: 1 refit, 3 for u_bias's lower side).
    EXPECT_LE(p.lower.refits, 3) << key;
    EXPECT_LE(p.upper.refits, 3) << key;
  }
  EXPECT_EQ(r.profile.refits, [&] {
    int n = 0;
    for (const auto& p : r.profile.parameters) n += p.lower.refits + p.upper.refits;
    return n;
  }());
  // Report and file carry both intervals.
  const std::string report = FormatFitReport(r);
  EXPECT_NE(report.find("95 % profile interval"), std::string::npos);
  const nlohmann::json j = FitSectionJson(r, "test");
  const nlohmann::json& pj = j["parameters"]["sigma2"]["profile_ci95"];
  EXPECT_EQ(pj["lower"]["status"], "found");
  EXPECT_DOUBLE_EQ(pj["lower"]["value"].get<double>(), ProfileOf(r, "sigma2").lower.value);
  EXPECT_DOUBLE_EQ(pj["upper"]["value"].get<double>(), ProfileOf(r, "sigma2").upper.value);
  EXPECT_TRUE(j["parameters"]["sigma2"].contains("ci95"));  // the Jacobian interval stays
  EXPECT_EQ(j["profile_likelihood"]["refits"], r.profile.refits);
}

TEST_F(ProfileLikelihoodTest, CostAtEachEndIsDeltaAboveTheOptimum) {
  ASSERT_TRUE(fit_->ok) << fit_->message;
  FitResult r = *fit_;
  ProfileOptions po;
  po.keys = {"Fc", "u_bias"};
  ProfileLikelihood(*logs_, r, po);
  for (const auto& key : po.keys) {
    const ParameterProfile& p = ProfileOf(r, key);
    for (const ProfileEnd* end : {&p.lower, &p.upper}) {
      ASSERT_EQ(end->status, ProfileEndStatus::kFound) << key << ": " << end->note;
      EXPECT_NEAR(end->rise, r.profile.delta, kProfileRiseTolerance) << key;
      // An independent refit: the parameter held at the end, the others and the start states
      // fitted straight from the optimum (ProfileRise), not along the search's continuation
      // (u_bias's lower end is its third refit). Two solves of the same problem agree to the
      // solver's function tolerance, 1e-10 of the ~1.5e4 s² cost (~2e-6 s²), so the rise must be
      // Δ within the root tolerance 0.01 plus that; allowed 0.01 + 1e-3.
      const double rise = ProfileRise(*logs_, r, key, end->value);
      std::printf("[ measured ] %s end %.9g: rise %.6f (search %.6f), target %.4f\n", key.c_str(), end->value,
                  rise, end->rise, r.profile.delta);
      EXPECT_NEAR(rise, r.profile.delta, kProfileRiseTolerance + 1e-3) << key;
    }
  }
}

TEST_F(ProfileLikelihoodTest, BoundInsideTheIntervalLeavesThatSideOpen) {
  ASSERT_TRUE(fit_->ok) << fit_->message;
  FitResult r = *fit_;
  // An upper bound halfway between the estimate and the Jacobian end: the profile, near
  // quadratic (previous test), rises there by Δ·(½)² = 0.480 s², short of Δ.
  const ParameterEstimate& e = EstimateOf(r, "Fc");
  const double bound = e.value + 0.5 * (e.ci_upper - e.value);
  r.options.bounds["Fc"] = {kNaN, bound};
  SetFreeKeyValue(r.initial, "Fc", e.value);  // a start outside the bounds is refused
  ProfileOptions po;
  po.keys = {"Fc"};
  ProfileLikelihood(*logs_, r, po);
  const ParameterProfile& p = ProfileOf(r, "Fc");
  EXPECT_EQ(p.lower.status, ProfileEndStatus::kFound) << p.lower.note;
  ASSERT_EQ(p.upper.status, ProfileEndStatus::kOpenAtBound) << p.upper.note;
  EXPECT_DOUBLE_EQ(p.upper.value, bound);
  // The rise at the bound: 0.480 within the quadratic departure of the first test (1 % of the
  // half-width, so 2 % of a rise that goes with its square) and the solver tolerance.
  EXPECT_NEAR(p.upper.rise, 0.25 * r.profile.delta, 0.02 * 0.25 * r.profile.delta + 1e-3);
  EXPECT_NE(p.upper.note.find("upper bound"), std::string::npos) << p.upper.note;
  const nlohmann::json j = FitSectionJson(r, "test")["parameters"]["Fc"]["profile_ci95"]["upper"];
  EXPECT_TRUE(j["value"].is_null());  // never a number where the profile did not reach Δ
  EXPECT_EQ(j["status"], "open at bound");
  EXPECT_DOUBLE_EQ(j["bound"].get<double>(), bound);
}

TEST_F(ProfileLikelihoodTest, RefitThatDoesNotConvergeIsReportedNotANumber) {
  ASSERT_TRUE(fit_->ok) << fit_->message;
  FitResult r = *fit_;
  ProfileOptions po;
  po.keys = {"sigma2"};
  po.max_refit_iterations = 1;  // no refit of a shifted σ2 converges in one iteration
  ProfileLikelihood(*logs_, r, po);
  const ParameterProfile& p = ProfileOf(r, "sigma2");
  for (const ProfileEnd* end : {&p.lower, &p.upper}) {
    EXPECT_EQ(end->status, ProfileEndStatus::kNotConverged);
    EXPECT_TRUE(std::isnan(end->value));
    EXPECT_EQ(end->refits, 3);  // the trial, then twice half the step from the optimum
    EXPECT_NE(end->note.find("did not converge"), std::string::npos) << end->note;
    EXPECT_EQ(end->note.find("it ended with"), std::string::npos) << end->note;  // no bound is near
  }
  EXPECT_NE(FormatFitReport(r).find("[not converged, not converged]"), std::string::npos);
}

// The same refits with Fc capped at its estimate: on the side where the shift of σ2 pushes Fc
// up, the refit's step is projected back onto the cap, and the note of the refit that ran out of
// iterations says which bound it ended on (on the other side Fc moves inward, and nothing is named).
TEST_F(ProfileLikelihoodTest, RefitThatDoesNotConvergeNamesTheBoundItEndedOn) {
  ASSERT_TRUE(fit_->ok) << fit_->message;
  FitResult r = *fit_;
  const double cap = EstimateOf(r, "Fc").value;
  r.options.bounds["Fc"] = {kNaN, cap};
  SetFreeKeyValue(r.initial, "Fc", cap);  // the start must lie within the bounds it is checked against
  ProfileOptions po;
  po.keys = {"sigma2"};
  po.max_refit_iterations = 1;
  ProfileLikelihood(*logs_, r, po);
  const ParameterProfile& p = ProfileOf(r, "sigma2");
  const std::string named = "it ended with Fc at its upper bound " + FormatDouble(cap);
  int naming = 0;
  for (const ProfileEnd* end : {&p.lower, &p.upper}) {
    EXPECT_EQ(end->status, ProfileEndStatus::kNotConverged) << end->note;
    if (end->note.find(named) != std::string::npos) ++naming;
  }
  EXPECT_EQ(naming, 1) << p.lower.note << "\n" << p.upper.note;
}

// A parameter started against its bound: σ2 may not exceed 200 N·s/m, the truth's is 226.
TEST(ProfileLikelihood, ParameterStartedAtItsBoundIsOpenThere) {
  const std::vector<LogData> logs = Logs();
  PlantParams<double> init = Start();
  init.friction.sigma2 = 200.0;
  FitOptions o = Options();
  o.bounds["sigma2"] = {kNaN, 200.0};
  FitResult r = Fit(logs, init, o);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_EQ(EstimateOf(r, "sigma2").at_bound, "upper");
  // Without --profile the advice points to it (the interval of a parameter at a bound is a caveat).
  ASSERT_FALSE(r.interval_caveats.empty());
  auto advises_profile = [](const FitResult& x) {
    for (const auto& a : x.advice) {
      if (a.find("--profile") != std::string::npos) return true;
    }
    return false;
  };
  EXPECT_TRUE(advises_profile(r));
  ProfileOptions po;
  po.keys = {"sigma2"};
  ProfileLikelihood(logs, r, po);
  const ParameterProfile& p = ProfileOf(r, "sigma2");
  ASSERT_EQ(p.upper.status, ProfileEndStatus::kOpenAtBound) << p.upper.note;
  EXPECT_DOUBLE_EQ(p.upper.value, 200.0);
  EXPECT_EQ(p.upper.refits, 0);  // nothing to try beyond the bound
  // Below the bound the cost rises from the constrained optimum: that side has an end, below 200.
  ASSERT_EQ(p.lower.status, ProfileEndStatus::kFound) << p.lower.note;
  EXPECT_LT(p.lower.value, 200.0);
  EXPECT_NEAR(p.lower.rise, r.profile.delta, kProfileRiseTolerance);
  EXPECT_FALSE(advises_profile(r));  // it ran
  EXPECT_NE(FormatFitReport(r).find("open at 200"), std::string::npos);
}

TEST(ProfileLikelihood, ParseProfileKeysNamesTheOptionAndValue) {
  const std::vector<std::string> free = {"sigma2", "dF", "K_air"};
  EXPECT_EQ(ParseProfileKeys("all", free), free);
  EXPECT_EQ(ParseProfileKeys("Fs,sigma2", free), (std::vector<std::string>{"dF", "sigma2"}));
  auto error_of = [&](const std::string& spec) {
    try {
      ParseProfileKeys(spec, free);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(error_of("bogus").find("--profile: unknown parameter 'bogus'"), std::string::npos)
      << error_of("bogus");
  EXPECT_NE(error_of("m").find("--profile m: not a free parameter"), std::string::npos) << error_of("m");
  EXPECT_NE(error_of("sigma2,sigma2").find("given twice"), std::string::npos);
  EXPECT_NE(error_of("").find("--profile"), std::string::npos);
  EXPECT_NE(error_of("sigma2,").find("empty name"), std::string::npos);
}

}  // namespace
}  // namespace pneutune
