// SPDX-License-Identifier: MIT
#pragma once
// The output-error residual model: simulated minus logged position over multiple-shooting
// segments (shooting_segments.h), with continuity residuals between them and the segment start
// states fitted beside θ (src/identify/output_error_model.cpp says why).

#include <cstddef>
#include <string>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/identify/residual_model.h"
#include "pneutune/identify/shooting_segments.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

class OutputErrorModel final : public ResidualModel {
 public:
  /// `index[i]`: the position of logs[i] in the caller's list (names unnamed logs "log #k").
  OutputErrorModel(const std::vector<const LogData*>& logs, const PlantParams<double>& init,
                   const FitOptions& opt, const std::vector<std::size_t>& index = {});

  /// Throws InputError for an option that only the inverse model reads.
  static void CheckOptions(const FitOptions& opt);

  IdentificationProblem Build(const PlantParams<double>& p, const std::vector<FreeParameter>& set) override;
  std::string FirstFailure(const PlantParams<double>& p) const override;
  std::vector<StagePlan> Stages(const std::vector<std::string>& free, FitStrategy strategy) const override;
  double ResetStarts(const PlantParams<double>& p,
                     double ceiling = std::numeric_limits<double>::infinity()) override;
  void RefreshStarts(const PlantParams<double>& p) override;
  std::vector<double> SavedStarts() const override;
  void RestoreStarts(const std::vector<double>& saved) override;
  bool ScreensDesignStarts() const override { return true; }
  int StartDof() const override { return segments_.InitialStateDof(); }
  double ResidualUnit() const override { return segments_.options().y_scale; }
  std::string Observed() const override { return "y"; }
  /// Multiple-shooting and free-run scores of every log at p (start states as stored).
  std::vector<LogFitStats> Score(const PlantParams<double>& p, std::vector<std::string>& warnings) override;
  void Describe(FitResult&) const override {}

 private:
  ShootingSegments segments_;
};

}  // namespace pneutune
