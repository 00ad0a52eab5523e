// SPDX-License-Identifier: MIT
#pragma once
// Output-error residuals of one multiple-shooting segment of a log.
//
// A segment covers samples b … e of a log (e = first sample of the next segment, or the log's
// last sample). It starts from its own state x_b (a parameter block), replays the logged u
// through Simulator<T>::Replay — the one stepping code — and yields
//   data residuals        ρ̃((y_sim(t_k) − y_log(t_k)) / y_scale)  at the residual samples k,
//   continuity residuals  (x_sim(t_e) − x_next)_j / c_j            for the tied components j,
// where x_next is the next segment's start state and c_j the component's continuity unit. State
// blocks hold x_j / state_unit_j (O(1) numbers for the solver's step and tolerance tests).
// ρ̃(r) = sign(r)·sqrt(ρ(r²)) puts a robust loss ρ (Huber, Cauchy) on every *sample*, which a
// ceres::LossFunction (one ρ per residual block) cannot do.
//
// Parameter blocks, in order: θ (the free set, if not empty), x_b (5 = [y, v, p, z, h]; a log's
// first segment: [y0, p0] at rest or [y0, v0, p0] in motion, the rest of the state following
// from them), and x_next (5) when the segment has a successor.
// Derivatives: automatic, ceres::Jet<double, N> through the simulator, N the smallest supported
// size ≥ |θ| + |x_b| (x_next enters linearly: its Jacobian is −1/c_j on the tied rows).

#include <ceres/cost_function.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "pneutune/identify/free_parameters.h"
#include "pneutune/model/plant.h"
#include "pneutune/model/plant_equilibria.h"
#include "pneutune/sim/simulator.h"

namespace pneutune {

inline constexpr int kStateSize = 5;  ///< [y, v, p, z, h]

/// Robust loss on each y residual. a = loss scale in residual units (y_scale).
enum class RobustLoss { kNone, kHuber, kCauchy };

/// ρ̃(r) = sign(r)·sqrt(ρ(r²)), so that ρ̃² = ρ: Huber ρ(s) = s for s ≤ a², 2a√s − a² above;
/// Cauchy ρ(s) = a²·log(1 + s/a²). Smooth (C¹) in r, finite derivative at r = 0.
template <typename T>
T RobustResidual(const T& r, RobustLoss loss, double a) {
  using std::log1p;
  using std::sqrt;
  const double rv = ValueOf(r);
  const double ar = std::abs(rv);
  switch (loss) {
    case RobustLoss::kNone:
      return r;
    case RobustLoss::kHuber: {
      if (ar <= a) return r;
      const T mag = sqrt(T(2.0 * a) * (rv < 0 ? -r : r) - T(a * a));
      return rv < 0 ? -mag : mag;
    }
    case RobustLoss::kCauchy: {
      // Below 1e-4·a: sqrt(log1p(x)) = sqrt(x)·(1 − x/4 + O(x²)), x = r²/a², error < 1e-16.
      if (ar < 1e-4 * a) return r * (T(1.0) - r * r / T(4.0 * a * a));
      const T mag = T(a) * sqrt(log1p(r * r / T(a * a)));
      return rv < 0 ? -mag : mag;
    }
  }
  return r;
}

/// What a segment's start block holds.
enum class SegmentStart {
  kState,   ///< [y, v, p, z, h]: an interior segment
  kRest,    ///< [y0, p0]: the first segment of a log that starts at rest (RestState)
  kMoving,  ///< [y0, v0, p0]: the first segment of a log that starts in motion (SlidingState)
};

inline int StartBlockSize(SegmentStart s) {
  return s == SegmentStart::kState ? 5 : s == SegmentStart::kRest ? 2 : 3;
}
/// Index of p in a start block.
inline int StartBlockP(SegmentStart s) {
  return s == SegmentStart::kState ? 2 : s == SegmentStart::kRest ? 1 : 2;
}

/// Physical start state from a block holding x_j / unit_j.
template <typename T>
PlantState<T> StartStateFromBlock(const Plant<T>& plant, SegmentStart start, const T* b,
                                  const std::array<double, 5>& unit) {
  switch (start) {
    case SegmentStart::kRest:
      return RestState(plant, T(unit[0]) * b[0], T(unit[2]) * b[1]);
    case SegmentStart::kMoving:
      return SlidingState(plant, T(unit[0]) * b[0], T(unit[1]) * b[1], T(unit[2]) * b[2]);
    case SegmentStart::kState:
      break;
  }
  PlantState<T> x;
  x.y = T(unit[0]) * b[0];
  x.v = T(unit[1]) * b[1];
  x.p = T(unit[2]) * b[2];
  x.z = T(unit[3]) * b[3];
  x.h = T(unit[4]) * b[4];
  return x;
}

/// The samples of one segment and how its residuals are formed.
struct SegmentData {
  std::span<const double> t, u, y;            ///< samples b … e (inclusive)
  std::vector<std::uint32_t> residual_at;     ///< offsets (0-based in the segment) of y residuals, increasing
  SegmentStart start = SegmentStart::kState;  ///< what the start block x_b holds
  bool has_next = false;                      ///< continuity residuals to the next block
  std::array<bool, kStateSize> tied{};        ///< components of x_next tied by continuity
  std::array<double, kStateSize> continuity_unit{};  ///< c_j [SI unit of component j]
  /// The blocks hold x_j / state_unit_j, so that every block entry is O(1) for the solver.
  std::array<double, kStateSize> state_unit{1.0, 1.0, 1.0, 1.0, 1.0};
};

/// Settings shared by every segment of a fit.
struct OutputErrorConfig {
  double y_scale = 1e-6;  ///< residual unit [m]
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale = 5.0;  ///< robust-loss threshold in residual units
  SimOptions sim;
};

/// The residual computation, templated on the scalar (double, Jet).
class SegmentResidual {
 public:
  SegmentResidual(const PlantParams<double>& base, std::vector<FreeParameter> set, SegmentData seg,
                  OutputErrorConfig cfg);

