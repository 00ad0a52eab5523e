// SPDX-License-Identifier: MIT
#pragma once
// The acceptance checks shared by the golden fits.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "pneutune/identify/fit.h"

namespace pneutune::testing {

inline const ParameterEstimate* Estimate(const FitResult& r, const std::string& key) {
  for (const auto& e : r.estimates) {
    if (e.key == key) return &e;
  }
  return nullptr;
}

inline bool Listed(const FitResult& r, const std::string& key) {
  for (const auto& k : r.undetermined) {
    if (k == key) return true;
  }
  return false;
}

/// Issue 4 acceptance: sigma2, K_air, T_air within 2 %, u_bias within 0.005 V, Fc and Fs within
/// 10 % unless reported undetermined, fit % > 99.5 on every log; plus statistical consistency.
inline void CheckGoldenFit(const FitResult& r, const PlantParams<double>& truth) {
  ASSERT_TRUE(r.ok) << r.message << "\n" << FormatFitReport(r);
  const std::string report = FormatFitReport(r);
  for (const char* k : {"sigma2", "K_air", "T_air"}) {
    const ParameterEstimate* e = Estimate(r, k);
    ASSERT_NE(e, nullptr) << k;
    EXPECT_NEAR(e->value / FreeKeyValue(truth, k), 1.0, 0.02) << k << "\n" << report;  // acceptance: 2 %
    // Consistency: with the true model structure and Gaussian noise the error is a few standard
    // errors at most (4σ: a 6e-5 chance per parameter for an unbiased estimator).
    EXPECT_LE(std::abs(e->value - FreeKeyValue(truth, k)), 4.0 * e->std_error) << k << "\n" << report;
  }
  const ParameterEstimate* ub = Estimate(r, "u_bias");
  ASSERT_NE(ub, nullptr);
  EXPECT_NEAR(ub->value, truth.valve.u_bias, 0.005);  // acceptance: 5 mV
  EXPECT_LE(std::abs(ub->value - truth.valve.u_bias), 4.0 * ub->std_error) << report;
  // Fc and Fs = Fc + ΔF: within 10 %, or the report says the logs cannot determine them.
  if (!Listed(r, "Fc")) {
    EXPECT_NEAR(r.params.friction.Fc / truth.friction.Fc, 1.0, 0.10) << report;
  } else {
    EXPECT_NE(report.find("NOT DETERMINED"), std::string::npos);
  }
  if (!Listed(r, "Fc") && !Listed(r, "dF")) {
    EXPECT_NEAR(r.params.friction.Fs / truth.friction.Fs, 1.0, 0.10) << report;
  } else {
    EXPECT_NE(report.find("NOT DETERMINED"), std::string::npos);
  }
  for (const auto& l : r.logs) EXPECT_GT(l.fit_percent, 99.5) << l.path;  // acceptance
  // The residual is the 1 µm noise: σ̂ within 2 % (its own relative spread is 1/sqrt(2N) = 0.24 %
  // for N = 90 000 samples; a model error of even 0.2 µm RMS would add 2 %).
  EXPECT_NEAR(r.sigma_hat / 1e-6, 1.0, 0.02) << report;
  ::testing::Test::RecordProperty("fit_seconds", std::to_string(r.seconds));
  ::testing::Test::RecordProperty("fit_iterations", std::to_string(r.iterations));
  std::printf("%s", report.c_str());
}

}  // namespace pneutune::testing
