// SPDX-License-Identifier: MIT
// Experiment files and flags: defaults (paper §5), every key, validation messages, trajectory CSVs.

#include "pneutune/io/experiment_json.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "pneutune/io/error.h"

namespace pneutune {
namespace {

std::string ErrorOf(const nlohmann::json& j) {
  try {
    ExperimentFromJson(j, "e.json", "");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

class TempDir {
 public:
  TempDir()
      : path_(std::filesystem::temp_directory_path() / ("pneutune_exp_test_" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string File(const std::string& name, const std::string& content) const {
    const auto p = path_ / name;
    std::ofstream(p) << content;
    return p.string();
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

TEST(ExperimentJson, DefaultsAreSpecSection4) {
  const Experiment x = ExperimentFromJson(nlohmann::json::object(), "e.json", "");
  EXPECT_EQ(x.dt, 1e-4);
  EXPECT_EQ(x.duration, 3.0);
  EXPECT_EQ(x.step_time, 1.0);
  EXPECT_EQ(x.step, 1e-3);
  EXPECT_EQ(x.shape, ReferenceShape::kStep);
  EXPECT_EQ(x.lvdt_noise_rms, 1e-6);
  EXPECT_EQ(x.seed, 1u);
  EXPECT_EQ(x.Samples(), 30001u);
}

TEST(ExperimentJson, EveryKeyAndRoundTrip) {
  const nlohmann::json j = {{"dt_s", 2e-4},
                            {"duration_s", 2.0},
                            {"reference", "smooth-step"},
                            {"step_time_s", 0.5},
                            {"step_m", -3e-3},
                            {"rise_time_s", 0.08},
                            {"lvdt_noise_rms_m", 0},
                            {"lvdt_quantization_m", 1e-7},
                            {"valve_noise_rms_V", 1e-3},
                            {"seed", 42},
                            {"settling_band", 0.05},
                            {"settling_band_m", 0},
                            {"steady_window_s", 0.3},
                            {"metrics_signal", "measured"},
                            {"name", "x"}};
  const Experiment x = ExperimentFromJson(j, "e.json", "");
  EXPECT_EQ(x.dt, 2e-4);
  EXPECT_EQ(x.shape, ReferenceShape::kSmoothStep);
  EXPECT_EQ(x.step, -3e-3);
  EXPECT_EQ(x.seed, 42u);
  EXPECT_EQ(x.metrics.signal, MetricsSignal::kMeasured);
  const Experiment y = ExperimentFromJson(ExperimentToJson(x), "again", "");
  EXPECT_EQ(ExperimentToJson(y), ExperimentToJson(x));
}

TEST(ExperimentJson, BadValuesNameTheKey) {
  EXPECT_NE(ErrorOf({{"dt_s", 0}}).find("e.json: dt_s: expected a number > 0, got 0"), std::string::npos);
  EXPECT_NE(ErrorOf({{"duration_s", 1e-5}}).find("e.json: duration_s: expected a number >= dt_s"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"step_time_s", 3.0}}).find("step_time_s: expected a number in [0, duration_s)"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"lvdt_noise_rms_m", -1e-6}}).find("lvdt_noise_rms_m: expected a number >= 0"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"seed", 1.5}}).find("e.json: seed: expected an integer"), std::string::npos);
  EXPECT_NE(ErrorOf({{"seed", -1}}).find("e.json: seed: expected an integer"), std::string::npos);
  EXPECT_NE(ErrorOf({{"settling_band", 1.0}}).find("settling_band: expected a fraction in (0, 1)"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"reference", "ramp"}})
                .find("reference: expected \"step\", \"smooth-step\" or \"trajectory\""),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"reference", "trajectory"}}).find("trajectory_csv: expected a CSV file"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"dt", 1e-4}}).find("e.json: dt: unknown key"), std::string::npos);
  // A steady-state window longer than the run after the step was shortened to it without a word.
  EXPECT_NE(ErrorOf({{"steady_window_s", 10.0}})
                .find("e.json: steady_window_s: expected a number <= duration_s - step_time_s = 2 s"),
            std::string::npos)
      << ErrorOf({{"steady_window_s", 10.0}});
  EXPECT_NO_THROW(ExperimentFromJson({{"steady_window_s", 2.0}}, "e.json", ""));
  EXPECT_NE(ErrorOf({{"metrics_signal", "noisy"}}).find("metrics_signal: expected \"true\" or \"measured\""),
            std::string::npos);
}

TEST(ExperimentJson, TrajectoryCsvRelativeToTheExperimentFile) {
  TempDir dir;
  dir.File("traj.csv", "t,r,comment\n0,0,a\n1.0,0,b\n1.2,0.002,c\n");
  const std::string e = dir.File("e.json", R"({"reference": "trajectory", "trajectory_csv": "traj.csv"})");
  const Experiment x = ReadExperimentFile(e);
  EXPECT_EQ(x.shape, ReferenceShape::kTrajectory);
  ASSERT_EQ(x.trajectory_t.size(), 3u);
  EXPECT_EQ(x.trajectory_r[2], 0.002);
  const Reference ref(x);
  EXPECT_NEAR(ref.At(1.1).r, 1e-3, 1e-15);
  EXPECT_NEAR(ref.At(1.1).rd, 1e-2, 1e-12);
  EXPECT_EQ(ref.At(2.5).r, 0.002);  // held after the last sample
  EXPECT_EQ(ref.Final(), 0.002);
}

TEST(ExperimentJson, BadTrajectoryCsv) {
  TempDir dir;
  auto err = [&](const std::string& content) {
    Experiment x;
    try {
      LoadTrajectoryCsv(dir.File("t.csv", content), x);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(err("time,r\n0,0\n1,1\n").find("t.csv:1: trajectory header: expected columns t and r"),
            std::string::npos);
  EXPECT_NE(err("t,r\n0,0\n1,x\n").find("t.csv:3: column r: expected a finite number, got \"x\""),
            std::string::npos);
  EXPECT_NE(err("t,r\n0,0\n0,1\n").find("t.csv:3: column t: expected a time > 0"), std::string::npos);
  EXPECT_NE(err("t,r\n0,0\n").find("expected at least 2 trajectory samples"), std::string::npos);
  EXPECT_NE(err("t,r\n0,nan\n1,0\n").find("t.csv:2: column r: expected a finite number"), std::string::npos);
}

TEST(Reference, SmoothStepIsMinimumJerk) {
  Experiment x;
  x.shape = ReferenceShape::kSmoothStep;
  x.rise_time = 0.1;
  const Reference ref(x);
  EXPECT_EQ(ref.At(0.99).r, 0.0);
  EXPECT_NEAR(ref.At(1.05).r, 0.5e-3, 1e-15);           // symmetric about the midpoint
  EXPECT_NEAR(ref.At(1.05).rd, 1.875e-3 / 0.1, 1e-12);  // peak rate 15/8·A/T
  EXPECT_EQ(ref.At(1.2).r, 1e-3);
  // ṙ and r̈ are the derivatives of r: central differences with δ = 1e-6 (error δ²·r'''/6 ~ 1e-10).
  for (double t : {1.01, 1.03, 1.07}) {
    EXPECT_NEAR((ref.At(t + 1e-6).r - ref.At(t - 1e-6).r) / 2e-6, ref.At(t).rd, 1e-8);
    EXPECT_NEAR((ref.At(t + 1e-6).rd - ref.At(t - 1e-6).rd) / 2e-6, ref.At(t).rdd, 1e-6);
  }
}

}  // namespace
}  // namespace pneutune
