// SPDX-License-Identifier: MIT
// The C controller files of io/export_c_source.h: the embedded sources of src/io/dsp/ with the
// controller's switches and constants in place of the markers, every constant a dual
// double/float literal whose double reads back to exactly the C++ object's value, and the bad
// inputs refused. (That the C computes the C++ controller's u bit for bit: tests/dsp.)

#include "pneutune/io/export_c_source.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "pneutune/control/ppc_smc.h"
#include "pneutune/io/error.h"

namespace pneutune {
namespace {

ExportProvenance Prov() {
  return {"gains.json",           std::string(64, 'a'),  "plant.json", std::string(64, 'b'),
          "2025-07-15T00:00:00Z", "pneutune-tune 0.1.0", "--dt"};
}

std::string ReadText(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The value of `static const real <name> = PNEUTUNE_LIT(<double>, <float>);`.
double Constant(const std::string& c, const std::string& name) {
  const std::string key = "static const real " + name + " = PNEUTUNE_LIT(";
  const std::size_t at = c.find(key);
  EXPECT_NE(at, std::string::npos) << name;
  if (at == std::string::npos) return 0.0;
  return std::strtod(c.c_str() + at + key.size(), nullptr);
}

TEST(ExportCSource, TemplatesWithMarkersReplaced) {
  const PlantParams<double> model;
  const CSource f = MakeControllerCSource({PpcSmcGains{}}, model, Prov(), {1e-4, 1.0});
  const std::string dir = std::string(PNEUTUNE_SOURCE_DIR) + "/src/io/dsp/";
  const std::string h = ReadText(dir + "pneutune_controller.h"), c = ReadText(dir + "pneutune_controller.c");
  const std::string hm = "/* @PNEUTUNE_CONFIG@ */", cm = "/* @PNEUTUNE_CONSTANTS@ */";
  ASSERT_NE(h.find(hm), std::string::npos);
  ASSERT_NE(c.find(cm), std::string::npos);
  EXPECT_EQ(f.header.substr(0, h.find(hm)), h.substr(0, h.find(hm)));
  EXPECT_TRUE(f.header.ends_with(h.substr(h.find(hm) + hm.size())));
  EXPECT_EQ(f.source.substr(0, c.find(cm)), c.substr(0, c.find(cm)));
  EXPECT_TRUE(f.source.ends_with(c.substr(c.find(cm) + cm.size())));
  EXPECT_NE(
      f.header.find(
          "#define PNEUTUNE_CTRL_PPC_SMC 1\n#define PNEUTUNE_CTRL_PI_D 0\n#define PNEUTUNE_CTRL_PDD2 0"),
      std::string::npos);
  EXPECT_NE(f.header.find("#define PNEUTUNE_CTRL_DT_S 1e-04"), std::string::npos);
  EXPECT_NE(f.source.find("SHA-256 " + std::string(64, 'a')), std::string::npos);
  EXPECT_EQ(f.header.find("#define PNEUTUNE_SINGLE_PRECISION 1"), std::string::npos);
  CSourceOptions single{1e-4, 1.0};
  single.single_precision = true;
  const CSource fs = MakeControllerCSource({PpcSmcGains{}}, model, Prov(), single);
  EXPECT_LT(fs.header.find("#define PNEUTUNE_SINGLE_PRECISION 1"),
            fs.header.find("typedef float pneutune_real"));
}

TEST(ExportCSource, ConstantsAreTheObjectsValues) {
  const PlantParams<double> model;
  const PpcSmcGains g;
  const PpcSmc<double> ctrl(g, model, 2e-4, 0.5);
  const CSource f = MakeControllerCSource({g}, model, Prov(), {2e-4, 0.5});
  const CoprimeInnerLoop<double>& in = ctrl.inner();
  EXPECT_EQ(Constant(f.source, "k_dt"), 2e-4);
  EXPECT_EQ(Constant(f.source, "k_t_envelope"), 0.5);
  EXPECT_EQ(Constant(f.source, "k_du_dw"), in.du_dw());
  EXPECT_EQ(Constant(f.source, "k_valve_decay"), in.valve_coefficients().decay);
  EXPECT_EQ(Constant(f.source, "k_input_gain"), in.InputGain());
  EXPECT_EQ(Constant(f.source, "k_film_half_p"), in.friction_coefficients().film_half_p);
  EXPECT_EQ(Constant(f.source, "k_blend_scale"), in.plant().friction().blend_scale());
  EXPECT_EQ(Constant(f.source, "k_c_keep"), ctrl.differentiator().c_keep());
  EXPECT_EQ(Constant(f.source, "k_half_gamma2"), in.half().gamma(2));
  // The ZOH matrix, row by row.
  const std::size_t at = f.source.find("static const real k_full_phi[3][3] = {");
  ASSERT_NE(at, std::string::npos);
  const char* p = f.source.c_str() + at;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      p = std::strstr(p, "PNEUTUNE_LIT(") + 13;
      EXPECT_EQ(std::strtod(p, nullptr), in.full().phi(i, j)) << i << "," << j;
    }
  }
  // Ideal valve: no valve decay; n = 1/2: no exponent constant.
  EXPECT_EQ(f.source.find("static const real k_n "), std::string::npos);
  PlantParams<double> ideal = model;
  ideal.valve.T_air = 0.0;
  ideal.friction.n = 0.6;
  const CSource fi = MakeControllerCSource({g}, ideal, Prov(), {2e-4, 0.5});
  EXPECT_NE(fi.source.find("#define PNEUTUNE_CTRL_VALVE_IDEAL 1"), std::string::npos);
  EXPECT_EQ(fi.source.find("static const real k_valve_decay"), std::string::npos);
  EXPECT_EQ(Constant(fi.source, "k_n"), 0.6);
}

TEST(ExportCSource, BadInputsAreRefused) {
  const PlantParams<double> model;
  EXPECT_THROW(MakeControllerCSource({PpcSmcGains{}}, model, Prov(), {0.0, 1.0}), InputError);
  EXPECT_THROW(MakeControllerCSource({PpcSmcGains{}}, model, Prov(), {1e-4, NAN}), InputError);
  PpcSmcGains bad;
  bad.g_s = 200.0;  // g_s >= g_d
  EXPECT_THROW(MakeControllerCSource({bad}, model, Prov(), {1e-4, 1.0}), InputError);
  PlantParams<double> no_mass = model;
  no_mass.stage.m = 0.0;
  EXPECT_THROW(MakeControllerCSource({PiDGains{}}, no_mass, Prov(), {1e-4, 1.0}), InputError);
  PlantParams<double> huge = model;
  huge.valve.K_air = 1e300;  // no float, and no valve: the plant's plausibility check refuses it first
  try {
    MakeControllerCSource({PdD2Gains{}}, model, Prov(), {1e-4, 1.0});
    MakeControllerCSource({PiDGains{}}, huge, Prov(), {1e-4, 1.0});
    ADD_FAILURE() << "K_air = 1e300 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("K_air"), std::string::npos) << e.what();
  }
}

TEST(ExportCSource, WritesIntoAFolderNotAFile) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "pneutune_export_c_source_test";
  std::filesystem::remove_all(dir);
  const CSource f = MakeControllerCSource({PdD2Gains{}}, PlantParams<double>{}, Prov(), {1e-4, 1.0});
  WriteControllerCSource((dir / "new").string(), f);  // created
  EXPECT_EQ(ReadText(dir / "new" / "pneutune_controller.c"), f.source);
  EXPECT_EQ(ReadText(dir / "new" / "pneutune_controller.h"), f.header);
  std::ofstream(dir / "file") << "x";
  try {
    WriteControllerCSource((dir / "file").string(), f, "--c-source");
    ADD_FAILURE() << "a file accepted as the folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--c-source"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace pneutune
