// SPDX-License-Identifier: MIT
#include "pneutune/identify/output_error_cost.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pneutune {
namespace {

// A 0.3 s, 10 kHz log of the Table 2 plant: at rest, a 0.3 V drive pulse, then coasting.
struct Fixture {
  std::vector<double> t, u, y;
  Fixture() {
    const PlantParams<double> truth;
    for (int k = 0; k <= 3000; ++k) {
      t.push_back(k * 1e-4);
      u.push_back(t.back() >= 0.05 && t.back() < 0.15 ? 0.3 : 0.0);
    }
    y.resize(t.size());
    const Simulator<double> sim{Plant<double>(truth)};
    sim.Replay(PlantState<double>{}, t, u, [&](std::size_t k, const PlantState<double>& x) { y[k] = x.y; });
  }
};

SegmentData MakeSegment(const Fixture& f, std::size_t b, std::size_t e, SegmentStart start) {
  SegmentData d;
  d.t = std::span<const double>(f.t).subspan(b, e - b + 1);
  d.u = std::span<const double>(f.u).subspan(b, e - b + 1);
  d.y = std::span<const double>(f.y).subspan(b, e - b + 1);
  for (std::uint32_t k = 0; k + 1 < d.t.size(); k += 7) d.residual_at.push_back(k);
  d.start = start;
  d.has_next = true;
  d.tied = {true, true, true, true, true};
  d.continuity_unit = {1e-7, 1e-5, 10.0, 1e-7, 1e-3};
  d.state_unit = {1e-3, 1e-2, 4.2e4, 2.7e-5, 1e-2};
  return d;
}

// Automatic (Jet) Jacobian against central differences of the double residuals. Step δ = 1e-6
// in block units (θ: 1e-6 of an e-fold; states: 1e-6 of their unit). Central differences err by
// the truncation δ²·|r'''|/6 (bounded here by 1e-6 of the column's largest entry: the stiff
// bristle terms have large third derivatives) plus round-off, a few ε·max|r|/δ (the continuity
// rows are ~1e5 in residual units, so this term is ~1e-4 absolute; 20 ε·max|r|/δ allows for the
// ~10 roundings that differ between the two evaluations).
void ExpectJacobianMatchesCentralDifferences(const SegmentResidual& r,
                                             std::vector<std::vector<double>> blocks) {
  const auto cost = MakeSegmentCost(r);
  const int nr = cost->num_residuals();
  const auto& sizes = cost->parameter_block_sizes();
  ASSERT_EQ(sizes.size(), blocks.size());
  std::vector<const double*> ptrs;
  for (auto& b : blocks) ptrs.push_back(b.data());
  std::vector<double> res(static_cast<std::size_t>(nr));
  std::vector<std::vector<double>> jac(blocks.size());
  std::vector<double*> jptr;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    jac[i].assign(static_cast<std::size_t>(nr * sizes[i]), 0.0);
    jptr.push_back(jac[i].data());
  }
  ASSERT_TRUE(cost->Evaluate(ptrs.data(), res.data(), jptr.data()));
  const double delta = 1e-6;
  constexpr double kEps = 2.2e-16;
  double r_max = 0.0;
  for (double v : res) r_max = std::max(r_max, std::abs(v));
  std::vector<double> rp(res.size()), rm(res.size());
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    for (int j = 0; j < sizes[i]; ++j) {
      const double keep = blocks[i][static_cast<std::size_t>(j)];
      blocks[i][static_cast<std::size_t>(j)] = keep + delta;
      ASSERT_TRUE(cost->Evaluate(ptrs.data(), rp.data(), nullptr));
      blocks[i][static_cast<std::size_t>(j)] = keep - delta;
      ASSERT_TRUE(cost->Evaluate(ptrs.data(), rm.data(), nullptr));
      blocks[i][static_cast<std::size_t>(j)] = keep;
      double col_max = 1.0, err = 0.0;
      for (int k = 0; k < nr; ++k) {
        const double ad = jac[i][static_cast<std::size_t>(k * sizes[i] + j)];
        const double fd = (rp[static_cast<std::size_t>(k)] - rm[static_cast<std::size_t>(k)]) / (2 * delta);
        col_max = std::max(col_max, std::abs(ad));
        err = std::max(err, std::abs(ad - fd));
      }
      EXPECT_LE(err, 1e-6 * col_max + 20.0 * kEps * r_max / delta) << "block " << i << " entry " << j;
    }
  }
}

