// SPDX-License-Identifier: MIT
#include "pneutune/io/experiment_json.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {

std::string ReferenceShapeName(ReferenceShape s) {
  switch (s) {
    case ReferenceShape::kStep:
      return "step";
    case ReferenceShape::kSmoothStep:
      return "smooth-step";
    case ReferenceShape::kTrajectory:
      return "trajectory";
  }
  return "?";
}

void ValidateExperiment(const Experiment& exp, const std::string& source) {
  const ExperimentProblem p = CheckExperiment(exp);
  if (p.ok()) return;
  throw InputError(source + ": " + p.key + ": expected " + p.expected + ", got " + FormatDouble(p.got));
}

namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  for (auto& s : out) {
    const auto b = s.find_first_not_of(" \t\"");
    const auto e = s.find_last_not_of(" \t\"");
    s = b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
  }
  return out;
}

}  // namespace

void LoadTrajectoryCsv(const std::string& path, Experiment& exp) {
  const std::string text = ReadFile(path);
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0, col_t = 0, col_r = 0;
  bool header = false;
  std::vector<double> ts, rs;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = SplitCsv(line);
    if (!header) {
      bool has_t = false, has_r = false;
      for (std::size_t i = 0; i < cells.size(); ++i) {
        if (cells[i] == "t") col_t = i, has_t = true;
        if (cells[i] == "r") col_r = i, has_r = true;
      }
      if (!has_t || !has_r) {
        throw InputError(path + ":" + std::to_string(line_no) +
                         ": trajectory header: expected columns t and r, got \"" + line + "\"");
      }
      header = true;
      continue;
    }
    double v[2];
    const std::size_t cols[2] = {col_t, col_r};
    for (int k = 0; k < 2; ++k) {
      if (cols[k] >= cells.size()) {
        throw InputError(path + ":" + std::to_string(line_no) + ": expected " + std::to_string(cols[k] + 1) +
                         " columns, got " + std::to_string(cells.size()));
      }
      const std::string& c = cells[cols[k]];
      const auto r = std::from_chars(c.data(), c.data() + c.size(), v[k]);
      if (r.ec != std::errc() || r.ptr != c.data() + c.size() || !std::isfinite(v[k])) {
        throw InputError(path + ":" + std::to_string(line_no) + ": column " + (k == 0 ? "t" : "r") +
                         ": expected a finite number, got \"" + c + "\"");
      }
    }
    if (!ts.empty() && !(v[0] > ts.back())) {
      throw InputError(path + ":" + std::to_string(line_no) + ": column t: expected a time > " +
                       FormatDouble(ts.back()) + " (strictly increasing), got " + FormatDouble(v[0]));
    }
    ts.push_back(v[0]);
    rs.push_back(v[1]);
  }
  if (!header) throw InputError(path + ": empty trajectory file (expected a header row with t and r)");
  if (ts.size() < 2) {
    throw InputError(path + ": expected at least 2 trajectory samples, got " + std::to_string(ts.size()));
  }
  exp.trajectory_file = path;
  exp.trajectory_t = std::move(ts);
  exp.trajectory_r = std::move(rs);
  exp.shape = ReferenceShape::kTrajectory;
}

