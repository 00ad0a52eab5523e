// SPDX-License-Identifier: MIT
#include "pneutune/identify/free_parameters.h"

#include <gtest/gtest.h>

#include <cmath>

#include "pneutune/io/error.h"

namespace pneutune {
namespace {

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(FreeParameters, DefaultSetIsSpecSection1) {
  const std::vector<std::string> expected = {"sigma0", "sigma2", "Fc",    "dF",
                                             "vs",     "T_air",  "K_air", "u_bias"};
  EXPECT_EQ(DefaultFreeKeys(), expected);
}

TEST(FreeParameters, ParseFreeListCanonicalizesFs) {
  EXPECT_EQ(ParseFreeList("m, sigma2,Fs"), (std::vector<std::string>{"m", "sigma2", "dF"}));
  EXPECT_EQ(ParseFreeList("dF"), (std::vector<std::string>{"dF"}));
}

TEST(FreeParameters, BadFreeNamesNameTheKey) {
  EXPECT_NE(ErrorOf([] { ParseFreeList("sigma2,sigma9"); }).find("'sigma9'"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseFreeList("sigma2,,Fc"); }).find("empty"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseFreeList("Fc,Fs,dF"); }).find("twice"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseFreeList("u_max"); }).find("'u_max'"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseFreeList("v_zero"); }).find("not a fittable"), std::string::npos);
}

TEST(FreeParameters, ParseBound) {
  const auto [key, b] = ParseBound("sigma2=100:300");
  EXPECT_EQ(key, "sigma2");
  EXPECT_EQ(b.first, 100.0);
  EXPECT_EQ(b.second, 300.0);
  const auto open = ParseBound("u_bias=:0.1");
  EXPECT_TRUE(std::isnan(open.second.first));
  EXPECT_EQ(open.second.second, 0.1);
  EXPECT_NE(ErrorOf([] { ParseBound("sigma2=300:100"); }).find("lower < upper"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseBound("sigma2=abc:100"); }).find("'abc'"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseBound("sigma2"); }).find("key=lower:upper"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseBound("Fs=0:1"); }).find("dF"), std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseBound("sigmaX=0:1"); }).find("'sigmaX'"), std::string::npos);
}

TEST(FreeParameters, TransformsRoundTripAndScale) {
  const PlantParams<double> p;  // Table 2
  const auto set = MakeFreeSet({"sigma2", "u_bias", "dF", "k"}, p, {});
  ASSERT_EQ(set.size(), 4u);
  EXPECT_EQ(set[0].transform, ParamTransform::kLog);
  EXPECT_EQ(set[1].transform, ParamTransform::kLinear);
  EXPECT_EQ(set[2].transform, ParamTransform::kLinear);
  EXPECT_EQ(set[3].transform, ParamTransform::kLinear);
  // θ = 0 at the reference; one unit of a log parameter is one e-fold.
  EXPECT_DOUBLE_EQ(set[0].Value(0.0), 174.0);
  EXPECT_NEAR(set[0].Value(1.0), 174.0 * std::exp(1.0), 1e-12);
  EXPECT_NEAR(set[0].Theta(set[0].Value(0.37)), 0.37, 1e-14);
  EXPECT_NEAR(set[1].Theta(set[1].Value(-0.2)), -0.2, 1e-14);
  // u_bias (Table 2: 0) gets the 10 mV minimum scale, ΔF = 0.01 N its own value.
  EXPECT_DOUBLE_EQ(set[1].scale, 1e-2);
  EXPECT_NEAR(set[2].scale, 0.01, 1e-15);
  // Default physical bounds: log parameters within three decades, ΔF >= 0, |u_bias| <= 1 V.
  EXPECT_NEAR(set[0].lower, 0.174, 1e-12);
  EXPECT_NEAR(set[0].upper, 174000.0, 1e-9);
  EXPECT_EQ(set[2].lower, 0.0);
  EXPECT_EQ(set[1].lower, -1.0);
  EXPECT_NEAR(set[2].ThetaLower(), -1.0, 1e-12);  // (0 − 0.01)/0.01
}

TEST(FreeParameters, UserBoundsAndTheirErrors) {
  const PlantParams<double> p;
  const auto set = MakeFreeSet({"sigma2"}, p, {{"sigma2", {100.0, 300.0}}});
  EXPECT_EQ(set[0].lower, 100.0);
  EXPECT_EQ(set[0].upper, 300.0);
  EXPECT_NEAR(set[0].ThetaUpper(), std::log(300.0 / 174.0), 1e-14);
  EXPECT_NE(ErrorOf([&] {
              MakeFreeSet({"sigma2"}, p, {{"sigma2", {200.0, 300.0}}});
            }).find("outside its bounds"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              MakeFreeSet({"sigma2"}, p, {{"sigma2", {-1.0, 300.0}}});
            }).find("> 0"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              MakeFreeSet({"sigma2"}, p, {{"Fc", {0.1, 1.0}}});
            }).find("not in the free set"),
            std::string::npos);
  PlantParams<double> ideal = p;
  ideal.valve.T_air = 0.0;
  EXPECT_NE(ErrorOf([&] { MakeFreeSet({"T_air"}, ideal, {}); }).find("ideal valve"), std::string::npos);
}

TEST(FreeParameters, FsFollowsFcUnlessDeltaFIsFree) {
  const PlantParams<double> p;  // Fc = 0.4, Fs = 0.41
  const auto only_fc = MakeFreeSet({"Fc"}, p, {});
  const PlantParams<double> a = ApplyFree(p, only_fc, std::vector<double>{std::log(1.5)});
  EXPECT_NEAR(a.friction.Fc, 0.6, 1e-15);
  EXPECT_NEAR(a.friction.Fs, 0.61, 1e-15);  // ΔF = 0.01 N held
  const auto both = MakeFreeSet({"Fc", "dF"}, p, {});
  const PlantParams<double> b = ApplyFree(p, both, std::vector<double>{0.0, 1.0});
  EXPECT_NEAR(b.friction.Fs - b.friction.Fc, 0.02, 1e-15);
  PlantParams<double> c = p;
  SetFreeKeyValue(c, "Fc", 0.5);
  EXPECT_NEAR(c.friction.Fs, 0.51, 1e-15);
  SetFreeKeyValue(c, "dF", 0.0);
  EXPECT_EQ(c.friction.Fs, c.friction.Fc);
  EXPECT_EQ(FreeKeyValue(c, "dF"), 0.0);
}

TEST(FreeParameters, RecenterKeepsScalesAndBounds) {
  PlantParams<double> p;
  auto set = MakeFreeSet({"sigma2", "u_bias"}, p, {});
  p.friction.sigma2 = 200.0;
  p.valve.u_bias = 0.003;
  const auto re = Recenter(set, p);
  EXPECT_EQ(re[0].ref, 200.0);
  EXPECT_EQ(re[1].ref, 0.003);
  EXPECT_EQ(re[1].scale, set[1].scale);
  EXPECT_EQ(re[0].lower, set[0].lower);
  EXPECT_NEAR(re[0].ThetaLower(), std::log(0.174 / 200.0), 1e-14);
}

}  // namespace
}  // namespace pneutune
