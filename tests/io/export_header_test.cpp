// SPDX-License-Identifier: MIT
// The exported C99 header: include guard, one constant per gain with unit and paper symbol,
// provenance block; switches are int 0/1 usable in #if; it compiles with cc -std=c99 -Wall
// -Wextra -pedantic -Werror, and the values a C program reads from it are bit-identical to the
// gains and the model copy's plant (round trip through the C compiler), or, with float literals,
// to the nearest floats.

#include "pneutune/io/export_header.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "pneutune/control/ppc_smc.h"
#include "pneutune/io/error.h"
#include "pneutune/io/params_json.h"
#include "pneutune/model/lugre_film_friction.h"
#include "pneutune/sim/closed_loop.h"

namespace pneutune {
namespace {

ExportProvenance Prov() {
  return {"data/gains/x.json",    std::string(64, 'a'),  "", "",
          "2025-07-15T00:00:00Z", "pneutune-tune 0.1.0", ""};
}

TEST(ExportHeader, LayoutAndComments) {
  PpcSmcGains g;
  g.h_d = 100.0;
  g.h_d_unit = "Hz";
  g.accel_unit = "mm/s^2";
  const std::string h = MakeGainsHeader(ControllerSpec{g}, Prov());
  EXPECT_NE(h.find("#ifndef PNEUTUNE_GAINS_H\n#define PNEUTUNE_GAINS_H\n"), std::string::npos);
  EXPECT_NE(h.find("#endif /* PNEUTUNE_GAINS_H */\n"), std::string::npos);
  EXPECT_NE(h.find(" * Source gains file: data/gains/x.json"), std::string::npos);
  EXPECT_NE(h.find(" *   SHA-256:         " + std::string(64, 'a')), std::string::npos);
  EXPECT_NE(h.find(" * Date (UTC):        2025-07-15T00:00:00Z"), std::string::npos);
  EXPECT_NE(h.find(" * Tool version:      pneutune-tune 0.1.0"), std::string::npos);
  EXPECT_NE(h.find("#define PNEUTUNE_CONTROLLER_PPC_SMC 1"), std::string::npos);
  // Unit and symbol in the comment above each constant; values as the controller uses them.
  EXPECT_NE(h.find("[1/s] (paper: K, eq. (24)) */\n#define PNEUTUNE_K (20.0)"), std::string::npos) << h;
  EXPECT_NE(
      h.find("[rad/s] (paper: h_d, Table 2); file: 100 Hz */\n#define PNEUTUNE_H_D (628.3185307179587)"),
      std::string::npos)
      << h;
  EXPECT_NE(h.find("#define PNEUTUNE_RDD_MAX (0.005)"), std::string::npos);
  EXPECT_NE(h.find("#define PNEUTUNE_REACH (0.001)"), std::string::npos);
  // Switches are plain ints (an #if cannot evaluate "(1.0)").
  EXPECT_NE(h.find("#define PNEUTUNE_ANTI_WINDUP 1\n"), std::string::npos) << h;
  EXPECT_NE(h.find("#define PNEUTUNE_FILTERED 1\n"), std::string::npos) << h;
  EXPECT_NE(h.find("#define PNEUTUNE_HAS_MODEL 0\n"), std::string::npos) << h;
  EXPECT_NE(h.find("#define PNEUTUNE_SINGLE_PRECISION 0\n"), std::string::npos) << h;
  EXPECT_NE(h.find("#define PNEUTUNE_DT (1e-04)"), std::string::npos) << h;
  // Units as in control/gains.h: g_d [1/s^2], b0 [1/s] (the unit of s).
  EXPECT_NE(h.find("[1/s^2] (paper: g_d, eq. (17)) */\n#define PNEUTUNE_G_D"), std::string::npos) << h;
  EXPECT_NE(h.find("[1/s] (paper: b_0, Table 2) */\n#define PNEUTUNE_B0"), std::string::npos) << h;
  EXPECT_EQ(h.find("#define PNEUTUNE_MODEL_"), std::string::npos);
  for (char c : h) EXPECT_TRUE(c == '\n' || (c >= 0x20 && c < 0x7f)) << "non-ASCII byte " << int(c);
}

TEST(ExportHeader, CommentsCannotBeClosedFromTheSourcePath) {
  ExportProvenance p = Prov();
  p.source = "evil*/ int x; /*.json";
  const std::string h = MakeGainsHeader(ControllerSpec{PdD2Gains{}}, p);
  EXPECT_EQ(h.find("evil*/"), std::string::npos);
  EXPECT_THROW(MakeGainsHeader(ControllerSpec{PdD2Gains{}}, p, ExportOptions{"9BAD", ""}), InputError);
  EXPECT_THROW(MakeGainsHeader(ControllerSpec{PdD2Gains{}}, p, ExportOptions{"OK_", "bad-guard"}),
               InputError);
}

TEST(ExportHeader, ReservedIdentifiersAreRefused) {
  const ExportProvenance p = Prov();
  const ControllerSpec spec{PdD2Gains{}};
  for (const char* prefix : {"_", "_X", "__", "__x"}) {  // "_" + "GAINS_H" is "_GAINS_H"
    try {
      MakeGainsHeader(spec, p, ExportOptions{prefix, ""});
      ADD_FAILURE() << "prefix accepted: " << prefix;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("prefix: ", 0), 0u) << e.what();
    }
  }
  for (const char* guard : {"_GAINS_H", "__GAINS_H"}) {
    try {
      MakeGainsHeader(spec, p, ExportOptions{"OK_", guard});
      ADD_FAILURE() << "guard accepted: " << guard;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("guard: ", 0), 0u) << e.what();
    }
  }
  // A leading '_' and a lowercase letter is not reserved for macros; nor is an inner "__".
  EXPECT_NO_THROW(MakeGainsHeader(spec, p, ExportOptions{"_p", ""}));
  EXPECT_NO_THROW(MakeGainsHeader(spec, p, ExportOptions{"OK_", "my_gains_h"}));
}

