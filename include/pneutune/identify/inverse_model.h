// SPDX-License-Identifier: MIT
#pragma once
// The inverse-model residual model (FitMethod::kInverseModel): one force-balance residual block
// per log (inverse_model_cost.h) on θ and the log's start block [p_0, z_0], in one stage. The
// logs are scored afterwards by output error with θ held, so that fit % means the same as in
// an output-error fit (src/identify/inverse_model.cpp says why).

#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/identify/inverse_model_cost.h"
#include "pneutune/identify/output_error_model.h"
#include "pneutune/identify/residual_model.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

class InverseModel final : public ResidualModel {
 public:
  /// Prepares every log (PrepareInverseModelData; throws InputError naming an unusable one).
  /// `index[i]`: the position of logs[i] in the caller's list.
  InverseModel(const std::vector<const LogData*>& logs, const PlantParams<double>& init,
               const FitOptions& opt, const std::vector<std::size_t>& index);

  /// Throws InputError for an option that only output error reads.
  static void CheckOptions(const FitOptions& opt);

  IdentificationProblem Build(const PlantParams<double>& p, const std::vector<FreeParameter>& set) override;
  std::string FirstFailure(const PlantParams<double>& p) const override;
  std::vector<StagePlan> Stages(const std::vector<std::string>& free, FitStrategy strategy) const override;
  double ResetStarts(const PlantParams<double>& p,
                     double ceiling = std::numeric_limits<double>::infinity()) override;
  /// The start blocks are fitted with θ in the one stage: nothing to refresh.
  void RefreshStarts(const PlantParams<double>&) override {}
  std::vector<double> SavedStarts() const override;
  void RestoreStarts(const std::vector<double>& saved) override;
  bool ScreensDesignStarts() const override { return false; }
  int StartDof() const override;
  double ResidualUnit() const override { return opt_.force_scale; }
  std::string Observed() const override { return "the force balance"; }
  /// Fits the segment start states with θ held (as ScoreLog does), then scores by output error.
  std::vector<LogFitStats> Score(const PlantParams<double>& p, std::vector<std::string>& warnings) override;
  /// How each log was prepared (FitResult::inverse_model), in the caller's order.
  void Describe(FitResult& result) const override;

 private:
  using Start = std::array<double, InverseModelResidual::kStartSize>;
  InverseModelResidual Residual(std::size_t i, const PlantParams<double>& p,
                                const std::vector<FreeParameter>& set) const;

  const FitOptions& opt_;
  std::vector<std::size_t> index_;
  std::vector<std::shared_ptr<const InverseModelData>> data_;
  std::vector<Start> start_;  ///< [p_0, z_0] per log, scaled by unit_
  std::array<double, 2> unit_{};
  bool ideal_valve_ = false;
  OutputErrorModel scoring_;
};

}  // namespace pneutune
