// SPDX-License-Identifier: MIT
#include "pneutune/identify/output_error_cost.h"

#include <ceres/dynamic_numeric_diff_cost_function.h>
#include <ceres/jet.h>

#include <utility>

namespace pneutune {

SegmentResidual::SegmentResidual(const PlantParams<double>& base, std::vector<FreeParameter> set,
                                 SegmentData seg, OutputErrorConfig cfg)
    : base_(base), set_(std::move(set)), seg_(std::move(seg)), cfg_(cfg) {
  if (seg_.has_next) {
    for (bool b : seg_.tied) n_tied_ += b ? 1 : 0;
  }
}

namespace {

/// Automatic differentiation with Jet<double, N>, N ≥ |θ| + |x_b|; Jacobian of x_next analytic.
class SegmentCost final : public ceres::CostFunction {
 public:
  explicit SegmentCost(SegmentResidual r) : r_(std::move(r)) {
    set_num_residuals(r_.num_residuals());
    auto* sizes = mutable_parameter_block_sizes();
    if (r_.num_theta() > 0) sizes->push_back(r_.num_theta());
    sizes->push_back(r_.state_size());
    if (r_.segment().has_next) sizes->push_back(kStateSize);
    const int dims = r_.num_theta() + r_.state_size();
    for (int n : {2, 4, 6, 8, 10, 12, 14, 16, 20, kMaxJetSize}) {
      if (dims <= n) {
        jet_size_ = n;
        break;
      }
    }
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int nt = r_.num_theta();
    const double* theta = nt > 0 ? parameters[0] : nullptr;
    const double* x_b = parameters[nt > 0 ? 1 : 0];
    const double* x_next = r_.segment().has_next ? parameters[nt > 0 ? 2 : 1] : nullptr;
    if (jacobians == nullptr) return r_.Evaluate<double, double>(theta, x_b, x_next, residuals);
    switch (jet_size_) {
      case 2:
        return EvaluateJets<2>(parameters, residuals, jacobians);
      case 4:
        return EvaluateJets<4>(parameters, residuals, jacobians);
      case 6:
        return EvaluateJets<6>(parameters, residuals, jacobians);
      case 8:
        return EvaluateJets<8>(parameters, residuals, jacobians);
      case 10:
        return EvaluateJets<10>(parameters, residuals, jacobians);
      case 12:
        return EvaluateJets<12>(parameters, residuals, jacobians);
      case 14:
        return EvaluateJets<14>(parameters, residuals, jacobians);
      case 16:
        return EvaluateJets<16>(parameters, residuals, jacobians);
      case 20:
        return EvaluateJets<20>(parameters, residuals, jacobians);
      case kMaxJetSize:
        return EvaluateJets<kMaxJetSize>(parameters, residuals, jacobians);
      default:
        return false;  // more free parameters than supported: rejected by FitOptions
    }
  }

 private:
  template <int N>
  bool EvaluateJets(double const* const* parameters, double* residuals, double** jacobians) const {
    using J = ceres::Jet<double, N>;
    const int nt = r_.num_theta(), ns = r_.state_size(), nr = r_.num_residuals();
    const int i_theta = nt > 0 ? 0 : -1, i_state = nt > 0 ? 1 : 0, i_next = nt > 0 ? 2 : 1;
    std::array<J, kMaxJetSize> theta{};
    std::array<J, kStateSize> x_b{};
    for (int i = 0; i < nt; ++i) theta[i] = J(parameters[i_theta][i], i);
    for (int j = 0; j < ns; ++j) x_b[j] = J(parameters[i_state][j], nt + j);
    const double* x_next = r_.segment().has_next ? parameters[i_next] : nullptr;
    std::vector<J> res(static_cast<std::size_t>(nr));
    if (!r_.Evaluate<J, double>(theta.data(), x_b.data(), x_next, res.data())) return false;
    for (int i = 0; i < nr; ++i) {
      residuals[i] = res[i].a;
      if (nt > 0 && jacobians[i_theta] != nullptr) {
        for (int k = 0; k < nt; ++k) jacobians[i_theta][i * nt + k] = res[i].v[k];
      }
      if (jacobians[i_state] != nullptr) {
        for (int k = 0; k < ns; ++k) jacobians[i_state][i * ns + k] = res[i].v[nt + k];
      }
    }
    for (int i = 0; i < nr; ++i) {
      for (int k = 0; k < nt + ns; ++k) {
        if (!std::isfinite(res[i].v[k])) return false;
      }
    }
    if (x_next != nullptr && jacobians[i_next] != nullptr) {
      double* jn = jacobians[i_next];
      std::fill(jn, jn + nr * kStateSize, 0.0);
      int row = r_.num_data_residuals();
      const SegmentData& seg = r_.segment();
      for (int j = 0; j < kStateSize; ++j) {
        if (!seg.tied[j]) continue;
        jn[row * kStateSize + j] = -seg.state_unit[j] / seg.continuity_unit[j];
        ++row;
      }
    }
    return true;
  }

  SegmentResidual r_;
  int jet_size_ = 0;
};

struct NumericFunctor {
  explicit NumericFunctor(SegmentResidual residual) : r(std::move(residual)) {}
  bool operator()(double const* const* parameters, double* residuals) const {
    const int nt = r.num_theta();
    const double* theta = nt > 0 ? parameters[0] : nullptr;
    const double* x_b = parameters[nt > 0 ? 1 : 0];
    const double* x_next = r.segment().has_next ? parameters[nt > 0 ? 2 : 1] : nullptr;
    return r.Evaluate<double, double>(theta, x_b, x_next, residuals);
  }
  SegmentResidual r;
};

}  // namespace

std::unique_ptr<ceres::CostFunction> MakeSegmentCost(const SegmentResidual& residual) {
  return std::make_unique<SegmentCost>(residual);
}

std::unique_ptr<ceres::CostFunction> MakeNumericSegmentCost(const SegmentResidual& residual) {
  auto cost = std::make_unique<ceres::DynamicNumericDiffCostFunction<NumericFunctor, ceres::CENTRAL>>(
      new NumericFunctor(residual));
  if (residual.num_theta() > 0) cost->AddParameterBlock(residual.num_theta());
  cost->AddParameterBlock(residual.state_size());
  if (residual.segment().has_next) cost->AddParameterBlock(kStateSize);
  cost->SetNumResiduals(residual.num_residuals());
  return cost;
}

}  // namespace pneutune
