// The exported C99 header: include guard, one constant per gain with unit and paper symbol,
// provenance block; it compiles with cc -std=c99 -Wall -Wextra -pedantic -Werror, and the values
// a C program reads from it are bit-identical to the gains (round trip through the C compiler).

#include "pneutune/io/export_header.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "pneutune/io/error.h"

namespace pneutune {
namespace {

ExportProvenance Prov() {
  return {"data/gains/x.json", std::string(64, 'a'), "", "", "2025-07-15T00:00:00Z", "pneutune-tune 0.1.0"};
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

TEST(ExportHeader, CDoubleLiterals) {
  EXPECT_EQ(CDoubleLiteral(20.0), "20.0");
  EXPECT_EQ(CDoubleLiteral(-5.0), "-5.0");
  EXPECT_EQ(CDoubleLiteral(0.1), "0.1");
  EXPECT_EQ(CDoubleLiteral(1.5e-5), "1.5e-05");
  EXPECT_EQ(std::strtod(CDoubleLiteral(0.1 + 0.2).c_str(), nullptr), 0.1 + 0.2);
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
  for (const auto& k : cs) c << "  printf(\"" << k.macro << " %.17g\\n\", (double)" << k.macro << ");\n";
  c << "  printf(\"kind %s\\n\", PNEUTUNE_CONTROLLER);\n  return 0;\n}\n";
  std::ofstream(dir / "main.c") << c.str();
  const std::string cmd =
      "cd '" + dir.string() +
      "' && cc -std=c99 -Wall -Wextra -pedantic -Werror main.c -o main > cc.log 2>&1 && ./main > out.txt";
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
      const std::vector<ExportedConstant> cs = ExportedConstants(spec, m);
      std::string log;
      const auto printed = CompileAndPrint(MakeGainsHeader(spec, Prov(), {}, m), cs, dir, log);
      ASSERT_EQ(printed.size(), cs.size()) << spec.name() << ": the header did not compile or run:\n" << log;
      for (const auto& c : cs) EXPECT_EQ(printed.at(c.macro), c.value) << c.macro;  // bit-identical
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(ExportHeader, ConstantsCoverEveryGain) {
  // One constant per numeric gain of the file (plus the derived ones), model constants on request.
  EXPECT_EQ(ExportedConstants(ControllerSpec{PpcSmcGains{}}, nullptr).size(), 13u + 2u);
  EXPECT_EQ(ExportedConstants(ControllerSpec{PiDGains{}}, nullptr).size(), 7u + 1u);
  EXPECT_EQ(ExportedConstants(ControllerSpec{PdD2Gains{}}, nullptr).size(), 4u);
  const PlantParams<double> m;
  EXPECT_EQ(ExportedConstants(ControllerSpec{PdD2Gains{}}, &m).size(), 4u + kNumPlantParams);
}

TEST(ExportHeader, SourceDateEpochFixesTheDate) {
  ::setenv("SOURCE_DATE_EPOCH", "1752537600", 1);  // 2025-07-15T00:00:00Z
  EXPECT_EQ(UtcDateNow(), "2025-07-15T00:00:00Z");
  ::unsetenv("SOURCE_DATE_EPOCH");
  EXPECT_EQ(UtcDateNow().size(), 20u);
}

}  // namespace
}  // namespace pneutune
