// SPDX-License-Identifier: MIT
// The comparison report: the same experiment for every row, the Table 3 columns in Markdown and
// CSV, robustness counts over sampled plants, and the gnuplot plot (or its note without gnuplot).

#include "pneutune/tune/compare_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "pneutune/io/atomic_file.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/scenarios.h"

namespace pneutune::tune {
namespace {

Experiment Short() {
  Experiment x;
  x.duration = 0.6;
  x.step_time = 0.2;
  x.metrics.steady_window = 0.1;
  return x;
}

std::vector<CompareEntry> Entries() {
  return {{"PPC-SMC", "", DefaultSpec("ppc-smc")},
          {"PI-D", "", DefaultSpec("pi-d")},
          {"PDD2", "", DefaultSpec("pdd2")}};
}

std::string Scratch() {
  const auto dir = std::filesystem::temp_directory_path() / "pneutune_compare_test";
  std::filesystem::create_directories(dir);
  return dir.string();
}

TEST(CompareReportTest, RowsMatchIndividualRunsAndTablesCarryTheColumns) {
  const PlantParams<double> plant;
  const Experiment x = Short();
  const auto runs = RunComparison(plant, plant, Entries(), x, true, 2);
  ASSERT_EQ(runs.size(), 3u);
  for (const auto& r : runs) {
    // Parallel or not, a row is exactly the single run of that controller (same seed).
    const ClosedLoopResult alone = RunClosedLoop(plant, plant, r.spec, x);
    EXPECT_EQ(r.result.metrics.itae_m_s2, alone.metrics.itae_m_s2) << r.label;
    EXPECT_EQ(r.trace.size(), x.Samples());
  }
  const std::string md = ComparisonMarkdown(runs, x, "t");
  for (const char* s : {"| PPC-SMC |", "| PI-D |", "| PDD2 |", "settling time", "steady-state error", "MAE",
                        "ITAE", "max abs u", "held"}) {
    EXPECT_NE(md.find(s), std::string::npos) << s;
  }
  const std::string csv = Scratch() + "/t.csv";
  WriteComparisonCsv(csv, runs);
  const std::string text = ReadFile(csv);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 4);  // header + 3 rows
  EXPECT_NE(text.find("itae_m_s2"), std::string::npos);
}

// A label is the user's text: a '|' must not split the Markdown row, a '"' not the CSV field.
TEST(CompareReportTest, LabelsWithTableAndQuoteCharactersStayInTheirCell) {
  const PlantParams<double> plant;
  const Experiment x = Short();
  std::vector<CompareEntry> entries = Entries();
  entries.resize(1);
  entries[0].label = "fast | \"tuned\"";
  const auto runs = RunComparison(plant, plant, entries, x, false, 1);
  const std::string md = ComparisonMarkdown(runs, x, "t");
  EXPECT_NE(md.find("| fast \\| \"tuned\" | "), std::string::npos) << md;
  const std::string csv = Scratch() + "/labels.csv";
  WriteComparisonCsv(csv, runs);
  EXPECT_NE(ReadFile(csv).find("\n\"fast | \"\"tuned\"\"\","), std::string::npos) << ReadFile(csv);
}

TEST(CompareReportTest, RobustnessCountsEnvelopeAndSpread) {
  const PlantParams<double> plant;
  VariationOptions v = ParseVariation("box:20x6");
  const auto plants = SamplePlants(plant, v, 6);
  const std::vector<CompareEntry> entries = Entries();
  const auto rows = RunRobustness(plants, plant, entries, Short(), 2);
  ASSERT_EQ(rows.size(), 3u);
  for (std::size_t e = 0; e < rows.size(); ++e) {
    EXPECT_EQ(rows[e].plants, 6u);
    // The same runs one by one (a run is deterministic for its seed, whatever the thread): the
    // median of six is the mean of the 3rd and 4th, bit for bit, and the max the 6th.
    std::vector<double> itae, sse;
    for (const PlantParams<double>& p : plants) {
      const Metrics m = RunClosedLoop(p, plant, entries[e].spec, Short()).metrics;
      itae.push_back(m.itae_m_s2);
      sse.push_back(m.steady_state_error_m);
    }
    std::sort(itae.begin(), itae.end());
    std::sort(sse.begin(), sse.end());
    EXPECT_EQ(rows[e].itae_median, 0.5 * (itae[2] + itae[3])) << rows[e].label;
    EXPECT_EQ(rows[e].itae_max, itae[5]) << rows[e].label;
    EXPECT_EQ(rows[e].sse_median, 0.5 * (sse[2] + sse[3])) << rows[e].label;
    EXPECT_EQ(rows[e].sse_max, sse[5]) << rows[e].label;
  }
  EXPECT_EQ(rows[0].envelope_held, 6u);  // Table 2 (b0 = 20) holds its wide envelope on ±20 % plants
  EXPECT_NE(RobustnessMarkdown(rows, "r", "n").find("6/6"), std::string::npos);
}

TEST(CompareReportTest, PlotWithGnuplotOrANoteWithout) {
  const PlantParams<double> plant;
  const auto runs = RunComparison(plant, plant, Entries(), Short(), true, 2);
  const std::string dir = Scratch();
  const PlotResult with = PlotComparison(runs, Short(), dir, "plot");
  EXPECT_TRUE(std::filesystem::exists(with.script));
  EXPECT_TRUE(std::filesystem::exists(dir + "/plot_1.csv"));
  if (with.made) {
    EXPECT_GT(std::filesystem::file_size(with.image), 5000u) << with.note;
  } else {
    EXPECT_NE(with.note.find("gnuplot"), std::string::npos);
  }
  const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", "/nonexistent", 1);
  const PlotResult without = PlotComparison(runs, Short(), dir, "noplot");
  setenv("PATH", path.c_str(), 1);
  EXPECT_FALSE(without.made);
  EXPECT_NE(without.note.find("gnuplot not found"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(without.image));
}

TEST(CompareReportTest, PlotTitleDoesNotRepeatWhatTheTitleSays) {
  EXPECT_EQ(ComparisonPlotTitle("", 1e-3), "Step response comparison (1 mm step, same plant and noise seed)");
  EXPECT_EQ(ComparisonPlotTitle("Lab stage, run 7", 1e-3),
            "Lab stage, run 7 (1 mm step, same plant and noise seed)");
  EXPECT_EQ(ComparisonPlotTitle("Lab stage (+1 mm step)", 1e-3),
            "Lab stage (+1 mm step) (same plant and noise seed)");
  EXPECT_EQ(ComparisonPlotTitle("Lab, -3 mm step", -3e-3), "Lab, -3 mm step (same plant and noise seed)");
  // "11 mm step" does not say "1 mm step".
  EXPECT_EQ(ComparisonPlotTitle("Lab (11 mm step)", 1e-3),
            "Lab (11 mm step) (1 mm step, same plant and noise seed)");
  EXPECT_EQ(ComparisonPlotTitle("1 mm step, same plant and noise seed", 1e-3),
            "1 mm step, same plant and noise seed");
}

}  // namespace
}  // namespace pneutune::tune
