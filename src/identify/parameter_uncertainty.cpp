// SPDX-License-Identifier: MIT
#include "pneutune/identify/parameter_uncertainty.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "pneutune/io/json_fields.h"

namespace pneutune {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Which parameters the logs determine (by the near-null directions of the normalised marginal
/// information), and for each one they do not, why.
struct Identifiability {
  std::vector<bool> determined;
  std::vector<std::string> notes;
};

Identifiability JudgeIdentifiability(const std::vector<FreeParameter>& set, const MarginalInformation& info,
                                     double s2, const std::string& observed, double undetermined_rel_error) {
  const int nt = static_cast<int>(set.size());
  std::vector<bool> determined(static_cast<std::size_t>(nt), true);
  std::vector<std::string> notes(static_cast<std::size_t>(nt));
  if (info.ok) {
    Eigen::VectorXd d = info.S.diagonal().cwiseMax(0.0).cwiseSqrt();
    const double dmax = d.maxCoeff();
    std::vector<int> live;
    for (int i = 0; i < nt; ++i) {
      if (d(i) <= 1e-12 * dmax) {
        determined[static_cast<std::size_t>(i)] = false;
        notes[static_cast<std::size_t>(i)] = "no effect on " + observed + " in these logs";
      } else {
        live.push_back(i);
      }
    }
    const int nl = static_cast<int>(live.size());
    if (nl > 0) {
      Eigen::MatrixXd R(nl, nl);
      for (int a = 0; a < nl; ++a) {
        for (int c = 0; c < nl; ++c) R(a, c) = info.S(live[a], live[c]) / (d(live[a]) * d(live[c]));
      }
      // Along eigenvector e of R (normalised coordinates u_i = d_i·θ_i), one residual standard
      // deviation of cost moves θ by δθ = D⁻¹·e·sqrt(s²/λ_e). A direction whose δθ exceeds the
      // threshold (or that is numerically null) is one the logs cannot pin down; the parameters
      // that carry it are named together.
      const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(R);
      const double lmax = es.eigenvalues().maxCoeff();
      for (int e = 0; e < nl; ++e) {
        const double lam = es.eigenvalues()(e);
        const bool null_dir = !(lam > 1e-12 * lmax);
        Eigen::VectorXd step(nl);
        for (int a = 0; a < nl; ++a) step(a) = es.eigenvectors()(a, e) / d(live[a]);
        if (!null_dir) step *= std::sqrt(s2 / lam);
        const double mag = step.cwiseAbs().maxCoeff();
        if (!null_dir && !(mag > undetermined_rel_error)) continue;
        std::vector<std::size_t> who;
        for (int a = 0; a < nl; ++a) {
          if (std::abs(step(a)) >= 0.3 * mag) who.push_back(static_cast<std::size_t>(live[a]));
        }
        std::string combo;
        for (std::size_t i : who) combo += (combo.empty() ? "" : ", ") + set[i].key;
        for (std::size_t i : who) {
          determined[i] = false;
          if (!notes[i].empty()) continue;
          if (who.size() == 1) {
            std::ostringstream os;
            os.precision(3);
            if (null_dir) {
              os << "no effect on " << observed << " in these logs (rank-deficient Jacobian)";
            } else {
              os << "poorly determined: one residual sigma of cost moves it by " << mag
                 << (set[i].transform == ParamTransform::kLog ? " e-folds" : " scale units");
            }
            notes[i] = os.str();
          } else {
            notes[i] = std::string(null_dir ? "rank-deficient" : "poorly determined") +
                       ": these logs see only a combination of {" + combo + "}";
          }
        }
      }
    }
  }
  return {std::move(determined), std::move(notes)};
}

/// Covariance of θ in residual variance s2 (NaN where not available): s2·S⁻¹, S the marginal
/// information. S is the Schur complement of JᵀJ on θ, so S⁻¹ is the θ block of (JᵀJ)⁻¹ — what
/// ceres::Covariance computes from the same Jacobian, obtained without a second factorization of
/// the whole problem (SPARSE_QR over θ and every start state cost ~10 % of a fit) and independent
/// of where the parameter blocks sit in memory (Ceres orders its columns by address, so two fits
/// in one process could differ in the last digits). Full rank when the normalised S has no
/// eigenvalue below kRankTolerance of its largest — the threshold JudgeIdentifiability calls a
/// null direction (σ_min/σ_max = 1e-6 on J: below it S⁻¹ keeps fewer than 4 digits) — else over
/// the determined parameters with the rest held. Sets covariance_ok and covariance_note.
Eigen::MatrixXd CovarianceOfTheta(const MarginalInformation& info, const std::vector<bool>& determined,
                                  double s2, FitResult& result) {
  constexpr double kRankTolerance = 1e-12;
  const int nt = static_cast<int>(determined.size());
  Eigen::MatrixXd cov_theta = Eigen::MatrixXd::Constant(nt, nt, kNaN);
  if (!info.ok || nt == 0) {
    result.covariance_note = "no information matrix at the estimate";
    return cov_theta;
  }
  // s2·S⁻¹ over the parameters `live`, by the eigendecomposition of the normalised S
  // (D⁻¹·S·D⁻¹, D = √diag S), whose eigenvalues also judge the rank; false if not of full rank.
  auto invert = [&](const std::vector<int>& live) -> bool {
    const int nl = static_cast<int>(live.size());
    if (nl == 0) return false;
    Eigen::VectorXd d(nl);
    for (int a = 0; a < nl; ++a) d(a) = std::sqrt(std::max(info.S(live[a], live[a]), 0.0));
    if (!(d.minCoeff() > 0.0)) return false;
    Eigen::MatrixXd R(nl, nl);
    for (int a = 0; a < nl; ++a) {
      for (int c = 0; c < nl; ++c) R(a, c) = info.S(live[a], live[c]) / (d(a) * d(c));
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(R);
    if (es.info() != Eigen::Success) return false;
    const Eigen::VectorXd lam = es.eigenvalues();
    if (!(lam.minCoeff() > kRankTolerance * lam.maxCoeff())) return false;
    const Eigen::MatrixXd Rinv =
        es.eigenvectors() * lam.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
    for (int a = 0; a < nl; ++a) {
      for (int c = 0; c < nl; ++c) cov_theta(live[a], live[c]) = s2 * Rinv(a, c) / (d(a) * d(c));
    }
    return true;
  };
  std::vector<int> all, det;
  for (int i = 0; i < nt; ++i) {
    all.push_back(i);
    if (determined[static_cast<std::size_t>(i)]) det.push_back(i);
  }
  if (invert(all)) {
    result.covariance_ok = true;
    result.covariance_note = "inverse of the marginal information (start states eliminated), full rank";
  } else if (det.size() < all.size() && invert(det)) {
    result.covariance_ok = true;
    result.covariance_note =
        "the marginal information is rank-deficient over the full free set; inverted over the determined "
        "parameters with the undetermined ones held";
  } else {
    result.covariance_note = "the marginal information is rank-deficient (no covariance)";
  }
  return cov_theta;
}

}  // namespace

MarginalInformation EvaluateMarginalInformation(IdentificationProblem& b) {
  MarginalInformation info;
  const int nt = static_cast<int>(b.theta.size());
  ceres::Problem::EvaluateOptions eo;
  if (nt > 0) eo.parameter_blocks.push_back(b.theta.data());
  std::set<double*> seen;
  for (double* s : b.start_blocks) {
    if (seen.insert(s).second) eo.parameter_blocks.push_back(s);
  }
  eo.residual_blocks = b.blocks;
  double cost = 0;
  std::vector<double> res;
  ceres::CRSMatrix J;
  if (!b.problem->Evaluate(eo, &cost, &res, nullptr, &J)) return info;
  std::size_t row = 0;
  for (std::size_t i = 0; i < b.blocks.size(); ++i) {
    for (int k = 0; k < b.data_rows[i]; ++k) info.ssr_data += res[row + k] * res[row + k];
    info.n_data += b.data_rows[i];
    row += static_cast<std::size_t>(b.data_rows[i] + b.cont_rows[i]);
  }
  const int n = J.num_cols;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int r = 0; r < J.num_rows; ++r) {
    for (int a = J.rows[r]; a < J.rows[r + 1]; ++a) {
      for (int c = a; c < J.rows[r + 1]; ++c) A(J.cols[a], J.cols[c]) += J.values[a] * J.values[c];
    }
  }
  A = A.selfadjointView<Eigen::Upper>();
  const int ns = n - nt;
  Eigen::MatrixXd S = A.topLeftCorner(nt, nt);
  if (ns > 0 && nt > 0) {
    Eigen::MatrixXd Ass = A.bottomRightCorner(ns, ns);
    // A ridge of 1e-14 of each state's own diagonal (and 1e-300, so that a state with no effect
    // at all stays invertible): relative, because the states' information spans many decades and
    // a ridge scaled by the mean diagonal overrode the weakly observed ones (it moved correlations
    // in their third digit against the factorization of the whole Jacobian).
    Ass.diagonal().array() *= 1.0 + 1e-14;
    Ass.diagonal().array() += 1e-300;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(Ass);
    S -= A.topRightCorner(nt, ns) * ldlt.solve(A.bottomLeftCorner(ns, nt));
  }
  info.S = 0.5 * (S + S.transpose());
  info.ok = info.S.allFinite();
  return info;
}

void EstimateUncertainty(IdentificationProblem& fin, const MarginalInformation& info, double s2,
                         const std::string& observed, const PlantParams<double>& init,
                         const PlantParams<double>& estimate, const FitOptions& options, FitResult& result) {
  const int nt = static_cast<int>(fin.set.size());
  const Identifiability id =
      JudgeIdentifiability(fin.set, info, s2, observed, options.undetermined_rel_error);
  const std::vector<bool>& determined = id.determined;
  const std::vector<std::string>& notes = id.notes;
  const Eigen::MatrixXd cov_theta = CovarianceOfTheta(info, determined, s2, result);

  // Estimates, intervals, bounds.
  result.correlation.assign(static_cast<std::size_t>(nt),
                            std::vector<double>(static_cast<std::size_t>(nt), kNaN));
  for (int i = 0; i < nt; ++i) {
    const FreeParameter& f = fin.set[static_cast<std::size_t>(i)];
    ParameterEstimate e;
    e.key = f.key;
    e.initial = FreeKeyValue(init, f.key);
    e.value = FreeKeyValue(estimate, f.key);
    const double se_theta = std::sqrt(cov_theta(i, i));
    e.determined = determined[static_cast<std::size_t>(i)];
    e.note = notes[static_cast<std::size_t>(i)];
    if (!std::isfinite(se_theta)) {
      e.determined = false;
      e.std_error = kNaN;
      e.ci_lower = e.ci_upper = kNaN;
      if (e.note.empty()) e.note = "covariance not available";
    } else {
      e.std_error = f.Slope(0.0) * se_theta;
      if (f.transform == ParamTransform::kLog) {
        e.ci_lower = e.value * std::exp(-1.96 * se_theta);
        e.ci_upper = e.value * std::exp(1.96 * se_theta);
      } else {
        e.ci_lower = e.value - 1.96 * e.std_error;
        e.ci_upper = e.value + 1.96 * e.std_error;
      }
      if (se_theta > options.undetermined_rel_error) {
        e.determined = false;
        std::ostringstream os;
        os.precision(3);
        if (f.transform == ParamTransform::kLog) {
          os << "relative standard error " << 100.0 * se_theta << " %";
        } else {
          os << "standard error " << e.std_error << " (scale " << f.scale << ")";
        }
        e.note = e.note.empty() ? "poorly determined: " + os.str() : e.note + " (" + os.str() + ")";
      }
    }
    if (const int side = f.BoundAtReference(); side != 0) e.at_bound = side < 0 ? "lower" : "upper";
    if (!e.at_bound.empty()) {
      result.warnings.push_back(f.key + " is at its " + e.at_bound + " bound (" +
                                FormatDouble(e.at_bound == "lower" ? f.lower : f.upper) + ")");
    }
    if (!e.determined) result.undetermined.push_back(f.key);
    result.estimates.push_back(e);
    for (int j = 0; j < nt; ++j) {
      const double c = cov_theta(i, j) / std::sqrt(cov_theta(i, i) * cov_theta(j, j));
      result.correlation[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)] =
          std::isfinite(c) ? c : kNaN;
    }
  }
}

}  // namespace pneutune
