// SPDX-License-Identifier: MIT
#pragma once
// Inverse-model (equation-error) residuals of one log: the force balance of paper eq. (13)
// evaluated along the *measured* motion, the IDIM of robot identification (Gautier; the EMPS
// reference identification of Janot et al. 2019 is its linear, Coulomb + viscous case).
//
// Data preparation (parameter independent, once per log): the position is low-passed with a
// zero-phase fourth-order Butterworth at f_c, and velocity v̂ and acceleration â are its central
// differences. Per evaluation, at every sample k,
//   e_k = (m + T)·â_k + k·ŷ_k + F_r(z_k, h_k, v̂_k) − 4·S_d·p̄_k                     [N]
// (Plant::RequiredForce − Plant::PistonForce, the force balance written once in the model),
// where z, h follow the friction model driven by v̂ (LuGreFilmFriction::Step, exact at the held
// midpoint velocity, in the simulator's sub-steps of at most max_step), and p̄_k is the valve pressure driven
// by the logged u (ServoValve::Step, zero-order hold), averaged with the window of the acceleration (â is the
// central difference of the central difference: a triangular mean over [t_{k−2}, t_{k+2}]), so a noise-free
// replay of the simulator gives e ≈ 0 (O(dt²)). Each log has a start block [p_0, z_0] (scaled by start_unit),
// fitted like the output-error fit's initial state: a log that starts with the valve cold (p_0 = 0) or the
// stage creeping at rest carries its start for a long time (at 30 µm/s the bristles relax at σ0·|v|/g ≈ 1
// 1/s), and a wrong guess there biases every parameter. For an ideal valve p_0 is not a state and the caller
// holds it. e is then low-passed again at f_r = 0.4·f_c (zero phase) and taken every d = ⌊f_s/f_c⌋-th sample,
// away from the filters' edge transients: the "parallel decimation" of IDIM, which keeps the logged force's
// noise above f_r out of the estimate and leaves residuals roughly independent (sampled at 2.5·f_r).
// Residuals are e / force_unit.
//
// Why offer it beside output error: with a model that cannot follow the stage exactly (EMPS:
// asymmetric friction fitted by a symmetric model), output error and equation error weight the
// misfit differently and land on different "best" parameters; equation error reproduces the
// published IDIM-LS numbers. On data the model explains, both find the truth.
// Derivatives: ceres::Jet<double, N> through the same model code, N ≥ |θ|.

#include <ceres/cost_function.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pneutune/identify/butterworth.h"
#include "pneutune/identify/free_parameters.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/model/plant.h"

namespace pneutune {

/// How the data of an inverse-model fit are prepared.
struct InverseModelConfig {
  double cutoff_hz = 0.0;   ///< f_c of the position filter [Hz]; 0 = min(100 Hz, f_s/10)
  int min_decimation = 1;   ///< residuals at least this many samples apart
  double force_unit = 1.0;  ///< residual unit [N] (numerical scaling only)
  double max_step = 1e-4;   ///< longest friction sub-step [s], as SimOptions::max_step
};

/// The per-log data: filtered motion and where residuals are taken.
struct InverseModelData {
  std::string name;
  std::vector<double> t, u;                ///< as logged
  std::vector<double> y, v, a;             ///< filtered position [m], its central differences [m/s], [m/s²]
  std::vector<std::uint32_t> residual_at;  ///< sample indices of the residuals, increasing
  double sample_rate_hz = 0.0;
  double cutoff_hz = 0.0;           ///< f_c
  double residual_cutoff_hz = 0.0;  ///< f_r = 0.4·f_c
  int decimation = 1;               ///< d
  std::size_t edge = 0;             ///< samples dropped at each end
  double max_step = 1e-4;           ///< friction sub-step limit (InverseModelConfig::max_step) [s]
};

/// Prepares a log. Throws InputError naming the log when it is irregularly sampled, the cutoff
/// is not below the Nyquist rate, or too few samples remain after the edges.
InverseModelData PrepareInverseModelData(const LogData& log, const std::string& name,
                                         const InverseModelConfig& cfg);

class InverseModelResidual {
 public:
  InverseModelResidual(const PlantParams<double>& base, std::vector<FreeParameter> set,
                       std::shared_ptr<const InverseModelData> data, double force_unit,
                       std::array<double, 2> start_unit);

  /// Units of the start block [Pa, m]: K_air·1 V and Fs/σ0 of `p` (O(1) block entries).
  static std::array<double, 2> StartUnit(const PlantParams<double>& p);

  /// The start block at parameters p: valve settled on u_0, bristles carrying the net force at
  /// the first sample (clamped to ±g: sliding), both divided by `unit`.
  std::array<double, 2> DefaultStart(const PlantParams<double>& p) const;

  static constexpr int kStartSize = 2;
  int num_theta() const { return static_cast<int>(set_.size()); }
  int num_residuals() const { return static_cast<int>(data_->residual_at.size()); }
  const InverseModelData& data() const { return *data_; }

  /// Residuals at θ and the start block. Returns false, never throws, when a residual is not
  /// finite. `force_error`, if not null, receives the filtered force error e at every sample [N].
  template <typename T>
  bool Evaluate(const T* theta, const T* start, T* residuals,
                std::vector<double>* force_error = nullptr) const;

 private:
  PlantParams<double> base_;
  std::vector<FreeParameter> set_;
  std::shared_ptr<const InverseModelData> data_;
  ButterworthLowPass residual_filter_;
  double force_unit_;
  std::array<double, 2> start_unit_;
};

/// Ceres cost with automatic differentiation. Takes a copy of the residual.
std::unique_ptr<ceres::CostFunction> MakeInverseModelCost(const InverseModelResidual& residual);

}  // namespace pneutune
