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

/// Covariance of θ in residual variance s2 (NaN where not available); sets covariance_ok and
/// covariance_note of `result`.
Eigen::MatrixXd CovarianceOfTheta(IdentificationProblem& fin, const MarginalInformation& info,
                                  const std::vector<bool>& determined, double s2, int num_threads,
                                  FitResult& result) {
  const int nt = static_cast<int>(fin.set.size());
  Eigen::MatrixXd cov_theta = Eigen::MatrixXd::Constant(nt, nt, kNaN);
  // Covariance from Ceres, on the determined parameters (the rest held).
  auto ceres_cov = [&](const std::vector<bool>& det) -> bool {
    std::vector<int> held;
    for (int i = 0; i < nt; ++i) {
      if (!det[static_cast<std::size_t>(i)]) held.push_back(i);
    }
    if (static_cast<int>(held.size()) == nt) return false;
    if (!held.empty()) fin.problem->SetManifold(fin.theta.data(), new ceres::SubsetManifold(nt, held));
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;
    co.num_threads = num_threads;
    ceres::Covariance cov(co);
    if (!cov.Compute(std::vector<const double*>{fin.theta.data()}, fin.problem.get())) return false;
    std::vector<double> c(static_cast<std::size_t>(nt * nt));
    if (!cov.GetCovarianceBlock(fin.theta.data(), fin.theta.data(), c.data())) return false;
    for (int i = 0; i < nt; ++i) {
      for (int j = 0; j < nt; ++j) {
        const bool live = det[static_cast<std::size_t>(i)] && det[static_cast<std::size_t>(j)];
        cov_theta(i, j) = live ? c[static_cast<std::size_t>(i * nt + j)] * s2 : kNaN;
      }
    }
    return true;
  };
  std::vector<bool> all_true(static_cast<std::size_t>(nt), true);
  if (ceres_cov(all_true)) {
    result.covariance_ok = true;
    result.covariance_note = "ceres::Covariance (SPARSE_QR), full rank";
  } else if (ceres_cov(determined)) {
    result.covariance_ok = true;
    result.covariance_note =
        "ceres::Covariance (SPARSE_QR) is rank-deficient over the full free set; computed with the "
        "undetermined parameters held";
  } else {
    result.covariance_note = "ceres::Covariance failed (rank-deficient Jacobian)";
    if (info.ok) {
      // Fall back to the inverse of the marginal information over the determined parameters.
      std::vector<int> live;
      for (int i = 0; i < nt; ++i) {
        if (determined[static_cast<std::size_t>(i)]) live.push_back(i);
      }
      Eigen::MatrixXd Sl(live.size(), live.size());
      for (std::size_t a = 0; a < live.size(); ++a) {
        for (std::size_t c = 0; c < live.size(); ++c) Sl(a, c) = info.S(live[a], live[c]);
      }
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(Sl);
      const Eigen::MatrixXd Cl =
          (ldlt.info() == Eigen::Success && ldlt.isPositive()
               ? Eigen::MatrixXd(ldlt.solve(Eigen::MatrixXd::Identity(Sl.rows(), Sl.cols())))
               : Eigen::MatrixXd(Sl.completeOrthogonalDecomposition().pseudoInverse())) *
          s2;
      for (std::size_t a = 0; a < live.size(); ++a) {
        for (std::size_t c = 0; c < live.size(); ++c) cov_theta(live[a], live[c]) = Cl(a, c);
      }
      result.covariance_ok = !live.empty();
      result.covariance_note +=
          "; standard errors from the inverse of the marginal information of the determined parameters";
    }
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
    // Tiny ridge (1e-12 of the mean diagonal) so an unobservable state cannot make this fail.
    Ass.diagonal().array() += 1e-12 * Ass.diagonal().mean() + 1e-300;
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
  const Eigen::MatrixXd cov_theta = CovarianceOfTheta(fin, info, determined, s2, options.num_threads, result);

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
    const double tl = f.ThetaLower(), tu = f.ThetaUpper();
    if (std::isfinite(tl) && std::abs(0.0 - tl) < 1e-6 * std::max(1.0, std::abs(tl))) e.at_bound = "lower";
    if (std::isfinite(tu) && std::abs(tu - 0.0) < 1e-6 * std::max(1.0, std::abs(tu))) e.at_bound = "upper";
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
