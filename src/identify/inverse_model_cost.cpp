// SPDX-License-Identifier: MIT
#include "pneutune/identify/inverse_model_cost.h"

#include <ceres/jet.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/sim/simulator.h"

namespace pneutune {

namespace {

/// Residual-filter cutoff relative to f_c, and the edge trim in periods of f_r. The 0.4 is
/// IDIM's: MATLAB's decimate low-passes at 0.8·(f_s/d)/2 with d = f_s/f_c, i.e. 0.4·f_c.
constexpr double kResidualCutoffRatio = 0.4;
constexpr double kEdgePeriods = 3.0;
/// Fewest residuals per log an inverse-model fit accepts.
constexpr std::size_t kMinResiduals = 20;

double CentralDifference(const std::vector<double>& x, const std::vector<double>& t, std::size_t k) {
  const std::size_t n = x.size();
  if (k == 0) return (x[1] - x[0]) / (t[1] - t[0]);
  if (k + 1 == n) return (x[n - 1] - x[n - 2]) / (t[n - 1] - t[n - 2]);
  return (x[k + 1] - x[k - 1]) / (t[k + 1] - t[k - 1]);
}

}  // namespace

InverseModelData PrepareInverseModelData(const LogData& log, const std::string& name,
                                         const InverseModelConfig& cfg) {
  const std::size_t n = log.t.size();
  if (n < 3 || log.u.size() != n || log.y.size() != n) {
    throw InputError(name + ": too short for an inverse-model fit, or columns of different lengths");
  }
  // Sample rate and regularity from the time stamps themselves (a LogData built in code need not
  // carry ReadLogCsv's median_dt and irregular flag).
  std::vector<double> dts(n - 1);
  for (std::size_t k = 0; k + 1 < n; ++k) dts[k] = log.t[k + 1] - log.t[k];
  std::vector<double> sorted = dts;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                   sorted.end());
  const double median_dt = sorted[sorted.size() / 2];
  if (!(median_dt > 0.0) || !std::isfinite(median_dt)) {
    throw InputError(name + ": time stamps do not increase; cannot take a sample rate");
  }
  for (std::size_t k = 0; k < dts.size(); ++k) {
    if (!(std::abs(dts[k] - median_dt) <= 0.01 * median_dt)) {
      throw InputError(name +
                       ": --method idim needs uniformly sampled logs (its filters assume one sample "
                       "rate); the interval after t = " +
                       FormatDouble(log.t[k]) + " s is " + FormatDouble(dts[k]) + " s, the median " +
                       FormatDouble(median_dt) + " s (more than 1 % apart)");
    }
  }
  InverseModelData d;
  d.name = name;
  d.t = log.t;
  d.u = log.u;
  d.max_step = cfg.max_step;
  d.sample_rate_hz = 1.0 / median_dt;
  d.cutoff_hz = cfg.cutoff_hz > 0.0 ? cfg.cutoff_hz : std::min(100.0, 0.1 * d.sample_rate_hz);
  if (!(d.cutoff_hz < 0.5 * d.sample_rate_hz)) {
    throw InputError(name + ": --idim-cutoff " + FormatDouble(d.cutoff_hz) +
                     " Hz is not below half the sample rate (" + FormatDouble(0.5 * d.sample_rate_hz) +
                     " Hz)");
  }
  d.residual_cutoff_hz = kResidualCutoffRatio * d.cutoff_hz;
  // In floating point first: a tiny cut-off makes both exceed any log (then "too short" below).
  const double n_d = static_cast<double>(n);
  const double decimation =
      std::max(static_cast<double>(cfg.min_decimation), std::floor(d.sample_rate_hz / d.cutoff_hz));
  d.decimation = static_cast<int>(std::clamp(decimation, 1.0, n_d));
  d.edge = static_cast<std::size_t>(
      std::min(std::ceil(kEdgePeriods * d.sample_rate_hz / d.residual_cutoff_hz), n_d));

  const ButterworthLowPass position_filter(d.cutoff_hz, d.sample_rate_hz);
  d.y = position_filter.FiltFilt(std::span<const double>(log.y));
  d.v.resize(n);
  d.a.resize(n);
  for (std::size_t k = 0; k < n; ++k) d.v[k] = CentralDifference(d.y, d.t, k);
  for (std::size_t k = 0; k < n; ++k) d.a[k] = CentralDifference(d.v, d.t, k);