Experiment ExperimentFromJson(const nlohmann::json& j, const std::string& source, const std::string& base_dir,
                              const Experiment& base) {
  JsonObjectReader r(j, source, "");
  Experiment x = base;
  x.dt = r.Number("dt_s", x.dt);
  x.duration = r.Number("duration_s", x.duration);
  const std::string shape = r.String("reference", ReferenceShapeName(x.shape));
  x.step_time = r.Number("step_time_s", x.step_time);
  x.step = r.Number("step_m", x.step);
  x.rise_time = r.Number("rise_time_s", x.rise_time);
  const std::string traj = r.String("trajectory_csv", "");
  x.lvdt_noise_rms = r.Number("lvdt_noise_rms_m", x.lvdt_noise_rms);
  x.lvdt_quantization = r.Number("lvdt_quantization_m", x.lvdt_quantization);
  x.valve_noise_rms = r.Number("valve_noise_rms_V", x.valve_noise_rms);
  const double seed = r.Number("seed", static_cast<double>(x.seed));
  if (!(seed >= 0.0 && seed <= 9007199254740992.0 && std::floor(seed) == seed)) {
    r.Fail("seed", "an integer in [0, 2^53]", FormatDouble(seed));
  }
  x.seed = static_cast<std::uint64_t>(seed);
  x.metrics.settling_band = r.Number("settling_band", x.metrics.settling_band);
  x.metrics.settling_band_m = r.Number("settling_band_m", x.metrics.settling_band_m);
  x.metrics.steady_window = r.Number("steady_window_s", x.metrics.steady_window);
  const std::string signal =
      r.String("metrics_signal", x.metrics.signal == MetricsSignal::kTrue ? "true" : "measured");
  for (const char* doc : {"name", "description", "notes"}) {
    if (r.Has(doc)) r.String(doc);  // free text, but text: "name": 5 is a mistake worth naming
  }
  r.Finish();

  if (shape == "step") {
    x.shape = ReferenceShape::kStep;
  } else if (shape == "smooth-step") {
    x.shape = ReferenceShape::kSmoothStep;
  } else if (shape == "trajectory") {
    x.shape = ReferenceShape::kTrajectory;
  } else {
    r.Fail("reference", "\"step\", \"smooth-step\" or \"trajectory\"", "\"" + shape + "\"");
  }
  if (signal == "true") {
    x.metrics.signal = MetricsSignal::kTrue;
  } else if (signal == "measured") {
    x.metrics.signal = MetricsSignal::kMeasured;
  } else {
    r.Fail("metrics_signal", "\"true\" or \"measured\"", "\"" + signal + "\"");
  }
  if (!traj.empty()) {
    std::filesystem::path p(traj);
    if (p.is_relative() && !base_dir.empty()) p = std::filesystem::path(base_dir) / p;
    LoadTrajectoryCsv(p.string(), x);
    if (shape != "trajectory" && j.contains("reference")) {
      r.Fail("reference", "\"trajectory\" when trajectory_csv is given", "\"" + shape + "\"");
    }
  } else if (x.shape == ReferenceShape::kTrajectory && x.trajectory_t.empty()) {
    r.Fail("trajectory_csv", "a CSV file (reference is \"trajectory\")", "nothing");
  }
  ValidateExperiment(x, source);
  // The metrics take the steady-state window from the end of the run, never before the step
  // (MetricsAccumulator): a window asked for here that is longer is refused, not shortened unsaid.
  const double after_step = x.duration - x.step_time;
  if (j.contains("steady_window_s") && x.metrics.steady_window > after_step) {
    r.Fail("steady_window_s",
           "a number <= duration_s - step_time_s = " + FormatDouble(after_step) +
               " s (the window ends the run and must start after the step)",
           FormatDouble(x.metrics.steady_window));
  }
  return x;
}

Experiment ReadExperimentFile(const std::string& path) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  return ExperimentFromJson(ReadJsonFile(path), path, dir.string());
}

nlohmann::json ExperimentToJson(const Experiment& x) {
  nlohmann::json j = nlohmann::json::object();
  j["dt_s"] = x.dt;
  j["duration_s"] = x.duration;
  j["reference"] = ReferenceShapeName(x.shape);
  j["step_time_s"] = x.step_time;
  j["step_m"] = x.step;
  if (x.shape == ReferenceShape::kSmoothStep) j["rise_time_s"] = x.rise_time;
  if (x.shape == ReferenceShape::kTrajectory) j["trajectory_csv"] = x.trajectory_file;
  j["lvdt_noise_rms_m"] = x.lvdt_noise_rms;
  j["lvdt_quantization_m"] = x.lvdt_quantization;
  j["valve_noise_rms_V"] = x.valve_noise_rms;
  j["seed"] = x.seed;
  j["settling_band"] = x.metrics.settling_band;
  j["settling_band_m"] = x.metrics.settling_band_m;
  j["steady_window_s"] = x.metrics.steady_window;
  j["metrics_signal"] = x.metrics.signal == MetricsSignal::kTrue ? "true" : "measured";
  return j;
}

}  // namespace pneutune
