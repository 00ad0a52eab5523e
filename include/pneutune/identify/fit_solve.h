// SPDX-License-Identifier: MIT
#pragma once
// Solving a fit: one trust-region (dogleg) solve of an IdentificationProblem, the output-error
// stage plan, and the stage loop over a ResidualModel with the design-start race and the
// pole-swap restart (src/identify/fit_solve.cpp says why each is there).

#include <ceres/iteration_callback.h>

#include <string>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/identify/free_parameters.h"
#include "pneutune/identify/residual_model.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

/// Solves `b` in place (θ and the start blocks it refers to). `watch` may stop the solve early;
/// `initial_radius` is the initial trust-region radius. final_cost is NaN when Ceres failed.
StageSummary Solve(IdentificationProblem& b, const FitOptions& opt, const std::string& name,
                   ceres::IterationCallback* watch = nullptr, double initial_radius = 1e4);

/// The output-error stages for the canonical free keys: valve, viscous and Coulomb; + presliding;
/// + Stribeck; + Stribeck velocity; + film (only those that free something), or one stage "all".
std::vector<StagePlan> PlanStages(const std::vector<std::string>& keys, FitStrategy strategy);

/// Where the stages of a fit ended.
struct StagedEstimate {
  bool ok = false;             ///< every stage ran (else the result's message says which one failed)
  PlantParams<double> params;  ///< the estimate
  PlantParams<double> rival;   ///< the losing point of the last pole swap
  bool swap_on_full = false;   ///< the last pole swap compared fits of the whole free set
};

/// Runs the model's stages over `full` from `start` (the model's start states set at `start`).
/// Fills stages, start_screen, termination and the pole_swap fields of `result`; on a failed
/// stage also ok = false, params and message.
StagedEstimate FitStages(ResidualModel& model, const std::vector<FreeParameter>& full,
                         const PlantParams<double>& start, const FitOptions& options, FitResult& result);

/// Warns (result.pole_swap_ambiguous) when the pole swap on the full free set ended within
/// Δχ² < 4 of the estimate at a distinct T_air; `s2` is the residual variance in residual units².
void NotePoleSwapTie(const StagedEstimate& staged, double s2, FitResult& result);

}  // namespace pneutune