TEST(ExportHeader, CDoubleLiterals) {
  EXPECT_EQ(CDoubleLiteral(20.0), "20.0");
  EXPECT_EQ(CDoubleLiteral(-5.0), "-5.0");
  EXPECT_EQ(CDoubleLiteral(0.1), "0.1");
  EXPECT_EQ(CDoubleLiteral(1.5e-5), "1.5e-05");
  EXPECT_EQ(std::strtod(CDoubleLiteral(0.1 + 0.2).c_str(), nullptr), 0.1 + 0.2);
}

TEST(ExportHeader, CFloatLiteralsHoldTheNearestFloat) {
  EXPECT_EQ(CFloatLiteral(20.0), "20.0f");
  EXPECT_EQ(CFloatLiteral(-5.0), "-5.0f");
  EXPECT_EQ(CFloatLiteral(0.0), "0.0f");
  EXPECT_EQ(CFloatLiteral(0.1), "0.1f");  // shortest digits of the float nearest 0.1
  for (double x : {0.1 + 0.2, 198e-6, 1.0 / 3.0, 628.3185307179586, 1e-9, 42000.0}) {
    const std::string s = CFloatLiteral(x);
    ASSERT_EQ(s.back(), 'f') << s;
    EXPECT_EQ(std::strtof(s.c_str(), nullptr), static_cast<float>(x)) << s;  // reads back exactly
  }
  EXPECT_THROW(CFloatLiteral(1e39), InputError);   // beyond FLT_MAX
  EXPECT_THROW(CFloatLiteral(1e-40), InputError);  // subnormal in float
  EXPECT_THROW(CFloatLiteral(1e-50), InputError);  // rounds to 0
}

TEST(ExportHeader, FloatLiteralsAreTheNearestFloatsAndNamedInErrors) {
  ExportOptions opt;
  opt.float_literals = true;
  PpcSmcGains g;
  g.K = 0.1 + 0.2;
  const PlantParams<double> model;
  for (const auto& c : ExportedConstants(ControllerSpec{g}, &model, opt)) {
    EXPECT_EQ(c.value, static_cast<double>(static_cast<float>(c.value))) << c.macro;
  }
  const std::string h = MakeGainsHeader(ControllerSpec{g}, Prov(), opt, &model);
  EXPECT_NE(h.find("#define PNEUTUNE_K (0.3f)"), std::string::npos) << h;
  EXPECT_NE(h.find("#define PNEUTUNE_MODEL_S_D (0.000198f)"), std::string::npos) << h;
  EXPECT_NE(h.find("#define PNEUTUNE_ANTI_WINDUP 1\n"), std::string::npos);
  EXPECT_NE(h.find("#define PNEUTUNE_SINGLE_PRECISION 1\n"), std::string::npos);
  PlantParams<double> tiny = model;
  tiny.friction.v_zero = 1e-40;
  try {
    (void)ExportedConstants(ControllerSpec{g}, &tiny, opt);
    ADD_FAILURE() << "a subnormal float was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("float_literals: PNEUTUNE_MODEL_V_ZERO: "), std::string::npos)
        << e.what();
  }
}

