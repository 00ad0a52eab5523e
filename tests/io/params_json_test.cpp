// SPDX-License-Identifier: MIT
#include "pneutune/io/params_json.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/model/plant_validity.h"

namespace pneutune {
namespace {

std::filesystem::path TestDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::filesystem::path(::testing::TempDir()) /
         ("params_json_test_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
}

// A file in the test's own scratch directory (ctest runs tests in parallel); removed afterwards.
std::string TempPath(const std::string& name) {
  std::filesystem::create_directories(TestDir());
  return (TestDir() / name).string();
}

class ParamsJson : public ::testing::Test {
 protected:
  void TearDown() override { std::filesystem::remove_all(TestDir()); }
};

// Bitwise equality of every parameter (so -0.0 vs 0.0 or one ulp would show).
void ExpectSameBits(const PlantParams<double>& a, const PlantParams<double>& b) {
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    const double x = PlantParamRef(a, i), y = PlantParamRef(b, i);
    EXPECT_EQ(std::memcmp(&x, &y, sizeof x), 0)
        << kPlantParamNames[i].group << "." << kPlantParamNames[i].key << ": " << x << " vs " << y;
  }
}

nlohmann::json Table2Json() { return PlantToJson(PlantParams<double>{}); }

// The message PlantFromJson throws for `j` ("" if none).
std::string ErrorOf(const nlohmann::json& j) {
  try {
    PlantFromJson(j, "plant.json");
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError for " << j.dump();
  return "";
}

TEST_F(ParamsJson, PaperTable2FileEqualsDefaults) {
  const PlantFile f = ReadPlantFile(PNEUTUNE_SOURCE_DIR "/data/plants/paper-table2.json");
  ExpectSameBits(f.params, PlantParams<double>{});
  EXPECT_TRUE(f.extra.empty());
}

TEST_F(ParamsJson, RoundTripIsExact) {
  // Random bit patterns in each parameter's valid range: write, read, compare bits.
  std::mt19937_64 rng(534);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const std::string path = TempPath("plant.json");
  for (int trial = 0; trial < 200; ++trial) {
    PlantParams<double> p;
    for (std::size_t i = 0; i < kNumPlantParams; ++i) {
      double& x = PlantParamRef(p, i);
      x *= std::exp2(8.0 * unit(rng) - 4.0) * (1.0 + 1e-3 * unit(rng));  // arbitrary mantissas
    }
    p.valve.u_bias = 0.01 * (unit(rng) - 0.5);
    // Within the plausible pressure span at a full command (CheckPlant).
    const double u_full = std::max(std::abs(p.valve.u_min), std::abs(p.valve.u_max)) + 0.005;
    p.valve.K_air = std::min(p.valve.K_air, 0.5 * kMaxPressureSpan / u_full);
    p.friction.Fs = p.friction.Fc * (1.0 + unit(rng));
    if (trial == 0) p.valve.u_bias = -0.0;  // the sign of zero survives too
    if (trial == 1) p.stage.m = std::numeric_limits<double>::denorm_min();
    if (trial == 2) p.friction.sigma0 = std::numeric_limits<double>::max();
    WritePlantFile(path, p);
    const PlantFile back = ReadPlantFile(path);
    ExpectSameBits(back.params, p);
    if (::testing::Test::HasFailure()) break;
  }
}

TEST_F(ParamsJson, ExtraSectionsKeptVerbatim) {
  const std::string path = TempPath("fit.json");
  nlohmann::json extra;
  extra["fit"] = {
      {"cost", 1.25e-9}, {"free", {"sigma0", "Fc"}}, {"logs", {{{"path", "a.csv"}, {"sha256", "ab"}}}}};
  extra["name"] = "bench stage 2";
  extra["provenance"] = {{"tool", "pneutune 0.1.0"}};
  WritePlantFile(path, PlantParams<double>{}, extra);
  const PlantFile f = ReadPlantFile(path);
  EXPECT_EQ(f.extra, extra);
  // Written in file order, groups and keys as in docs/file-formats.md, extras after the parameters.
  const std::string text = ReadFile(path);
  EXPECT_LT(text.find("\"stage\""), text.find("\"valve\""));
  EXPECT_LT(text.find("\"valve\""), text.find("\"friction\""));
  EXPECT_LT(text.find("\"friction\""), text.find("\"fit\""));
  EXPECT_LT(text.find("\"sigma0\""), text.find("\"v_zero\""));
  EXPECT_EQ(f.path, path);
  ExpectSameBits(f.params, PlantParams<double>{});
}

TEST_F(ParamsJson, WriteRefusesWhatCouldNotBeReadBack) {
  const std::string path = TempPath("bad.json");
  PlantParams<double> p;
  p.friction.Fs = 0.3;  // < Fc = 0.4
  try {
    WritePlantFile(path, p);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              path + " (parameters to write): friction.Fs: expected a number >= Fc (0.4), got 0.3");
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_THROW(WritePlantFile(path, PlantParams<double>{}, {{"stage", 1}}), std::invalid_argument);
  EXPECT_THROW(WritePlantFile(path, PlantParams<double>{}, {{"fitt", 1}}), std::invalid_argument);
}

TEST_F(ParamsJson, OptionalKeysTakeDefaults) {
  nlohmann::json j = Table2Json();
  j["valve"].erase("u_bias");
  j["valve"].erase("u_min");
  j["valve"].erase("u_max");
  j["friction"].erase("T");
  j["friction"].erase("v_zero");
  j["friction"]["Fs"] = 0.5;
  const PlantParams<double> p = PlantFromJson(j, "plant.json");
  EXPECT_EQ(p.valve.u_bias, 0.0);
  EXPECT_EQ(p.valve.u_min, -5.0);
  EXPECT_EQ(p.valve.u_max, 5.0);
  EXPECT_EQ(p.friction.T_inertia, 0.0);
  EXPECT_EQ(p.friction.v_zero, 1e-6);
  EXPECT_EQ(p.friction.Fs, 0.5);
  // Integers are numbers too.
  j["stage"]["m"] = 15;
  EXPECT_EQ(PlantFromJson(j, "plant.json").stage.m, 15.0);
}

TEST_F(ParamsJson, UnknownKeys) {
  nlohmann::json j = Table2Json();
  j["friction"]["sigma_0"] = 1.0;
  const std::string e = ErrorOf(j);
  EXPECT_EQ(e.rfind("plant.json: friction.sigma_0: unknown key (expected one of: sigma0, sigma1", 0), 0u)
      << e;
  j = Table2Json();
  j["controller"] = "ppc-smc";
  EXPECT_EQ(ErrorOf(j).rfind("plant.json: controller: unknown key", 0), 0u) << ErrorOf(j);
  j = Table2Json();
  j["stage"]["mass"] = 15.0;
  EXPECT_EQ(ErrorOf(j).rfind("plant.json: stage.mass: unknown key", 0), 0u);
}

TEST_F(ParamsJson, MissingKeys) {
  for (const auto& [group, key] : kPlantParamNames) {
    const std::string g(group), k(key);
    if (k == "u_bias" || k == "u_min" || k == "u_max" || k == "T" || k == "v_zero") continue;  // optional
    nlohmann::json j = Table2Json();
    j[g].erase(k);
    EXPECT_EQ(ErrorOf(j),
              "plant.json: " + g + "." + k + ": expected a number (required key missing), got nothing");
  }
  nlohmann::json j = Table2Json();
  j.erase("valve");
  EXPECT_EQ(ErrorOf(j), "plant.json: valve: expected an object (required key missing), got nothing");
}

TEST_F(ParamsJson, WrongTypes) {
  nlohmann::json j = Table2Json();
  j["stage"]["m"] = "15";
  EXPECT_EQ(ErrorOf(j), "plant.json: stage.m: expected a number, got string \"15\"");
  j = Table2Json();
  j["friction"]["n"] = nullptr;
  EXPECT_EQ(ErrorOf(j), "plant.json: friction.n: expected a number, got null");
  j = Table2Json();
  j["valve"] = 42000.0;
  EXPECT_EQ(ErrorOf(j), "plant.json: valve: expected an object, got number 42000.0");
  EXPECT_EQ(ErrorOf(nlohmann::json::array()), "plant.json: top level: expected an object, got an array");
  j = Table2Json();
  j["fit"] = "yes";
  EXPECT_EQ(ErrorOf(j), "plant.json: fit: expected an object, got string \"yes\"");
  j = Table2Json();
  j["name"] = 3;
  EXPECT_EQ(ErrorOf(j), "plant.json: name: expected a string, got number 3");
}

TEST_F(ParamsJson, ImpossibleValues) {
  struct Case {
    const char* group;
    const char* key;
    double value;
    const char* expected;
  };
  const Case cases[] = {
      {"stage", "m", 0.0, "a number > 0"},
      {"stage", "m", -15.0, "a number > 0"},
      {"stage", "S_d", 0.0, "a number > 0"},
      {"stage", "k", -0.01, "a number >= 0"},
      {"valve", "T_air", -0.08, "a number >= 0"},
      {"valve", "K_air", 0.0, "a number > 0"},
      {"valve", "u_max", -5.0, "a number > u_min (-5)"},
      {"friction", "sigma0", 0.0, "a number > 0"},
      {"friction", "sigma1", -0.01, "a number >= 0"},
      {"friction", "sigma2", -1.0, "a number >= 0"},
      {"friction", "Fc", -0.4, "a number >= 0"},
      {"friction", "Fs", 0.3, "a number >= Fc (0.4)"},
      {"friction", "vs", 0.0, "a number > 0"},
      {"friction", "n", 0.0, "a number > 0"},
      {"friction", "vb", -0.005, "a number > 0"},
      {"friction", "T", -1.0, "a number >= 0"},
      {"friction", "tau_hp", 0.0, "a number > 0"},
      {"friction", "tau_hn", -0.2, "a number > 0"},
      {"friction", "tau_h0", 0.0, "a number > 0"},
      {"friction", "v_zero", 0.0, "a number > 0"},
  };
  for (const Case& c : cases) {
    nlohmann::json j = Table2Json();
    j[c.group][c.key] = c.value;
    EXPECT_EQ(ErrorOf(j), std::string("plant.json: ") + c.group + "." + c.key + ": expected " + c.expected +
                              ", got " + FormatDouble(c.value));
  }
  // Fs = 0 with Fc = 0 is still impossible (no breakaway force): the > 0 rule names it.
  nlohmann::json j = Table2Json();
  j["friction"]["Fc"] = 0.0;
  j["friction"]["Fs"] = 0.0;
  EXPECT_EQ(ErrorOf(j), "plant.json: friction.Fs: expected a number > 0, got 0");
  // Boundary values that are allowed.
  j = Table2Json();
  j["friction"]["Fs"] = 0.4;  // Fs = Fc: no Stribeck dip
  j["valve"]["T_air"] = 0.0;  // ideal actuator
  j["stage"]["k"] = 0.0;
  EXPECT_NO_THROW(PlantFromJson(j, "plant.json"));
}

TEST_F(ParamsJson, ValidatePlantCatchesNaN) {
  PlantParams<double> p;
  p.friction.vs = std::nan("");
  try {
    ValidatePlant(p, "fit result");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "fit result: friction.vs: expected a finite number, got nan");
  }
  p = {};
  p.valve.u_min = -std::numeric_limits<double>::infinity();
  EXPECT_THROW(ValidatePlant(p, "x"), InputError);
}

TEST_F(ParamsJson, FileErrorsNameTheFile) {
  const std::string path = TempPath("syntax.json");
  std::ofstream(path) << "{\n  \"stage\": {\"m\": 15.0,, \"S_d\": 1}\n}\n";
  try {
    ReadPlantFile(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    // The second "," is on line 2, column 23.
    EXPECT_EQ(std::string(e.what()).rfind(path + ":2:23: invalid JSON", 0), 0u) << e.what();
  }
  std::ofstream(path) << "{\"stage\": {\"m\": NaN}}";
  EXPECT_THROW(ReadPlantFile(path), InputError);  // NaN is not JSON
  std::ofstream(path) << "{\n\"stage\": {\"m\":\n 1e400}}";
  try {
    ReadPlantFile(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    // Overflow is nlohmann's out_of_range, not parse_error; it must still be an InputError
    // pointing at the literal (line 3, column 2).
    EXPECT_EQ(std::string(e.what()).rfind(path + ":3:2: invalid JSON: number overflow", 0), 0u) << e.what();
  }
  try {
    ReadPlantFile(TempPath("missing.json"));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.json: cannot open"), std::string::npos) << e.what();
  }
  std::ofstream(path) << DumpJson(Table2Json());
  nlohmann::json j = Table2Json();
  j["friction"]["Fs"] = 0.3;
  std::ofstream(path) << DumpJson(j);
  try {
    ReadPlantFile(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": friction.Fs: expected a number >= Fc (0.4), got 0.3");
  }
}

}  // namespace
}  // namespace pneutune
