// SPDX-License-Identifier: MIT
#pragma once
// The part of a plant file's "fit" section that other commands read back: the standard errors of
// the fitted parameters and their correlation. One schema, written by `pneutune-identify fit`
// and read by tuning's fit variation, the tuner's plant resolution and `pneutune-identify diff`:
//   "standard_errors": {"<key>": <se >= 0 or null>, ...}     null = not determined by the logs
//   "correlation": {"keys": ["<key>", ...], "matrix": [[<c or null>, ...], ...]} or null (no
//                  covariance); optional
// Keys are plant-file parameter keys, plus "dF" for the gap Fs − Fc when the fit freed it.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pneutune {

struct FitUncertainty {
  /// The fitted parameters in the section's order, each with its standard error (nullopt =
  /// undetermined).
  std::vector<std::pair<std::string, std::optional<double>>> standard_errors;
  /// Keys of the correlation matrix and the matrix (NaN = unknown); empty when not given.
  std::vector<std::string> correlation_keys;
  std::vector<std::vector<double>> correlation;

  /// The determined ones only, in order.
  std::vector<std::pair<std::string, double>> Determined() const;
  /// Correlation of keys a and b: 1 on the diagonal, 0 when either is absent or unknown.
  double Correlation(const std::string& a, const std::string& b) const;
};

/// Adds "standard_errors" and "correlation" to a fit section.
void WriteFitUncertainty(const FitUncertainty& u, nlohmann::json& fit);

/// Reads them back. Throws InputError "<source>: fit.standard_errors.<key>: expected ..." when
/// the section is there but malformed, and when `required` and there are no standard errors.
/// A section without them (required = false) gives an empty FitUncertainty.
FitUncertainty ReadFitUncertainty(const nlohmann::json& fit, const std::string& source, bool required);

}  // namespace pneutune