// Every constant is the value the controller and its model copy are built from: each gain of the
// gains-file table, the unit conversions, the switches, the sample period, all 21 plant values.
TEST(ExportHeader, ConstantsAreWhatTheControllerUses) {
  PpcSmcGains g;
  g.h_d_unit = "Hz";
  g.accel_unit = "mm/s^2";
  g.anti_windup = false;
  PlantParams<double> model;
  model.valve.T_air = 0.0;
  model.friction.v_zero = 3e-6;
  ExportOptions opt;
  opt.dt = 2.5e-4;
  std::map<std::string, ExportedConstant> by;
  for (const auto& c : ExportedConstants(ControllerSpec{g}, &model, opt)) {
    EXPECT_TRUE(by.emplace(c.macro, c).second) << "duplicate " << c.macro;
  }
  for (const auto& f : kPpcSmcGainFields) {
    std::string m = "PNEUTUNE_";
    for (const char* p = f.key; *p != '\0'; ++p) m += static_cast<char>(std::toupper(*p));
    ASSERT_EQ(by.count(m), 1u) << m;
    EXPECT_FALSE(by.at(m).flag) << m;
    const double want = m == "PNEUTUNE_H_D"       ? g.HdRadPerS()
                        : m == "PNEUTUNE_RDD_MAX" ? g.RddMaxSi()
                                                  : g.*(f.member);
    EXPECT_EQ(by.at(m).value, want) << m;
  }
  EXPECT_EQ(by.at("PNEUTUNE_H_D").value, 2.0 * std::numbers::pi * 100.0);
  EXPECT_EQ(by.at("PNEUTUNE_RDD_MAX").value, 5.0 * 1e-3);
  EXPECT_EQ(by.at("PNEUTUNE_REACH").value, 1e-3);
  EXPECT_EQ(by.at("PNEUTUNE_DT").value, 2.5e-4);
  EXPECT_EQ(by.at("PNEUTUNE_H_CLAMP_FRACTION").value, kPpcClampFraction);
  EXPECT_EQ(by.at("PNEUTUNE_MODEL_ABS_EPS").value, LuGreFilmFriction<double>::kAbsEpsFraction * 3e-6);
  for (const char* f : {"PNEUTUNE_ANTI_WINDUP", "PNEUTUNE_FILTERED", "PNEUTUNE_HAS_MODEL",
                        "PNEUTUNE_MODEL_VALVE_IDEAL", "PNEUTUNE_SINGLE_PRECISION"}) {
    ASSERT_EQ(by.count(f), 1u) << f;
    EXPECT_TRUE(by.at(f).flag) << f;
  }
  EXPECT_EQ(by.at("PNEUTUNE_ANTI_WINDUP").value, 0.0);
  EXPECT_EQ(by.at("PNEUTUNE_FILTERED").value, 1.0);
  EXPECT_EQ(by.at("PNEUTUNE_HAS_MODEL").value, 1.0);
  EXPECT_EQ(by.at("PNEUTUNE_MODEL_VALVE_IDEAL").value, 1.0);
  EXPECT_EQ(by.at("PNEUTUNE_SINGLE_PRECISION").value, 0.0);
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    std::string m = "PNEUTUNE_MODEL_";
    for (char c : kPlantParamNames[i].key)
      m += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    ASSERT_EQ(by.count(m), 1u) << m;
    EXPECT_EQ(by.at(m).value, PlantParamRef(model, i)) << m;
  }
  EXPECT_EQ(by.at("PNEUTUNE_MODEL_T_AIR").value, 0.0);
  // The unfiltered PI-D of Aoki et al. says so with a switch.
  PiDGains pid;
  pid.T_LPF = 0.0;
  bool found = false;
  for (const auto& c : ExportedConstants(ControllerSpec{pid}, nullptr)) {
    if (c.macro == "PNEUTUNE_FILTERED") {
      found = true;
      EXPECT_EQ(c.value, 0.0);
    }
  }
  EXPECT_TRUE(found);
  opt.dt = 0.0;
  EXPECT_THROW(ExportedConstants(ControllerSpec{g}, nullptr, opt), InputError);
}

