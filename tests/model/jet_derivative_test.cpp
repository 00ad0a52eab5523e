// SPDX-License-Identifier: MIT
// Jet derivatives of a replayed position, dy(t)/dθ for all 21 plant parameters, against central
// finite differences of the double model: the gradient Ceres sees is the one of the simulated y.

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "pneutune/model/plant.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/simulator.h"

namespace pneutune {
namespace {

using Jet = ceres::Jet<double, kNumPlantParams>;

struct Scenario {
  const char* name;
  double duration;                  // [s], sampled at 10 kHz
  std::function<double(double)> u;  // command u(t) [V], held over each sample interval
  std::vector<double> check_times;  // [s]
};

constexpr double kDt = 1e-4;

template <typename T>
std::vector<T> PositionsAt(const PlantParams<T>& pp, const Scenario& sc, std::vector<std::size_t>& ks,
                           bool* ok = nullptr) {
  std::vector<double> t, u;
  const auto n = static_cast<std::size_t>(std::lround(sc.duration / kDt));
  for (std::size_t k = 0; k <= n; ++k) {
    t.push_back(static_cast<double>(k) * kDt);
    u.push_back(sc.u((static_cast<double>(k) + 0.5) * kDt));
  }
  ks.clear();
  for (double tc : sc.check_times) ks.push_back(static_cast<std::size_t>(std::lround(tc / kDt)));
  std::vector<T> y(ks.size());
  const Simulator<T> sim{Plant<T>(pp)};
  const SimStatus s = sim.Replay(PlantState<T>{}, t, u, [&](std::size_t k, const PlantState<T>& x) {
    for (std::size_t j = 0; j < ks.size(); ++j)
      if (ks[j] == k) y[j] = x.y;
  });
  if (ok != nullptr) *ok = s.ok;
  return y;
}

// Natural scale of each parameter: its Table 2 value, or for those that are 0 there a
// magnitude they could have (u_bias: 10 mV; T: 1 kg).
double Scale(std::size_t i, double value) {
  if (value != 0.0) return std::fabs(value);
  return kPlantParamNames[i].key == "u_bias" ? 1e-2 : 1.0;
}

// Parameters that move y by less than ~1e-3 of itself in these runs (the film, the Stribeck
// shape, σ0, σ1, k, v_zero): a central difference at 1e-6 would be mostly roundoff, so they get
// a relative step of 1e-4, where their (weak, near-linear) truncation error is still ~1e-9·|S|.
bool Weak(std::size_t i) {
  const std::string_view key = kPlantParamNames[i].key;
  for (std::string_view w :
       {"k", "sigma0", "sigma1", "Fs", "vs", "n", "vb", "tau_hp", "tau_hn", "tau_h0", "v_zero"})
    if (key == w) return true;
  return false;
}

// Compares S = scale_i·∂y/∂θ_i (metres: the change of y for a 100 % change of θ_i) from the Jet
// with central differences at h_i = h_rel·scale_i (h_rel = 1e-6, or 1e-4 for the weak ones).
// The Jet is the exact derivative of the discrete map; the central difference errs by
// - roundoff δy/(2·h_rel): δy, the rounding noise of a replayed y, measures ≤ 1e-14·max|y|
//   (≤ 16 ulp; scanned over h_rel = 1e-8…1e-2), allow 2e-14·max|y|;
// - truncation (h²/6)·∂³y/∂θ³ ≈ h_rel²·|S| on a smooth run: < 1e-8·|S|, inside rel = 1e-6;
// - on runs whose map has kinks (the τ_hp/τ_hn switch, presliding sign changes of v), a kink
//   inside [θ − h, θ + h] costs up to ½·Δslope·h: measured ≤ 17·h_rel·|S|; allow 50·h_rel·|S|.
void CompareWithFiniteDifferences(const Scenario& sc, bool kinked) {
  const PlantParams<double> base;
  PlantParams<Jet> pj = CastParams<Jet>(base);
  for (std::size_t i = 0; i < kNumPlantParams; ++i) PlantParamRef(pj, i).v[i] = 1.0;
  std::vector<std::size_t> ks;
  bool ok = false;
  const std::vector<Jet> yj = PositionsAt(pj, sc, ks, &ok);
  ASSERT_TRUE(ok);
  double y_max = 0.0;
  for (const Jet& y : yj) y_max = std::max(y_max, std::fabs(y.a));
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    const double theta = PlantParamRef(base, i);
    const double scale = Scale(i, theta);
    const double h_rel = Weak(i) ? 1e-4 : 1e-6;
    const double h = h_rel * scale;
    PlantParams<double> plus = base, minus = base;
    PlantParamRef(plus, i) = theta + h;
    PlantParamRef(minus, i) = theta - h;
    const std::vector<double> yp = PositionsAt(plus, sc, ks);
    const std::vector<double> ym = PositionsAt(minus, sc, ks);
    const double noise = 2e-14 * y_max / (2 * h_rel);
    const double rel = kinked ? 50 * h_rel : 1e-6;
    double worst = 0.0;
    for (std::size_t j = 0; j < ks.size(); ++j) {
      const double s_fd = scale * (yp[j] - ym[j]) / (2 * h);
      const double s_jet = scale * yj[j].v[i];
      ASSERT_TRUE(std::isfinite(s_jet));
      const double tol = rel * std::fabs(s_fd) + noise;
      EXPECT_NEAR(s_jet, s_fd, tol) << sc.name << ": d y(" << sc.check_times[j] << " s) / d "
                                    << kPlantParamNames[i].key;
      worst = std::max(worst, std::fabs(s_jet - s_fd) / tol);
    }
    std::printf("%-9s %-6s S(t_end) = %+.6e m, worst |Jet - FD| = %.3f of the tolerance\n", sc.name,
                std::string(kPlantParamNames[i].key).c_str(), scale * yj.back().v[i], worst);
  }
}

TEST(JetDerivatives, RunThatNeverReverses) {
  // From rest, 1 V for 0.4 s: accelerates to 0.19 m/s; the film only thickens (τ_hp branch). The
  // clip limits u_min/u_max are inactive, so both derivatives are exactly 0 (Jet and FD).
  const Scenario sc{"forward", 0.4, [](double) { return 1.0; }, {0.01, 0.05, 0.1, 0.2, 0.4}};
  CompareWithFiniteDifferences(sc, /*kinked=*/false);
}

TEST(JetDerivatives, RunThatStops) {
  // 1 V for 0.3 s then 0 V: the stage coasts down as the valve empties, stops near 0.83 s (the
  // film thins from then on, τ_hn: the τ_hp/τ_hn kink is crossed) and rings in presliding, v
  // changing sign 7 times with amplitudes 3e-4 … 6e-6 m/s by 1.5 s.
  const Scenario sc{"stop", 1.5, [](double t) { return t < 0.3 ? 1.0 : 0.0; }, {0.2, 0.5, 0.85, 1.1, 1.5}};
  CompareWithFiniteDifferences(sc, /*kinked=*/true);
}

TEST(JetDerivatives, RunThatReverses) {
  // +1 V for 0.3 s, −1 V after: v crosses 0 at 0.43 s at full deceleration, where |v|^0.5 and
  // |v|^(2/3) have their kinks (smoothed at ε = 1e-9 m/s) inside one step.
  const Scenario sc{"reverse", 0.6, [](double t) { return t < 0.3 ? 1.0 : -1.0; }, {0.2, 0.32, 0.45, 0.6}};
  CompareWithFiniteDifferences(sc, /*kinked=*/true);
}

TEST(JetDerivatives, SaturatedRun) {
  // ±6 V commands are clipped to [u_min, u_max] = ±5 V: y depends on u_max, then on u_min
  // (v crosses 0 at 0.27 s).
  const Scenario sc{"saturated", 0.3, [](double t) { return t < 0.15 ? 6.0 : -6.0; }, {0.1, 0.2, 0.3}};
  CompareWithFiniteDifferences(sc, /*kinked=*/true);
}

TEST(JetDerivatives, FiniteStartingExactlyAtRest) {
  PlantParams<Jet> pj = CastParams<Jet>(PlantParams<double>{});
  for (std::size_t i = 0; i < kNumPlantParams; ++i) PlantParamRef(pj, i).v[i] = 1.0;
  const Simulator<Jet> sim{Plant<Jet>(pj)};
  // u = 0: the stage stays at v = z = h = 0, the worst case for |v|^n; u = 0.01 V: below
  // breakaway (0.33 N < Fs), presliding only; u = 1 V: breaks away.
  for (double u0 : {0.0, 0.01, 1.0}) {
    std::vector<double> t, u;
    for (int k = 0; k <= 2000; ++k) {
      t.push_back(k * kDt);
      u.push_back(u0);
    }
    bool finite = true;
    const SimStatus s = sim.Replay(PlantState<Jet>{}, t, u, [&](std::size_t, const PlantState<Jet>& x) {
      for (const Jet* c : {&x.y, &x.v, &x.p, &x.z, &x.h})
        for (std::size_t i = 0; i < kNumPlantParams; ++i) finite = finite && std::isfinite(c->v[i]);
    });
    EXPECT_TRUE(s.ok) << s.message;
    EXPECT_TRUE(finite) << "u = " << u0;
  }
}

}  // namespace
}  // namespace pneutune
