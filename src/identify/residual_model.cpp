// SPDX-License-Identifier: MIT
#include "pneutune/identify/residual_model.h"

#include <cmath>

#include "pneutune/identify/inverse_model.h"
#include "pneutune/identify/output_error_model.h"

namespace pneutune {

void IdentificationProblem::BoundTheta() {
  for (std::size_t i = 0; i < set.size(); ++i) {
    const double lo = set[i].ThetaLower(), hi = set[i].ThetaUpper();
    if (std::isfinite(lo)) problem->SetParameterLowerBound(theta.data(), static_cast<int>(i), lo);
    if (std::isfinite(hi)) problem->SetParameterUpperBound(theta.data(), static_cast<int>(i), hi);
  }
}

std::unique_ptr<ResidualModel> MakeResidualModel(const std::vector<const LogData*>& logs,
                                                 const PlantParams<double>& init, const FitOptions& options,
                                                 const std::vector<std::size_t>& index) {
  if (options.method == FitMethod::kInverseModel)
    return std::make_unique<InverseModel>(logs, init, options, index);
  return std::make_unique<OutputErrorModel>(logs, init, options, index);
}

}  // namespace pneutune
