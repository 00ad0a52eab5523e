// SPDX-License-Identifier: MIT
// The inverse-model method (inverse_model_cost.h) replaces the segments by one force-balance
// residual block (and one start block) per log. It needs no shooting and no staging: its
// residuals are smooth in θ and (nearly) linear in the force parameters m, σ2, Fc, K_air,
// u_bias. It runs as one stage, and design starts are not screened. The pole swap is still
// tried: the linear part of the equation error, (m·s + σ2)·v − K/(1 + T_air·s)·u, vanishes on
// noise-free data for the mirrored point (T_air ↔ m/σ2, forces scaled) as well, and only the
// Coulomb term tells them apart. The segments are used afterwards, with θ fixed, to score every
// log by the same fit % as an output-error fit.

#include "pneutune/identify/inverse_model.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "pneutune/identify/fit_logs.h"
#include "pneutune/identify/fit_solve.h"
#include "pneutune/io/error.h"

namespace pneutune {

InverseModel::InverseModel(const std::vector<const LogData*>& logs, const PlantParams<double>& init,
                           const FitOptions& opt, const std::vector<std::size_t>& index)
    : opt_(opt), index_(index), scoring_(logs, init, opt, index) {
  InverseModelConfig ic;
  ic.cutoff_hz = opt.idim_cutoff_hz;
  ic.min_decimation = opt.decimation;
  ic.force_unit = opt.force_scale;
  ic.max_step = opt.sim.max_step;
  unit_ = InverseModelResidual::StartUnit(init);
  ideal_valve_ = !(init.valve.T_air > 0.0);
  for (std::size_t i = 0; i < logs.size(); ++i) {
    data_.push_back(std::make_shared<const InverseModelData>(
        PrepareInverseModelData(*logs[i], LogName(*logs[i], index.empty() ? i : index[i]), ic)));
  }
  start_.resize(logs.size());
}

void InverseModel::CheckOptions(const FitOptions& opt) {
  if (opt.numeric_diff) {
    throw InputError("--numeric-diff: applies to --method oe only (the benchmark comparison)");
  }
  if (opt.loss != RobustLoss::kNone) {
    throw InputError(
        "--loss: the robust loss acts on position residuals and applies to --method oe only; "
        "the inverse model's residuals are low-passed forces");
  }
}

InverseModelResidual InverseModel::Residual(std::size_t i, const PlantParams<double>& p,
                                            const std::vector<FreeParameter>& set) const {
  return InverseModelResidual(p, set, data_[i], opt_.force_scale, unit_);
}

IdentificationProblem InverseModel::Build(const PlantParams<double>& p,
                                          const std::vector<FreeParameter>& set) {
  IdentificationProblem b;
  b.problem = std::make_unique<ceres::Problem>();
  b.set = set;
  b.theta.assign(set.size(), 0.0);
  for (std::size_t i = 0; i < data_.size(); ++i) {
    const InverseModelResidual r = Residual(i, p, set);
    std::vector<double*> blocks;
    if (!set.empty()) blocks.push_back(b.theta.data());
    blocks.push_back(start_[i].data());
    b.blocks.push_back(b.problem->AddResidualBlock(MakeInverseModelCost(r).release(), nullptr, blocks));
    b.data_rows.push_back(r.num_residuals());
    b.cont_rows.push_back(0);
    b.start_blocks.push_back(start_[i].data());
    // An ideal valve has no pressure state: p_0 is held.
    if (ideal_valve_) {
      b.problem->SetManifold(
          start_[i].data(), new ceres::SubsetManifold(InverseModelResidual::kStartSize, std::vector<int>{0}));
    }
  }
  b.BoundTheta();
  return b;
}

std::string InverseModel::FirstFailure(const PlantParams<double>& p) const {
  for (std::size_t i = 0; i < data_.size(); ++i) {
    const InverseModelResidual r = Residual(i, p, {});
    std::vector<double> res(static_cast<std::size_t>(r.num_residuals()));
    if (!r.Evaluate<double>(nullptr, start_[i].data(), res.data())) {
      return data_[i]->name + ": the force balance is not finite at the starting parameters";
    }
  }
  return {};
}

std::vector<StagePlan> InverseModel::Stages(const std::vector<std::string>& free, FitStrategy) const {
  return {{"inverse model", std::set<std::string>(free.begin(), free.end())}};
}

double InverseModel::ResetStarts(const PlantParams<double>& p, double /*ceiling*/) {
  for (std::size_t i = 0; i < start_.size(); ++i) start_[i] = Residual(i, p, {}).DefaultStart(p);
  return std::numeric_limits<double>::quiet_NaN();
}

std::vector<double> InverseModel::SavedStarts() const {
  std::vector<double> out;
  for (const Start& s : start_) out.insert(out.end(), s.begin(), s.end());
  return out;
}

void InverseModel::RestoreStarts(const std::vector<double>& saved) {
  auto it = saved.begin();
  for (Start& s : start_) {
    std::copy(it, it + InverseModelResidual::kStartSize, s.begin());
    it += InverseModelResidual::kStartSize;
  }
}

int InverseModel::StartDof() const { return static_cast<int>(data_.size()) * (ideal_valve_ ? 1 : 2); }

std::vector<LogFitStats> InverseModel::Score(const PlantParams<double>& p,
                                             std::vector<std::string>& warnings) {
  scoring_.ResetStarts(p);
  if (const std::string fail = scoring_.FirstFailure(p); fail.empty()) {
    IdentificationProblem sb = scoring_.Build(p, {});
    FitOptions quiet = opt_;
    quiet.progress = nullptr;
    const StageSummary sc = Solve(sb, quiet, "score");
    if (!std::isfinite(sc.final_cost) || sc.termination.rfind("NO_CONVERGENCE", 0) == 0) {
      warnings.push_back(
          "scoring the logs by output error (segment states with the parameters held) did "
          "not converge: " +
          sc.termination + "; the fit % may understate the fit");
    }
  } else {
    warnings.push_back("the fitted parameters cannot be replayed from the log's start: " + fail);
  }
  return scoring_.Score(p, warnings);
}

void InverseModel::Describe(FitResult& result) const {
  result.inverse_model.resize(data_.size());
  for (std::size_t i = 0; i < data_.size(); ++i) {
    const auto& d = data_[i];
    result.inverse_model[index_.empty() ? i : index_[i]] = {
        d->name,       d->sample_rate_hz, d->cutoff_hz,         d->residual_cutoff_hz,
        d->decimation, d->edge,           d->residual_at.size()};
  }
}

}  // namespace pneutune