// Compiles `header` with a C program that prints every constant with %.17g and returns the
// printed values by macro name; empty when no C compiler is available.
std::map<std::string, double> CompileAndPrint(const std::string& header,
                                              const std::vector<ExportedConstant>& cs,
                                              const std::filesystem::path& dir, std::string& log) {
  std::ofstream(dir / "gains.h") << header;
  std::ostringstream c;
  c << "#include <stdio.h>\n#include \"gains.h\"\n#include \"gains.h\" /* the guard makes a second include a "
       "no-op */\n"
       "int main(void) {\n";
  for (const auto& k : cs) {
    if (k.flag) {  // an int usable in #if (-Wundef: an undefined name would be an error, not 0)
      c << "#if " << k.macro << "\n  printf(\"" << k.macro << " 1\\n\");\n#else\n  printf(\"" << k.macro
        << " 0\\n\");\n#endif\n";
    } else {
      c << "  printf(\"" << k.macro << " %.17g\\n\", (double)" << k.macro << ");\n";
    }
  }
  c << "  printf(\"kind %s\\n\", PNEUTUNE_CONTROLLER);\n  return 0;\n}\n";
  std::ofstream(dir / "main.c") << c.str();
  const std::string cmd = "cd '" + dir.string() +
                          "' && cc -std=c99 -Wall -Wextra -pedantic -Wundef -Werror main.c -o main > cc.log "
                          "2>&1 && ./main > out.txt";
  const int rc = std::system(cmd.c_str());
  std::ifstream l(dir / "cc.log");
  log.assign(std::istreambuf_iterator<char>(l), {});
  std::map<std::string, double> out;
  if (rc != 0) return out;
  std::ifstream in(dir / "out.txt");
  std::string name, value;
  while (in >> name >> value) {
    if (name != "kind") out[name] = std::strtod(value.c_str(), nullptr);
  }
  return out;
}

// The header is all the firmware needs: a controller rebuilt from the exported constants alone
// (gains, switches, DT, model copy), starting from library defaults for everything else, computes
// bit-identically the u of the original on a lab stage that differs from the copy's model —
// what `compare --plant lab --model fitted` shows. Every value is off its default, so a constant
// missing from the export would leave a default in the rebuild and change u.
TEST(ExportHeader, ConstantsAloneRebuildTheController) {
  const PlantParams<double> lab =
      ReadPlantFile(std::string(PNEUTUNE_SOURCE_DIR) + "/data/plants/lab-stage-true.json").params;
  PlantParams<double> model;  // a "fitted" copy: every parameter moved off the Table 2 default
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    PlantParamRef(model, i) *= 1.0 + 0.003 * static_cast<double>(i + 1);
  }
  model.valve.u_bias = 0.01;
  model.valve.u_min = -1.3;  // a tight DAC range, so the run clips u (limits and anti-windup matter)
  model.valve.u_max = 1.2;
  model.friction.T_inertia = 0.05;
  ValidatePlant(model, "perturbed model");
  PpcSmcGains g;
  g.K = 18.0;
  g.g_s = 95.0;
  g.g_d = 110.0;
  g.T_LPF = 0.012;
  g.p0 = 0.025;
  g.p_inf = 0.008;
  g.lambda = 1.5;
  g.sigma_L = 0.55;
  g.sigma_R = 0.65;
  g.rdd_max = 4.0;
  g.f_s = 200.0;
  g.b0 = 25.0;
  g.h_d = 120.0;
  g.anti_windup = false;
  ExportOptions opt;
  opt.dt = 2e-4;
  Experiment exp;
  exp.dt = opt.dt;
  exp.step = 2e-3;

  std::map<std::string, double> by;
  for (const auto& c : ExportedConstants(ControllerSpec{g}, &model, opt)) by[c.macro] = c.value;
  auto get = [&](std::string key) {
    std::string m = "PNEUTUNE_";
    for (char c : key) m += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    EXPECT_EQ(by.count(m), 1u) << m;
    return by[m];
  };
  PpcSmcGains g2;
  for (const auto& f : kPpcSmcGainFields) g2.*(f.member) = get(f.key);
  g2.anti_windup = get("anti_windup") != 0.0;
  PlantParams<double> model2;
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    PlantParamRef(model2, i) = get("MODEL_" + std::string(kPlantParamNames[i].key));
  }
  Experiment exp2 = exp;
  exp2.dt = get("dt");

  VectorTrace a, b;
  const ClosedLoopResult ra = RunClosedLoop(lab, model, ControllerSpec{g}, exp, &a);
  const ClosedLoopResult rb = RunClosedLoop(lab, model2, ControllerSpec{g2}, exp2, &b);
  ASSERT_FALSE(ra.diverged) << ra.message;
  ASSERT_EQ(a.rows.size(), b.rows.size());
  std::size_t saturated = 0;
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    ASSERT_EQ(a.rows[k].u, b.rows[k].u) << "sample " << k;  // bit-identical
    if (a.rows[k].u == model.valve.u_max || a.rows[k].u == model.valve.u_min) ++saturated;
  }
  EXPECT_GT(saturated, 0u) << "the run never clipped u: the DAC limits went untested";
  EXPECT_EQ(ra.metrics.itae_m_s2, rb.metrics.itae_m_s2);
  // And the rebuild is not trivially equal: the library defaults give another u.
  VectorTrace c;
  RunClosedLoop(lab, PlantParams<double>{}, ControllerSpec{g2}, exp2, &c);
  bool differs = false;
  for (std::size_t k = 0; k < std::min(a.rows.size(), c.rows.size()) && !differs; ++k)
    differs = a.rows[k].u != c.rows[k].u;
  EXPECT_TRUE(differs);
}

