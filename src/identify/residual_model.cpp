#include "pneutune/identify/residual_model.h"

#include <cmath>

namespace pneutune {

void IdentificationProblem::BoundTheta() {
  for (std::size_t i = 0; i < set.size(); ++i) {
    const double lo = set[i].ThetaLower(), hi = set[i].ThetaUpper();
    if (std::isfinite(lo)) problem->SetParameterLowerBound(theta.data(), static_cast<int>(i), lo);
    if (std::isfinite(hi)) problem->SetParameterUpperBound(theta.data(), static_cast<int>(i), hi);
  }
}

}  // namespace pneutune
