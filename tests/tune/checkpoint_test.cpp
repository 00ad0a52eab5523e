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
  const std::string good_tail =
      R"("fingerprint": "x", "stage": "local", "evaluations": 3, "best_x": [0.5], "best_cost": 1, "best_penalized": 1})";
  expect_error(R"({"format": "other", "format_version": 1, )" + good_tail, "format");
  expect_error(R"({"format": "pneutune-tune checkpoint", "format_version": 2, )" + good_tail,
               "format_version");
  expect_error(
      R"({"format": "pneutune-tune checkpoint", "format_version": 1, "fingerprint": "x", "stage": "middle",
                 "evaluations": 3, "best_x": [0.5], "best_cost": 1, "best_penalized": 1})",
      "stage");
  expect_error(
      R"({"format": "pneutune-tune checkpoint", "format_version": 1, "fingerprint": "x", "stage": "local",
                 "evaluations": 3, "best_x": [1.5], "best_cost": 1, "best_penalized": 1})",
      "best_x");
  expect_error(
      R"({"format": "pneutune-tune checkpoint", "format_version": 1, "fingerprint": "x", "stage": "local",
                 "evaluations": 3.5, "best_x": [0.5], "best_cost": 1, "best_penalized": 1})",
      "evaluations");
  expect_error(
      R"({"format": "pneutune-tune checkpoint", "format_version": 1, "fingerprint": "x", "stage": "local",
                 "evaluations": 3, "best_cost": 1, "best_penalized": 1})",
      "best_x");
  // Numbers this program never writes: a negative or huge cost, a count beyond any budget.
  const std::string head =
      R"({"format": "pneutune-tune checkpoint", "format_version": 1, "fingerprint": "x", "stage": "local", )";
  expect_error(head + R"("evaluations": 3, "best_x": [0.5], "best_cost": -1, "best_penalized": 1})",
               "bad.json: best_cost: expected a finite cost >= 0");
  expect_error(head + R"("evaluations": 3, "best_x": [0.5], "best_cost": 1, "best_penalized": 0.5})",
               "bad.json: best_penalized: expected a finite number >= best_cost (1");
  expect_error(head + R"("evaluations": 1e12, "best_x": [0.5], "best_cost": 1, "best_penalized": 1})",
               "bad.json: evaluations: expected a whole number from 0 to 2e+09, got 1e+12");
  expect_error(head + R"("evaluations": -1, "best_x": [0.5], "best_cost": 1, "best_penalized": 1})",
               "bad.json: evaluations: expected a whole number");
  expect_error("{not json", "bad.json");
}

}  // namespace
}  // namespace pneutune::tune