  for (std::size_t k = d.edge; k + d.edge < n; k += static_cast<std::size_t>(d.decimation)) {
    d.residual_at.push_back(static_cast<std::uint32_t>(k));
  }
  if (d.residual_at.size() < kMinResiduals) {
    throw InputError(name + ": too short for an inverse-model fit at f_c = " + FormatDouble(d.cutoff_hz) +
                     " Hz: " + std::to_string(n) + " samples leave " + std::to_string(d.residual_at.size()) +
                     " residuals after dropping " + std::to_string(d.edge) +
                     " samples at each end (filter transients); need at least " +
                     std::to_string(kMinResiduals) + " (a longer log or a higher --idim-cutoff)");
  }
  return d;
}

InverseModelResidual::InverseModelResidual(const PlantParams<double>& base, std::vector<FreeParameter> set,
                                           std::shared_ptr<const InverseModelData> data, double force_unit,
                                           std::array<double, 2> start_unit)
    : base_(base),
      set_(std::move(set)),
      data_(std::move(data)),
      residual_filter_(data_->residual_cutoff_hz, data_->sample_rate_hz),
      force_unit_(force_unit),
      start_unit_(start_unit) {}

std::array<double, 2> InverseModelResidual::StartUnit(const PlantParams<double>& p) {
  return {std::max(std::abs(p.valve.K_air), 1e-9), std::max(p.friction.Fs / p.friction.sigma0, 1e-12)};
}

std::array<double, 2> InverseModelResidual::DefaultStart(const PlantParams<double>& p) const {
  const InverseModelData& d = *data_;
  const Plant<double> plant(p);
  const double p0 = plant.valve().SettledPressure(d.u[0]);
  const auto& fr = plant.friction();
  const double av = fr.AbsV(d.v[0]);
  const double g = fr.G(av, fr.FilmSteadyState(av));
  // What the piston force leaves over after the balance's inertia, spring and viscous terms is
  // the bristles' share, σ0·z (σ1·ż neglected at the first sample).
  const double bristles =
      plant.PistonForce(p0) - plant.RequiredForce(d.y[0], d.a[0], p.friction.sigma2 * d.v[0]);
  const double z0 = std::clamp(bristles, -g, g) / p.friction.sigma0;
  return {p0 / start_unit_[0], z0 / start_unit_[1]};
}

template <typename T>
bool InverseModelResidual::Evaluate(const T* theta, const T* start, T* residuals,
                                    std::vector<double>* force_error) const {
  const InverseModelData& d = *data_;
  const Plant<T> plant(ApplyFree<T>(base_, set_, theta));
  const auto& fr = plant.friction();
  const auto& valve = plant.valve();
  const std::size_t n = d.t.size();

  // Valve: mean pressure over each interval [t_k, t_{k+1}) (zero-order hold on u), from settled.
  // The valve update is exact for a held u, so the simulator's sub-steps would give the same
  // mean and end pressure: one step per interval.
  std::vector<T> p_mean(n);
  T p = T(start_unit_[0]) * start[0];
  double dt_cached = -1.0;
  ValveCoefficients<T> vc;
  FrictionStepCoefficients<T> fc;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const double dt = d.t[k + 1] - d.t[k];
    if (dt != dt_cached) {
      vc = valve.Coefficients(dt);
      dt_cached = dt;
    }
    const ValveStep<T> s = valve.Step(p, valve.EffectiveInput(T(d.u[k])), vc);
    p_mean[k] = s.p_mean;
    p = s.p_next;
  }
  p_mean[n - 1] = p_mean[n - 2];

  // Friction along the measured velocity, from the fitted bristle deflection and the film's
  // steady state at v̂_0, in the simulator's sub-steps (SubSteps: a 1 kHz log is stepped at
  // max_step like a replay), v̂ linear between samples and each sub-step exact at its midpoint.
  FrictionState<T> z;
  z.h = fr.FilmSteadyState(fr.AbsV(T(d.v[0])));
  z.z = T(start_unit_[1]) * start[1];
  std::vector<T> e(n);
  dt_cached = -1.0;
  for (std::size_t k = 0; k < n; ++k) {
    const T v(d.v[k]);
    const T friction = fr.Force(z, v);
    // â_k = (y_{k+2} − 2·y_k + y_{k−2})/(4·dt²) is a triangular mean of the acceleration over
    // [t_{k−2}, t_{k+2}]; the piston force gets the same window over the step means:
    // weights 1/8, 3/8, 3/8, 1/8 on the steps [k−2, k−1] … [k+1, k+2].
    T p_bar;
    if (k >= 2 && k + 2 < n) {
      p_bar = T(0.125) * (p_mean[k - 2] + p_mean[k + 1]) + T(0.375) * (p_mean[k - 1] + p_mean[k]);
    } else {
      p_bar = k == 0 ? p_mean[0] : T(0.5) * (p_mean[k - 1] + p_mean[k]);
    }
    // The balance's residual: the force eq. (13) needs for the measured motion minus the piston's.
    e[k] = plant.RequiredForce(T(d.y[k]), T(d.a[k]), friction) - plant.PistonForce(p_bar);
    if (k + 1 < n) {
      const double dt = d.t[k + 1] - d.t[k];
      const std::size_t sub = SubSteps(dt, d.max_step);
      const double h = dt / static_cast<double>(sub);
      if (h != dt_cached) {
        fc = fr.Coefficients(h);
        dt_cached = h;
      }
      for (std::size_t i = 0; i < sub; ++i) {
        const double w = (static_cast<double>(i) + 0.5) / static_cast<double>(sub);
        const T v_mid((1.0 - w) * d.v[k] + w * d.v[k + 1]);
        z = fr.Step(z, v_mid, fr.Terms(fr.AbsV(v_mid)), fc).next;
      }
    }
  }
  const std::vector<T> ef = residual_filter_.FiltFilt(std::span<const T>(e));
  if (force_error != nullptr) {
    force_error->resize(n);
    for (std::size_t k = 0; k < n; ++k) (*force_error)[k] = ValueOf(ef[k]);
  }
  const double inv_unit = 1.0 / force_unit_;
  for (std::size_t i = 0; i < d.residual_at.size(); ++i) {
    residuals[i] = ef[d.residual_at[i]] * inv_unit;
    if (!std::isfinite(ValueOf(residuals[i]))) return false;
  }
  return true;
}