TEST(ExportHeader, CompilesAsC99AndValuesRoundTrip) {
  if (std::system("cc --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no C compiler (cc) on PATH";
  const auto dir =
      std::filesystem::temp_directory_path() / ("pneutune_export_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  PpcSmcGains g;
  g.K = 0.1 + 0.2;  // needs all 17 digits
  g.p_inf = 1.0 / 3.0 * 0.03;
  const PlantParams<double> model;
  for (const ControllerSpec& spec :
       {ControllerSpec{g}, ControllerSpec{PiDGains{}}, ControllerSpec{PdD2Gains{}}}) {
    for (const PlantParams<double>* m : {static_cast<const PlantParams<double>*>(nullptr), &model}) {
      for (const bool single : {false, true}) {
        ExportOptions opt;
        opt.float_literals = single;
        const std::vector<ExportedConstant> cs = ExportedConstants(spec, m, opt);
        std::string log;
        const auto printed = CompileAndPrint(MakeGainsHeader(spec, Prov(), opt, m), cs, dir, log);
        ASSERT_EQ(printed.size(), cs.size()) << spec.name() << ": the header did not compile or run:\n"
                                             << log;
        for (const auto& c : cs) EXPECT_EQ(printed.at(c.macro), c.value) << c.macro;  // bit-identical
      }
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(ExportHeader, ConstantsCoverEveryGain) {
  // One constant per numeric gain of the file (plus the derived ones), model constants on request.
  // Switches: SINGLE_PRECISION, HAS_MODEL (+ ANTI_WINDUP, FILTERED for the coprime controllers,
  // + MODEL_VALVE_IDEAL with a model); then DT; ppc-smc adds REACH and H_CLAMP_FRACTION.
  EXPECT_EQ(ExportedConstants(ControllerSpec{PpcSmcGains{}}, nullptr).size(), 4u + 1u + 13u + 2u);
  EXPECT_EQ(ExportedConstants(ControllerSpec{PiDGains{}}, nullptr).size(), 4u + 1u + 7u);
  EXPECT_EQ(ExportedConstants(ControllerSpec{PdD2Gains{}}, nullptr).size(), 2u + 1u + 4u);
  const PlantParams<double> m;
  // The model copy: the 21 plant values, the |v| smoothing eps and the ideal-valve switch.
  EXPECT_EQ(ExportedConstants(ControllerSpec{PdD2Gains{}}, &m).size(), 2u + 1u + 4u + kNumPlantParams + 2u);
}

TEST(ExportHeader, SourceDateEpochFixesTheDate) {
  ::setenv("SOURCE_DATE_EPOCH", "1752537600", 1);  // 2025-07-15T00:00:00Z
  EXPECT_EQ(UtcDateNow(), "2025-07-15T00:00:00Z");
  ::unsetenv("SOURCE_DATE_EPOCH");
  EXPECT_EQ(UtcDateNow().size(), 20u);
}

}  // namespace
}  // namespace pneutune
