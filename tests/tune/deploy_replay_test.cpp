// SPDX-License-Identifier: MIT
// Tests of tune/deploy_replay.h: the printed resolution a log's digits show, the comparison of
// the logged with the replayed u, the float bound.

#include "pneutune/tune/deploy_replay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace pneutune::tune {
namespace {

TEST(InferPrintedResolution, FixedDecimalsGiveOnePlaceForAllValues) {
  // printf("%.3f"): 12.345, 0.012, 1.234 (and 2.500 shows as 2.5: a trailing zero is invisible).
  const std::vector<double> v = {12.345, 0.012, 1.234, 2.5};
  const PrintedResolution p = InferPrintedResolution(v);
  EXPECT_EQ(p.significant_digits, 5);
  EXPECT_DOUBLE_EQ(p.finest_place, 1e-3);
  EXPECT_DOUBLE_EQ(p.At(12.345), 1e-3);
  EXPECT_DOUBLE_EQ(p.At(0.012), 1e-3);  // not finer than the finest place seen
  EXPECT_DOUBLE_EQ(p.At(2.5), 1e-3);    // the invisible trailing zeros do not make it coarser
}

TEST(InferPrintedResolution, SignificantDigitsGiveAPlacePerMagnitude) {
  // printf("%.3g"): the place follows the value.
  const std::vector<double> v = {1.23e-5, 4.56, 789.0};
  const PrintedResolution p = InferPrintedResolution(v);
  EXPECT_EQ(p.significant_digits, 3);
  EXPECT_DOUBLE_EQ(p.At(789.0), 1.0);
  EXPECT_DOUBLE_EQ(p.At(4.56), 1e-2);
  EXPECT_NEAR(p.At(1.23e-5), 1e-7, 1e-22);
}

TEST(InferPrintedResolution, AUnitConversionAddsNoDigits) {
  // "1234.5" mV read as 1.2345 V and divided back: not exactly 1234.5, but 15 digits round it back.
  const double mv = 1234.5 * 1e-3 / 1e-3;
  const std::vector<double> v = {mv};
  const PrintedResolution p = InferPrintedResolution(v);
  EXPECT_EQ(p.significant_digits, 5);
  EXPECT_DOUBLE_EQ(p.At(mv), 0.1);
}

TEST(InferPrintedResolution, NothingToInferFromZeros) {
  const std::vector<double> v = {0.0, 0.0, -0.0};
  const PrintedResolution p = InferPrintedResolution(v);
  EXPECT_EQ(p.significant_digits, 0);
  EXPECT_EQ(p.At(0.0), 0.0);
}

TEST(InferPrintedResolution, ShortestRoundTripDigitsGiveRoundingLevelResolution) {
  const std::vector<double> v = {0.015630387302187767, 1.8861988632593657};
  const PrintedResolution p = InferPrintedResolution(v);
  EXPECT_EQ(p.significant_digits, kMaxInferredDigits);
  EXPECT_LT(p.At(1.8861988632593657), 1e-13);
}

TEST(UTolerance, SumsItsTerms) {
  UTolerance t;
  t.printed = InferPrintedResolution(std::vector<double>{1.234567, 0.000001});  // %.6f
  t.quantization = 1e-3;
  t.float_bound = 2e-4;
  const double u = 1.5;
  EXPECT_NEAR(t.At(u), 0.5e-6 + 0.5e-3 + 2e-4, 1e-14);
  // In mV: the printed place is in mV, the tolerance in V.
  UTolerance mv;
  mv.u_scale = 1e-3;
  mv.printed = InferPrintedResolution(std::vector<double>{1234.5, 12.5});  // %.1f mV
  EXPECT_NEAR(mv.At(1.2345), 0.5 * 0.1e-3, 1e-14);
}

ControllerReplay ReplayOf(std::vector<double> u) {
  ControllerReplay r;
  r.samples = u.size();
  r.u = std::move(u);
  return r;
}

TEST(CompareU, NamesTheFirstSampleBeyondTheTolerance) {
  const std::vector<double> t = {0.0, 0.1, 0.2, 0.3, 0.4};
  const std::vector<double> logged = {1.0, 1.0, 1.0, 1.0, 1.0};
  UTolerance tol;
  tol.quantization = 0.02;  // ±0.01 V
  const UComparison c = CompareU(t, logged, ReplayOf({1.0, 1.005, 1.02, 1.5, 1.0}), tol);
  EXPECT_TRUE(c.differs);
  EXPECT_EQ(c.first_index, 2u);
  EXPECT_DOUBLE_EQ(c.first_t, 0.2);
  EXPECT_NEAR(c.first_abs_du, 0.02, 1e-12);
  EXPECT_NEAR(c.max_abs_du, 0.5, 1e-12);
  EXPECT_EQ(c.max_index, 3u);
  EXPECT_EQ(c.samples, 5u);
  EXPECT_FALSE(c.replay_stopped);
}

TEST(CompareU, AgreesWithinTheTolerance) {
  const std::vector<double> t = {0.0, 0.1, 0.2};
  const std::vector<double> logged = {1.0, 2.0, 3.0};
  UTolerance tol;
  tol.quantization = 0.02;
  const UComparison c = CompareU(t, logged, ReplayOf({1.0, 2.009, 2.991}), tol);
  EXPECT_FALSE(c.differs);
  EXPECT_NEAR(c.max_abs_du, 0.009, 1e-12);
}

TEST(CompareU, AReplayThatStoppedPartsWhereItStopped) {
  const std::vector<double> t = {0.0, 0.1, 0.2};
  const std::vector<double> logged = {1.0, 2.0, 3.0};
  ControllerReplay r = ReplayOf({1.0});
  r.ok = false;
  const UComparison c = CompareU(t, logged, r, UTolerance{});
  EXPECT_TRUE(c.differs);
  EXPECT_TRUE(c.replay_stopped);
  EXPECT_EQ(c.first_index, 1u);
  EXPECT_EQ(c.samples, 1u);
}

TEST(FloatBound, IsTheMeasuredDifferenceTimesTheFactorPlusOneFloatRounding) {
  const ControllerReplay d = ReplayOf({1.0, -2.0, 0.5});
  const ControllerReplay f = ReplayOf({1.0 + 1e-6, -2.0, 0.5 - 3e-6});
  EXPECT_NEAR(FloatBound(d, f), kFloatSafetyFactor * 3e-6 + std::ldexp(2.0, -24), 1e-15);
}

}  // namespace
}  // namespace pneutune::tune
