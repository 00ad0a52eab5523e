// SPDX-License-Identifier: MIT
#include "pneutune/identify/multi_start.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pneutune/model/plant.h"

namespace pneutune {

double Halton(int index, int base) {
  double f = 1.0, r = 0.0;
  for (int i = index; i > 0; i /= base) {
    f /= base;
    r += f * (i % base);
  }
  return r;
}

std::vector<PlantParams<double>> DesignStarts(const PlantParams<double>& center,
                                              const std::vector<FreeParameter>& set, int count) {
  static constexpr int kPrimes[] = {2,  3,  5,  7,  11, 13, 17, 19, 23, 29,
                                    31, 37, 41, 43, 47, 53, 59, 61, 67, 71};
  std::vector<PlantParams<double>> out;
  const std::vector<FreeParameter> at = Recenter(set, center);
  for (int k = 1; k <= count; ++k) {
    PlantParams<double> p = center;
    for (std::size_t i = 0; i < at.size() && i < std::size(kPrimes); ++i) {
      const FreeParameter& f = at[i];
      const double half =
          f.transform == ParamTransform::kLog ? std::log(kStartSpreadFactor) : kStartSpreadLinear;
      // Skip the first points of the sequence (all near 0 in every base), a common remedy for
      // the correlation of low Halton indices across bases.
      const double u = Halton(k + 20, kPrimes[i]);
      const double theta = std::clamp((2.0 * u - 1.0) * half, f.ThetaLower(), f.ThetaUpper());
      SetFreeKeyValue(p, f.key, f.Value(theta));
    }
    out.push_back(p);
  }
  return out;
}

bool PoleSwapped(const PlantParams<double>& p, const std::vector<FreeParameter>& set,
                 PlantParams<double>& out) {
  auto has = [&](const char* k) {
    return std::any_of(set.begin(), set.end(), [&](const FreeParameter& f) { return f.key == k; });
  };
  if (!has("T_air") || !has("sigma2") || !(p.valve.T_air > 0.0)) return false;
  const double M = Plant<double>(p).Inertia();
  const double tau_m = M / p.friction.sigma2;
  if (std::abs(tau_m / p.valve.T_air - 1.0) < 0.01)
    return false;  // coincident poles: the swap is the identity
  const double r = tau_m / p.valve.T_air;
  out = p;
  out.valve.T_air = tau_m;
  out.friction.sigma2 = M / p.valve.T_air;
  if (has("K_air")) out.valve.K_air *= r;
  const double dF = p.friction.Fs - p.friction.Fc;
  if (has("Fc")) out.friction.Fc *= r;
  out.friction.Fs = out.friction.Fc + (has("dF") ? dF * r : dF);
  if (has("sigma0")) out.friction.sigma0 *= r;
  if (has("sigma1")) out.friction.sigma1 *= r;
  for (const auto& f : set) {
    const double v = FreeKeyValue(out, f.key);
    if (v < f.lower || v > f.upper) SetFreeKeyValue(out, f.key, std::clamp(v, f.lower, f.upper));
  }
  return true;
}

std::optional<PlantParams<double>> ScreenDesignStarts(ResidualModel& model, const PlantParams<double>& start,
                                                      const std::vector<FreeParameter>& set, int count,
                                                      StartScreen& screen) {
  std::optional<PlantParams<double>> best;
  double best_cost = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> saved = model.SavedStarts();
  const double c_start = model.ResetStarts(start);
  model.RestoreStarts(saved);
  screen.start_cost = c_start;
  for (const PlantParams<double>& q : DesignStarts(start, set, count)) {
    // A point is taken only below both the start's cost and the best so far, and its walk stops
    // once it reaches the lower of the two (segment costs are ≥ 0): the same choice as walking
    // every point to the end, for a fraction of the work (most design points are far worse).
    const double ceiling = std::isfinite(best_cost) ? std::min(c_start, best_cost) : c_start;
    const double c = model.ResetStarts(q, ceiling);
    ++screen.screened;
    if (c < c_start && !(c >= best_cost)) {
      best_cost = c;
      best = q;
    }
  }
  model.RestoreStarts(saved);
  screen.best_cost = best_cost;
  return best;
}

}  // namespace pneutune
