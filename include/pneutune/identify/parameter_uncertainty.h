// SPDX-License-Identifier: MIT
#pragma once
// The uncertainty of a fitted θ: the information matrix of θ with the start states eliminated,
// the parameters these logs cannot determine (its near-null directions), the covariance (the
// inverse of that information), standard errors, 95 % intervals and correlations. (The file
// schema of these numbers is io/fit_uncertainty.h.)

#include <Eigen/Core>
#include <string>

#include "pneutune/identify/fit.h"
#include "pneutune/identify/residual_model.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

/// Information matrix of θ with the start states eliminated (Schur complement of JᵀJ), and the
/// data residual sum of squares, at a problem's current point.
struct MarginalInformation {
  Eigen::MatrixXd S;
  double ssr_data = 0.0;
  int n_data = 0;
  bool ok = false;
};

MarginalInformation EvaluateMarginalInformation(IdentificationProblem& b);

/// Fills estimates, correlation, undetermined, covariance_ok and covariance_note of `result`, and
/// a warning for each parameter at a bound. `fin`: the problem at the estimate (θ = 0 there) over
/// the full free set; `s2`: the residual variance in residual units²; `observed`: what the
/// residuals observe (ResidualModel::Observed).
void EstimateUncertainty(IdentificationProblem& fin, const MarginalInformation& info, double s2,
                         const std::string& observed, const PlantParams<double>& init,
                         const PlantParams<double>& estimate, const FitOptions& options, FitResult& result);

}  // namespace pneutune
