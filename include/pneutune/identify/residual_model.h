// SPDX-License-Identifier: MIT
#pragma once
// What a fit needs from its identification method: the residuals of the logs as a Ceres problem
// over θ and the method's start states, and what the method knows about those residuals.
//
// Fit() (fit.cpp) and the stage loop (fit_solve.h) are written once against this interface; the
// methods are OutputErrorModel (simulated minus logged y, multiple shooting) and InverseModel
// (the force balance along the measured motion). Start states are the fitted initial conditions
// that are not plant parameters: segment starts in output error, [p_0, z_0] per log in the
// inverse model. They live in the model, and every problem it builds refers to them, so that a
// solve moves them in place and a later stage starts from where the last one ended.

#include <ceres/problem.h>

#include <limits>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/identify/free_parameters.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

/// A Ceres problem over θ for one free set recentred at one point (θ = 0 there) and over the
/// model's start blocks.
struct IdentificationProblem {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<double> theta;
  std::vector<FreeParameter> set;
  std::vector<double*> start_blocks;           ///< every start block, in order
  std::vector<ceres::ResidualBlockId> blocks;  ///< every residual block, in order
  /// Per residual block: its data residuals, then its continuity residuals (the data residuals
  /// alone estimate the noise).
  std::vector<int> data_rows, cont_rows;

  /// The free parameters' physical bounds as bounds on θ.
  void BoundTheta();
};

/// One stage of a fit: the parameters free in it (cumulative over the stages).
struct StagePlan {
  std::string name;
  std::set<std::string> keys;
};

class ResidualModel {
 public:
  virtual ~ResidualModel() = default;

  /// The problem at p over `set` (recentred at p) and the start blocks as stored.
  virtual IdentificationProblem Build(const PlantParams<double>& p,
                                      const std::vector<FreeParameter>& set) = 0;

  /// Evaluates every residual block at p (start states as stored); "" when all are finite, else
  /// which log fails where, as a message.
  virtual std::string FirstFailure(const PlantParams<double>& p) const = 0;

  /// The stages that fit `free` (canonical keys) under `strategy`.
  virtual std::vector<StagePlan> Stages(const std::vector<std::string>& free, FitStrategy strategy) const = 0;

  /// Start states from the model at p, the stored ones discarded (a new starting point). Returns
  /// the cost Σr² they give at p (½-less, before the robust loss) when the method computes it on
  /// the way (ScreensDesignStarts), NaN otherwise. With a finite `ceiling` the method may stop as
  /// soon as the cost reaches it and return what it has summed so far (≥ ceiling, the states
  /// then only partly set): all a screening needs to know of a point that cannot win.
  virtual double ResetStarts(const PlantParams<double>& p,
                             double ceiling = std::numeric_limits<double>::infinity()) = 0;

  /// Start states refreshed between stages at the current estimate p, the stored ones competing.
  virtual void RefreshStarts(const PlantParams<double>& p) = 0;

  /// A copy of the stored start states, and putting one back (in place: built problems keep
  /// pointing at the same storage).
  virtual std::vector<double> SavedStarts() const = 0;
  virtual void RestoreStarts(const std::vector<double>& saved) = 0;

  /// Whether design starts (multi_start.h) are worth screening by the cost ResetStarts returns.
  virtual bool ScreensDesignStarts() const = 0;

  /// Start-state parameters fitted besides θ, for the degrees of freedom of σ̂.
  virtual int StartDof() const = 0;

  /// The unit of one residual [m or N] (y_scale, force_scale).
  virtual double ResidualUnit() const = 0;

  /// What the residuals observe, for "no effect on ... in these logs".
  virtual std::string Observed() const = 0;

  /// Output-error scores of every log at the estimate p, in the model's log order, so that fit %
  /// means the same for every method. Remarks on the scoring go to `warnings`.
  virtual std::vector<LogFitStats> Score(const PlantParams<double>& p,
                                         std::vector<std::string>& warnings) = 0;

  /// Adds what only this method reports to `result`.
  virtual void Describe(FitResult& result) const = 0;
};

/// The residual model of options.method (OutputErrorModel or InverseModel) over `logs`, taken in
/// the order `index` (CanonicalOrder), from the plant `init`.
std::unique_ptr<ResidualModel> MakeResidualModel(const std::vector<const LogData*>& logs,
                                                 const PlantParams<double>& init, const FitOptions& options,
                                                 const std::vector<std::size_t>& index);

}  // namespace pneutune