TEST(OutputErrorCost, JetJacobianMatchesCentralDifferencesInMotion) {
  const Fixture f;
  const PlantParams<double> base;
  const auto set = MakeFreeSet(DefaultFreeKeys(), base, {});
  // Segment 0.1 … 0.25 s: accelerating, sliding, decelerating. θ a few % off the log's plant.
  SegmentData d = MakeSegment(f, 1000, 2500, SegmentStart::kState);
  SegmentResidual r(base, set, d, OutputErrorConfig{});
  // Start state: the true state at 0.1 s (block units).
  const Simulator<double> sim{Plant<double>(base)};
  PlantState<double> x6;
  sim.Replay(PlantState<double>{}, std::span<const double>(f.t).subspan(0, 1001),
             std::span<const double>(f.u).subspan(0, 1001), [&](std::size_t k, const PlantState<double>& x) {
               if (k == 1000) x6 = x;
             });
  ASSERT_GT(x6.v, 1e-3);  // moving
  std::vector<double> theta(set.size());
  for (std::size_t i = 0; i < theta.size(); ++i) theta[i] = 0.02 * (i % 2 ? 1.0 : -1.0);
  const auto& su = d.state_unit;
  std::vector<double> xb = {x6.y / su[0], x6.v / su[1], x6.p / su[2], x6.z / su[3], x6.h / su[4]};
  std::vector<double> xn = {0.01, 0.02, 0.1, 0.5, 0.1};
  ExpectJacobianMatchesCentralDifferences(r, {theta, xb, xn});
}

TEST(OutputErrorCost, JetJacobianMatchesCentralDifferencesFromRest) {
  const Fixture f;
  const PlantParams<double> base;
  const auto set = MakeFreeSet(DefaultFreeKeys(), base, {});
  // From rest through breakaway (the pulse starts at 0.05 s): derivatives stay finite at v = 0.
  SegmentData d = MakeSegment(f, 0, 800, SegmentStart::kRest);
  SegmentResidual r(base, set, d, OutputErrorConfig{});
  EXPECT_EQ(r.state_size(), 2);
  std::vector<double> theta(set.size(), 0.01);
  std::vector<double> xb = {1e-6 / d.state_unit[0], 5.0 / d.state_unit[2]};  // y0 = 1 µm, p0 = 5 Pa
  std::vector<double> xn = {0.0, 0.0, 0.0, 0.0, 0.0};
  ExpectJacobianMatchesCentralDifferences(r, {theta, xb, xn});
}

