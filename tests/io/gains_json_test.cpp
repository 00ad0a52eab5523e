// SPDX-License-Identifier: MIT
// Gains files: the shipped files parse and round-trip; every bad input (unknown, missing and
// mistyped keys, impossible values) throws an InputError that names the file and the key and
// says what was expected and what was found.

#include "pneutune/io/gains_json.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {
namespace {

std::string Shipped(const char* name) { return std::string(PNEUTUNE_SOURCE_DIR) + "/data/gains/" + name; }

nlohmann::json PpcJson() { return GainsToJson(ControllerSpec{PpcSmcGains{}}); }

// The message of the InputError `j` produces, or "" if it parses.
std::string ErrorOf(const nlohmann::json& j) {
  try {
    GainsFromJson(j, "g.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(GainsJson, ShippedFilesParse) {
  const GainsFile paper = ReadGainsFile(Shipped("paper-table2-ppc-smc.json"));
  const auto& g = std::get<PpcSmcGains>(paper.spec.gains);
  // Table 2 as printed.
  EXPECT_EQ(g.b0, 0.6);
  EXPECT_EQ(g.h_d, 100.0);
  EXPECT_EQ(g.rdd_max, 5.0);
  EXPECT_EQ(g.accel_unit, "mm/s^2");
  EXPECT_DOUBLE_EQ(g.RddMaxSi(), 5e-3);
  EXPECT_TRUE(paper.extra.contains("reading"));
  const GainsFile def = ReadGainsFile(Shipped("default-ppc-smc.json"));
  const auto& d = std::get<PpcSmcGains>(def.spec.gains);
  EXPECT_EQ(d.b0, 20.0);
  EXPECT_EQ(d.accel_unit, "m/s^2");
  EXPECT_EQ(ReadGainsFile(Shipped("start-pi-d.json")).spec.kind(), ControllerKind::kPiD);
  EXPECT_EQ(ReadGainsFile(Shipped("start-pdd2.json")).spec.kind(), ControllerKind::kPdD2);
}

TEST(GainsJson, RoundTripKeepsEveryBitAndTheExtraSections) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("pneutune_gains_json_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "g.json").string();
  PpcSmcGains g;
  g.K = 0.1 + 0.2;  // not representable in short decimal
  g.h_d_unit = "Hz";
  g.anti_windup = false;
  nlohmann::json extra = {{"tuning", {{"objective", "itae"}, {"evaluations", 321}}}, {"notes", "hello"}};
  WriteGainsFile(path, ControllerSpec{g}, extra);
  const GainsFile back = ReadGainsFile(path);
  const auto& b = std::get<PpcSmcGains>(back.spec.gains);
  EXPECT_EQ(b.K, 0.1 + 0.2);
  EXPECT_EQ(b.h_d_unit, "Hz");
  EXPECT_FALSE(b.anti_windup);
  EXPECT_EQ(back.extra.at("tuning").at("evaluations"), 321);
  EXPECT_EQ(back.extra.at("notes"), "hello");
  for (const ControllerSpec& spec : {ControllerSpec{PiDGains{}}, ControllerSpec{PdD2Gains{}}}) {
    WriteGainsFile(path, spec);
    EXPECT_EQ(NumericGainList(ReadGainsFile(path).spec), NumericGainList(spec));
  }
  // A section a gains file may not hold is refused before anything is written.
  EXPECT_THROW(WriteGainsFile(path, ControllerSpec{g}, {{"fit", 1}}), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST(GainsJson, StructuralErrorsNameTheKey) {
  nlohmann::json j = PpcJson();
  j["gains"]["Kx"] = 1.0;
  EXPECT_NE(ErrorOf(j).find("g.json: gains.Kx: unknown key"), std::string::npos) << ErrorOf(j);
  j = PpcJson();
  j["gains"].erase("b0");
  EXPECT_NE(ErrorOf(j).find("g.json: gains.b0: expected a number (required key missing)"), std::string::npos)
      << ErrorOf(j);
  j = PpcJson();
  j["gains"]["K"] = "20";
  EXPECT_NE(ErrorOf(j).find("g.json: gains.K: expected a number, got string \"20\""), std::string::npos)
      << ErrorOf(j);
  j = PpcJson();
  j["controller"] = "pid";
  EXPECT_NE(ErrorOf(j).find("g.json: controller: expected \"ppc-smc\", \"pi-d\" or \"pdd2\", got \"pid\""),
            std::string::npos)
      << ErrorOf(j);
  j = PpcJson();
  j.erase("gains");
  EXPECT_NE(ErrorOf(j).find("g.json: gains: expected an object"), std::string::npos) << ErrorOf(j);
  j = PpcJson();
  j["fit"] = nlohmann::json::object();
  EXPECT_NE(ErrorOf(j).find("g.json: fit: unknown key"), std::string::npos) << ErrorOf(j);
  j = PpcJson();
  j["gains"]["anti_windup"] = 1;
  EXPECT_NE(ErrorOf(j).find("gains.anti_windup: expected true or false"), std::string::npos) << ErrorOf(j);
  j = PpcJson();
  j["tuning"] = "fast";
  EXPECT_NE(ErrorOf(j).find("g.json: tuning: expected an object"), std::string::npos) << ErrorOf(j);
  // PI-D keys are not PPC-SMC keys.
  j = GainsToJson(ControllerSpec{PiDGains{}});
  j["gains"]["b0"] = 1.0;
  EXPECT_NE(ErrorOf(j).find("gains.b0: unknown key"), std::string::npos) << ErrorOf(j);
}

TEST(GainsJson, ImpossibleValuesNameTheKeyWithExpectedAndActual) {
  struct Case {
    const char* key;
    double value;
    const char* expected;
  };
  const Case cases[] = {
      {"K", 0.0, "gains.K: expected a number > 0, got 0 (controller ppc-smc)"},
      {"K", -1.0, "gains.K: expected a number > 0, got -1"},
      {"g_s", 0.0, "gains.g_s: expected a number > 0"},
      {"g_s", 100.0, "gains.g_s: expected a number < g_d (100), got 100"},
      {"g_s", 120.0, "gains.g_s: expected a number < g_d (100), got 120"},
      {"g_d", -5.0, "gains.g_d: expected a number > 0"},
      {"T_LPF", 0.0, "gains.T_LPF: expected a number > 0"},
      {"p_inf", 0.0, "gains.p_inf: expected a number > 0"},
      {"p0", 0.01, "gains.p0: expected a number > p_inf (0.01), got 0.01"},
      {"p0", 0.005, "gains.p0: expected a number > p_inf"},
      {"lambda", 0.0, "gains.lambda: expected a number > 0"},
      {"sigma_L", 0.0, "gains.sigma_L: expected a number in (0, 1], got 0"},
      {"sigma_L", 1.5, "gains.sigma_L: expected a number in (0, 1], got 1.5"},
      {"sigma_R", -0.2, "gains.sigma_R: expected a number in (0, 1], got -0.2"},
      {"rdd_max", -1.0, "gains.rdd_max: expected a number >= 0"},
      {"b0", 0.0, "gains.b0: expected a number > 0"},
      {"h_d", -100.0, "gains.h_d: expected a number > 0"},
  };
  for (const Case& c : cases) {
    nlohmann::json j = PpcJson();
    j["gains"][c.key] = c.value;
    const std::string msg = ErrorOf(j);
    EXPECT_NE(msg.find(std::string("g.json: ") + c.expected), std::string::npos)
        << c.key << " = " << c.value << ": " << msg;
  }
  // σ = 1 is allowed (the interval (0, 1] of the issue).
  nlohmann::json j = PpcJson();
  j["gains"]["sigma_R"] = 1.0;
  EXPECT_EQ(ErrorOf(j), "");
  j = PpcJson();
  j["gains"]["h_d_unit"] = "rpm";
  EXPECT_NE(ErrorOf(j).find("gains.h_d_unit: expected \"rad/s\" or \"Hz\", got \"rpm\""), std::string::npos)
      << ErrorOf(j);
  j = PpcJson();
  j["gains"]["accel_unit"] = "g";
  EXPECT_NE(ErrorOf(j).find("gains.accel_unit"), std::string::npos);
  // Baselines.
  j = GainsToJson(ControllerSpec{PiDGains{}});
  j["gains"]["T_LPF"] = -0.01;
  EXPECT_NE(
      ErrorOf(j).find("gains.T_LPF: expected a number >= 0 (0 = unfiltered), got -0.01 (controller pi-d)"),
      std::string::npos)
      << ErrorOf(j);
  j = GainsToJson(ControllerSpec{PiDGains{}});
  j["gains"]["Kp"] = 0.0;
  j["gains"]["Ki"] = 0.0;
  EXPECT_NE(ErrorOf(j).find("gains.Kp: expected Kp > 0 or Ki > 0"), std::string::npos) << ErrorOf(j);
  j = GainsToJson(ControllerSpec{PdD2Gains{}});
  j["gains"]["Kdd"] = -1.0;
  EXPECT_NE(ErrorOf(j).find("gains.Kdd: expected a number >= 0, got -1 (controller pdd2)"), std::string::npos)
      << ErrorOf(j);
}

TEST(GainsJson, FileErrorsNameTheFile) {
  try {
    ReadGainsFile("/nonexistent/g.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/g.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(GainsFromJson(nlohmann::json::array(), "a.json"), InputError);
}

TEST(GainsJson, HdUnitAndAccelUnitConversions) {
  PpcSmcGains g;
  g.h_d = 100.0;
  g.h_d_unit = "Hz";
  EXPECT_DOUBLE_EQ(g.HdRadPerS(), 2 * M_PI * 100.0);
  g.accel_unit = "mm/s^2";
  EXPECT_DOUBLE_EQ(g.ReachSi(), 1e-3);
}

}  // namespace
}  // namespace pneutune