template bool InverseModelResidual::Evaluate<double>(const double*, const double*, double*,
                                                     std::vector<double>*) const;

namespace {

class InverseModelCost final : public ceres::CostFunction {
 public:
  explicit InverseModelCost(InverseModelResidual r) : r_(std::move(r)) {
    set_num_residuals(r_.num_residuals());
    if (r_.num_theta() > 0) mutable_parameter_block_sizes()->push_back(r_.num_theta());
    mutable_parameter_block_sizes()->push_back(InverseModelResidual::kStartSize);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int nt = r_.num_theta();
    const double* theta = nt > 0 ? parameters[0] : nullptr;
    const double* start = parameters[nt > 0 ? 1 : 0];
    if (jacobians == nullptr) return r_.Evaluate<double>(theta, start, residuals);
    const int dims = nt + InverseModelResidual::kStartSize;
    if (dims <= 4) return EvaluateJets<4>(theta, start, residuals, jacobians);
    if (dims <= 8) return EvaluateJets<8>(theta, start, residuals, jacobians);
    if (dims <= 12) return EvaluateJets<12>(theta, start, residuals, jacobians);
    if (dims <= 16) return EvaluateJets<16>(theta, start, residuals, jacobians);
    if (dims <= kMaxDims) return EvaluateJets<kMaxDims>(theta, start, residuals, jacobians);
    return false;  // more free parameters than supported: rejected by FitOptions
  }

 private:
  static constexpr int kMaxDims = 24;

  template <int N>
  bool EvaluateJets(const double* theta, const double* start, double* residuals, double** jacobians) const {
    using J = ceres::Jet<double, N>;
    constexpr int ns = InverseModelResidual::kStartSize;
    const int nt = r_.num_theta(), nr = r_.num_residuals();
    std::array<J, kMaxDims> th{};
    std::array<J, ns> st{};
    for (int i = 0; i < nt; ++i) th[static_cast<std::size_t>(i)] = J(theta[i], i);
    for (int j = 0; j < ns; ++j) st[static_cast<std::size_t>(j)] = J(start[j], nt + j);
    std::vector<J> res(static_cast<std::size_t>(nr));
    if (!r_.Evaluate<J>(th.data(), st.data(), res.data())) return false;
    double* jt = nt > 0 ? jacobians[0] : nullptr;
    double* js = jacobians[nt > 0 ? 1 : 0];
    for (int i = 0; i < nr; ++i) {
      const J& r = res[static_cast<std::size_t>(i)];
      residuals[i] = r.a;
      for (int k = 0; k < nt + ns; ++k) {
        if (!std::isfinite(r.v[k])) return false;
      }
      if (jt != nullptr) {
        for (int k = 0; k < nt; ++k) jt[i * nt + k] = r.v[k];
      }
      if (js != nullptr) {
        for (int j = 0; j < ns; ++j) js[i * ns + j] = r.v[nt + j];
      }
    }
    return true;
  }

  InverseModelResidual r_;
};

}  // namespace

std::unique_ptr<ceres::CostFunction> MakeInverseModelCost(const InverseModelResidual& residual) {
  return std::make_unique<InverseModelCost>(residual);
}

}  // namespace pneutune