TEST(OutputErrorCost, ContinuityResidualsAndRestStartPhysics) {
  const Fixture f;
  const PlantParams<double> base;
  SegmentData d = MakeSegment(f, 0, 400, SegmentStart::kRest);  // stays at rest: u = 0 until 0.05 s
  const SegmentResidual r(base, {}, d, OutputErrorConfig{});
  // p0 = 10 Pa held by the bristles: z = 4·S_d·p0/σ0 exactly (below breakaway), v = 0, h = 0.
  const double xb[2] = {0.0, 10.0 / d.state_unit[2]};
  const PlantState<double> x0 = r.StartState(Plant<double>(base), xb);
  EXPECT_NEAR(x0.z, 4.0 * 198e-6 * 10.0 / 1.5e4, 1e-18);
  EXPECT_EQ(x0.v, 0.0);
  std::vector<double> res(static_cast<std::size_t>(r.num_residuals()));
  const double xn[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
  PlantState<double> end;
  const bool ok = r.Evaluate<double, double>(nullptr, xb, xn, res.data(), &end);
  ASSERT_TRUE(ok);
  ASSERT_EQ(r.num_continuity_residuals(), 5);
  const int c = r.num_data_residuals();
  // Continuity rows = (x_end − x_next)/c_j.
  EXPECT_DOUBLE_EQ(res[static_cast<std::size_t>(c + 0)], end.y / d.continuity_unit[0]);
  EXPECT_DOUBLE_EQ(res[static_cast<std::size_t>(c + 2)], end.p / d.continuity_unit[2]);
  // The valve relaxes from 10 Pa towards K_air·u_eff = 0 with T_air: p(0.04 s) = 10·e^(−0.5).
  EXPECT_NEAR(end.p, 10.0 * std::exp(-0.04 / 0.08), 1e-9);  // exact valve update
}

TEST(OutputErrorCost, DivergenceReturnsFalseNeverThrows) {
  const Fixture f;
  const PlantParams<double> base;
  const auto set = MakeFreeSet({"K_air"}, base, {});
  SegmentData d = MakeSegment(f, 0, 3000, SegmentStart::kRest);
  const SegmentResidual r(base, set, d, OutputErrorConfig{});
  const auto cost = MakeSegmentCost(r);
  // K_air ×e^12: 0.3 V would drive the stage at ~3e4 m/s, far past SimOptions::v_limit.
  std::vector<double> theta = {12.0}, xb = {0.0, 0.0}, xn(5, 0.0);
  const double* p[3] = {theta.data(), xb.data(), xn.data()};
  std::vector<double> res(static_cast<std::size_t>(cost->num_residuals()));
  std::vector<double> j0(res.size()), j1(res.size() * 2), j2(res.size() * 5);
  double* jac[3] = {j0.data(), j1.data(), j2.data()};
  EXPECT_FALSE(cost->Evaluate(p, res.data(), nullptr));
  EXPECT_FALSE(cost->Evaluate(p, res.data(), jac));
}

TEST(OutputErrorCost, RobustResidualSquaresToTheLoss) {
  const double a = 2.0;
  for (double r : {-7.0, -2.5, -1.0, 0.0, 0.3, 1.9, 2.1, 10.0}) {
    const double h = RobustResidual(r, RobustLoss::kHuber, a);
    const double s = r * r;
    const double huber = s <= a * a ? s : 2 * a * std::sqrt(s) - a * a;
    EXPECT_NEAR(h * h, huber, 1e-12 * std::max(1.0, huber));
    EXPECT_GE(h * r, 0.0);  // keeps the sign
    const double c = RobustResidual(r, RobustLoss::kCauchy, a);
    EXPECT_NEAR(c * c, a * a * std::log1p(s / (a * a)), 1e-12 * std::max(1.0, s));
  }
  // Derivatives through Jets: 1 at 0 for both; Huber's is continuous at the threshold a.
  using J = ceres::Jet<double, 1>;
  EXPECT_NEAR(RobustResidual(J(0.0, 0), RobustLoss::kCauchy, a).v[0], 1.0, 1e-15);
  EXPECT_NEAR(RobustResidual(J(1e-9, 0), RobustLoss::kHuber, a).v[0], 1.0, 1e-15);
  const double below = RobustResidual(J(a - 1e-9, 0), RobustLoss::kHuber, a).v[0];
  const double above = RobustResidual(J(a + 1e-9, 0), RobustLoss::kHuber, a).v[0];
  EXPECT_NEAR(below, above, 1e-8);  // C¹: ρ̃'(a) = 1 from both sides
  // A spike of 100 a costs like 2·100 a·a, not (100 a)²: Huber grows linearly.
  EXPECT_NEAR(std::pow(RobustResidual(100 * a, RobustLoss::kHuber, a), 2), 2 * 100 * a * a - a * a, 1e-9);
}

}  // namespace
}  // namespace pneutune
