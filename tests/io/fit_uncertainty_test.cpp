// SPDX-License-Identifier: MIT
// The fit section's standard errors and correlation: one schema, written and read back, and the
// errors a malformed section gets (the key named).

#include "pneutune/io/fit_uncertainty.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "pneutune/io/error.h"

namespace pneutune {
namespace {

std::string ErrorOf(const nlohmann::json& fit, bool required = true) {
  try {
    ReadFitUncertainty(fit, "f.json", required);
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(FitUncertainty, RoundTrip) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  FitUncertainty u;
  u.standard_errors = {{"sigma2", 2.0}, {"K_air", 100.0}, {"vs", std::nullopt}};
  u.correlation_keys = {"sigma2", "K_air", "vs"};
  u.correlation = {{1.0, 0.9, nan}, {0.9, 1.0, nan}, {nan, nan, nan}};
  nlohmann::json fit = {{"verdict", "ok"}};
  WriteFitUncertainty(u, fit);
  EXPECT_EQ(fit.at("standard_errors").at("vs"), nullptr);
  EXPECT_EQ(fit.at("correlation").at("matrix")[0][2], nullptr);
  const FitUncertainty back = ReadFitUncertainty(nlohmann::json::parse(fit.dump()), "f.json", true);
  // JSON objects keep their keys sorted: K_air, sigma2, vs.
  ASSERT_EQ(back.standard_errors.size(), 3u);
  EXPECT_EQ(back.Determined(),
            (std::vector<std::pair<std::string, double>>{{"K_air", 100.0}, {"sigma2", 2.0}}));
  EXPECT_DOUBLE_EQ(back.Correlation("sigma2", "K_air"), 0.9);
  EXPECT_DOUBLE_EQ(back.Correlation("K_air", "sigma2"), 0.9);
  EXPECT_EQ(back.Correlation("vs", "sigma2"), 0.0);  // unknown
  EXPECT_EQ(back.Correlation("Fc", "Fc"), 1.0);
  EXPECT_EQ(back.Correlation("Fc", "sigma2"), 0.0);  // not in the matrix
}

TEST(FitUncertainty, NoCovarianceIsWrittenAsNull) {
  FitUncertainty u;
  u.standard_errors = {{"Fc", 0.01}};
  u.correlation_keys = {"Fc"};  // but no matrix: the covariance failed
  nlohmann::json fit = nlohmann::json::object();
  WriteFitUncertainty(u, fit);
  EXPECT_TRUE(fit.at("correlation").is_null());
  EXPECT_EQ(ReadFitUncertainty(fit, "f.json", true).Determined().size(), 1u);
}

TEST(FitUncertainty, MalformedSectionsNameTheKey) {
  EXPECT_NE(ErrorOf(nlohmann::json::object()).find("f.json: fit.standard_errors: expected"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(nlohmann::json::object(), false), "accepted");
  EXPECT_NE(ErrorOf({{"standard_errors", {{"Fc", -1.0}}}})
                .find("fit.standard_errors.Fc: expected a standard error"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"standard_errors", {{"Fc", "0.1"}}}}).find("fit.standard_errors.Fc"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"standard_errors", {{"Fc", nullptr}}}}).find("every entry is null"), std::string::npos);
  EXPECT_NE(ErrorOf({{"standard_errors", 3}}).find("fit.standard_errors: expected an object"),
            std::string::npos);
  // The report's per-parameter details are not a second schema.
  EXPECT_NE(ErrorOf({{"parameters", {{"Fc", {{"std_error", 0.1}}}}}}).find("found none"), std::string::npos);
  const nlohmann::json se = {{"Fc", 0.1}, {"sigma2", 1.0}};
  EXPECT_NE(
      ErrorOf({{"standard_errors", se}, {"correlation", {{"keys", {"Fc", "sigma2"}}, {"matrix", {{1, 0}}}}}})
          .find("fit.correlation.matrix: expected a 2×2 array"),
      std::string::npos);
  EXPECT_NE(ErrorOf({{"standard_errors", se},
                     {"correlation", {{"keys", {"Fc", "sigma2"}}, {"matrix", {{1, 2}, {0, 1}}}}}})
                .find("fit.correlation.matrix[0][1]: expected a correlation in [-1, 1]"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"standard_errors", se}, {"correlation", {{"keys", {1, 2}}, {"matrix", nullptr}}}})
                .find("fit.correlation.keys"),
            std::string::npos);
}

}  // namespace
}  // namespace pneutune