  int num_theta() const { return static_cast<int>(set_.size()); }
  int state_size() const { return StartBlockSize(seg_.start); }
  int num_data_residuals() const { return static_cast<int>(seg_.residual_at.size()); }
  int num_continuity_residuals() const { return n_tied_; }
  int num_residuals() const { return num_data_residuals() + n_tied_; }
  const SegmentData& segment() const { return seg_; }
  const std::vector<FreeParameter>& free_set() const { return set_; }
  const PlantParams<double>& base() const { return base_; }

  /// Start state of the segment from its block (and θ, for a first segment).
  template <typename T>
  PlantState<T> StartState(const Plant<T>& plant, const T* x_b) const {
    return StartStateFromBlock(plant, seg_.start, x_b, seg_.state_unit);
  }

  /// Residuals at θ, x_b, x_next (x_next may be null without a successor). Returns false, never
  /// throws, when the simulation diverges or a residual is not finite. `x_end`, if not null,
  /// receives the simulated state at the segment's last sample; `y_sim`, if not null, the
  /// simulated y at every sample (size = segment samples).
  template <typename T, typename TN>
  bool Evaluate(const T* theta, const T* x_b, const TN* x_next, T* residuals, PlantState<T>* x_end = nullptr,
                double* y_sim = nullptr) const {
    const Plant<T> plant(ApplyFree<T>(base_, set_, theta));
    const Simulator<T> sim(plant, cfg_.sim);
    const PlantState<T> x0 = StartState(plant, x_b);
    const double inv_scale = 1.0 / cfg_.y_scale;
    std::size_t next = 0;
    const std::size_t n = seg_.t.size();
    PlantState<T> last;
    const SimStatus status = sim.Replay(x0, seg_.t, seg_.u, [&](std::size_t k, const PlantState<T>& x) {
      if (next < seg_.residual_at.size() && seg_.residual_at[next] == k) {
        residuals[next] = RobustResidual((x.y - T(seg_.y[k])) * T(inv_scale), cfg_.loss, cfg_.loss_scale);
        ++next;
      }
      if (y_sim != nullptr) y_sim[k] = ValueOf(x.y);
      if (k + 1 == n) last = x;
    });
    if (!status.ok || next != seg_.residual_at.size()) return false;
    if (x_end != nullptr) *x_end = last;
    if (seg_.has_next && x_next != nullptr) {
      const T end[kStateSize] = {last.y, last.v, last.p, last.z, last.h};
      int r = num_data_residuals();
      for (int j = 0; j < kStateSize; ++j) {
        if (!seg_.tied[j]) continue;
        residuals[r++] = (end[j] - T(seg_.state_unit[j]) * T(x_next[j])) * T(1.0 / seg_.continuity_unit[j]);
      }
    }
    for (int i = 0; i < num_residuals(); ++i) {
      if (!std::isfinite(ValueOf(residuals[i]))) return false;
    }
    return true;
  }

 private:
  PlantParams<double> base_;
  std::vector<FreeParameter> set_;
  SegmentData seg_;
  OutputErrorConfig cfg_;
  int n_tied_ = 0;
};

/// Largest |θ| + |x_b| the automatic-differentiation cost supports (Jet sizes are fixed at
/// compile time; 18 fittable parameters + a 5-state block).
inline constexpr int kMaxJetSize = 24;

/// Ceres cost with automatic differentiation (ceres::Jet). Takes a copy of the residual.
std::unique_ptr<ceres::CostFunction> MakeSegmentCost(const SegmentResidual& residual);
/// The same residuals with central numeric differences (ceres::DynamicNumericDiffCostFunction):
/// only for the benchmark's comparison and for derivative tests.
std::unique_ptr<ceres::CostFunction> MakeNumericSegmentCost(const SegmentResidual& residual);

}  // namespace pneutune
