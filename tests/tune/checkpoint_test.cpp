// SPDX-License-Identifier: MIT
#include "pneutune/tune/checkpoint.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "pneutune/io/error.h"

namespace pneutune::tune {
namespace {

std::string Scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "pneutune_checkpoint_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

TEST(CheckpointTest, RoundTripIsBitExact) {
  Checkpoint c;
  c.fingerprint = Fingerprint("problem");
  c.state.stage = "global";
  c.state.evaluations = 123;
  c.state.best_x = {0.1, 1.0 / 3.0, 0.0, 1.0, 0.123456789012345678};
  c.state.best_cost = 4.5527913e-06;
  c.state.best_penalized = 4.5527913e-06 + 1e-300;
  c.state.best_feasible = true;
  c.problem = {{"experiment", {{"reference", "step"}}}, {"plant", {{"m", 0.1}}}};
  for (std::size_t i = 0; i < 123; ++i) {
    JournalEntry e;
    e.x = {0.1 * static_cast<double>(i % 7), 1.0 / 3.0, 0.0, 1.0, 1e-17 * static_cast<double>(i)};
    e.eval.cost = 1.0 / (1.0 + static_cast<double>(i));
    e.eval.constraints = {-0.5, 1e30};
    e.eval.tie_keys = {static_cast<double>(i) / 3.0};
    c.state.journal.push_back(e);
  }
  c.info = {{"seed", 5}};
  const std::string path = Scratch("a.json");
  WriteCheckpoint(path, c);
  const Checkpoint r = ReadCheckpoint(path);
  EXPECT_EQ(r.fingerprint, c.fingerprint);
  EXPECT_EQ(r.state.stage, "global");
  EXPECT_EQ(r.state.evaluations, 123u);
  EXPECT_EQ(r.state.best_x, c.state.best_x);  // shortest round-trip digits: bit for bit
  EXPECT_EQ(r.state.best_cost, c.state.best_cost);
  EXPECT_EQ(r.state.best_penalized, c.state.best_penalized);
  EXPECT_TRUE(r.state.best_feasible);
  EXPECT_EQ(r.problem, c.problem);
  ASSERT_EQ(r.state.journal.size(), c.state.journal.size());
  for (std::size_t i = 0; i < c.state.journal.size(); ++i) {
    EXPECT_EQ(r.state.journal[i].x, c.state.journal[i].x) << i;
    EXPECT_EQ(r.state.journal[i].eval.cost, c.state.journal[i].eval.cost) << i;
    EXPECT_EQ(r.state.journal[i].eval.constraints, c.state.journal[i].eval.constraints) << i;
    EXPECT_EQ(r.state.journal[i].eval.tie_keys, c.state.journal[i].eval.tie_keys) << i;
  }
  EXPECT_EQ(r.info.at("seed"), 5);
  // Atomic write: no temporary left beside the file.
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path())) {
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
}

TEST(CheckpointTest, FingerprintIsStableAndSensitive) {
  EXPECT_EQ(Fingerprint(""), "cbf29ce484222325");   // FNV-1a 64 offset basis
  EXPECT_EQ(Fingerprint("a"), "af63dc4c8601ec8c");  // published FNV-1a test vector
  EXPECT_NE(Fingerprint("problem1"), Fingerprint("problem2"));
}

TEST(CheckpointTest, MalformedFilesAreInputErrorsNamingTheKey) {
  const std::string path = Scratch("bad.json");
  auto expect_error = [&](const std::string& text, const std::string& key) {
    std::ofstream(path) << text;
    try {
      ReadCheckpoint(path);
      FAIL() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  const std::string head =
      R"({"format": "pneutune-tune checkpoint", "format_version": 2, "fingerprint": "x", )";
  const std::string problem = R"("problem": {"controller": "pi-d"}, )";
  const std::string journal = R"("journal": [[[0.5], 1, [], []], [[0.25], 2, [], []]])";
  const std::string good_tail = problem +
                                R"("stage": "local", "evaluations": 2, "best_x": [0.5], "best_cost": 1, )"
                                R"("best_penalized": 1, )" +
                                journal + "}";
  // The good file itself reads: every case below breaks one thing.
  std::ofstream(path) << head + good_tail;
  EXPECT_EQ(ReadCheckpoint(path).state.journal.size(), 2u);
  expect_error(R"({"format": "other", "format_version": 2, "fingerprint": "x", )" + good_tail, "format");
  expect_error(
      R"({"format": "pneutune-tune checkpoint", "format_version": 1, "fingerprint": "x", )" + good_tail,
      "format_version");
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = head + good_tail;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  expect_error(with(R"("stage": "local")", R"("stage": "middle")"), "stage");
  expect_error(with(R"("best_x": [0.5])", R"("best_x": [1.5])"), "best_x");
  expect_error(with(R"("evaluations": 2)", R"("evaluations": 2.5)"), "evaluations");
  expect_error(with(R"("best_x": [0.5], )", ""), "best_x");
  expect_error(with(problem, ""), "problem");
  expect_error(with(R"("evaluations": 2)", R"("evaluations": 3)"), "journal");
  expect_error(with(R"([[0.25], 2, [], []])", R"([[0.25, 0.5], 2, [], []])"), "journal[1][0]");
  expect_error(with(R"([[0.25], 2, [], []])", R"([[0.25], "2", [], []])"), "journal[1]");
  // Numbers this program never writes: a negative or huge cost, a count beyond any budget.
  expect_error(with(R"("best_cost": 1)", R"("best_cost": -1)"),
               "bad.json: best_cost: expected a finite cost >= 0");
  expect_error(with(R"("best_penalized": 1)", R"("best_penalized": 0.5)"),
               "bad.json: best_penalized: expected a finite number >= best_cost (1");
  expect_error(with(R"("evaluations": 2)", R"("evaluations": 1e12)"),
               "bad.json: evaluations: expected a whole number from 0 to 2e+09, got 1e+12");
  expect_error(with(R"("evaluations": 2)", R"("evaluations": -1)"),
               "bad.json: evaluations: expected a whole number");
  expect_error("{not json", "bad.json");
}

TEST(CheckpointTest, FirstDifferenceNamesThePathAndBothValues) {
  const nlohmann::json a = {{"experiment", {{"dt_s", 1e-4}, {"reference", "step"}}}, {"plant", {1.0, 2.0}}};
  nlohmann::json b = a;
  EXPECT_EQ(FirstDifference(a, b, "the checkpoint", "this run"), "");
  b["experiment"]["reference"] = "smooth-step";
  EXPECT_EQ(FirstDifference(a, b, "the checkpoint", "this run"),
            R"(experiment.reference: "step" in the checkpoint, "smooth-step" in this run)");
  b = a;
  b["plant"][1] = 2.5;
  EXPECT_EQ(FirstDifference(a, b, "A", "B"), "plant[1]: 2.0 in A, 2.5 in B");
  b = a;
  b["experiment"].erase("dt_s");
  EXPECT_EQ(FirstDifference(a, b, "A", "B"), "experiment.dt_s: 0.0001 in A, missing in B");
  b = a;
  b["budget"] = 5;
  EXPECT_EQ(FirstDifference(a, b, "A", "B"), "budget: missing in A, 5 in B");
  b = a;
  b["plant"].push_back(3.0);
  EXPECT_EQ(FirstDifference(a, b, "A", "B"), "plant: 2 entries in A, 3 in B");
}

}  // namespace
}  // namespace pneutune::tune
