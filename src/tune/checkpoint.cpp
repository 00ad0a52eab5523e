// SPDX-License-Identifier: MIT
#include "pneutune/tune/checkpoint.h"

#include <cmath>
#include <cstdint>
#include <cstdio>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune::tune {
namespace {
constexpr const char* kFormat = "pneutune-tune checkpoint";
constexpr int kFormatVersion = 1;
}  // namespace

std::string Fingerprint(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a 64 offset basis
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;  // FNV prime
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void WriteCheckpoint(const std::string& path, const Checkpoint& c) {
  nlohmann::json j;
  j["format"] = kFormat;
  j["format_version"] = kFormatVersion;
  j["fingerprint"] = c.fingerprint;
  j["stage"] = c.state.stage;
  j["evaluations"] = c.state.evaluations;
  j["best_x"] = c.state.best_x;
  j["best_cost"] = c.state.best_cost;
  j["best_penalized"] = c.state.best_penalized;
  j["best_feasible"] = c.state.best_feasible;
  j["info"] = c.info;
  WriteFileAtomic(path, DumpJson(j));
}

Checkpoint ReadCheckpoint(const std::string& path) {
  const nlohmann::json j = ReadJsonFile(path);
  JsonObjectReader r(j, path, "");
  Checkpoint c;
  const std::string format = r.String("format");
  if (format != kFormat) r.Fail("format", std::string("'") + kFormat + "'", "'" + format + "'");
  const double version = r.Number("format_version");
  if (version != kFormatVersion)
    r.Fail("format_version", std::to_string(kFormatVersion), FormatDouble(version));
  c.fingerprint = r.String("fingerprint");
  c.state.stage = r.String("stage");
  if (c.state.stage != "global" && c.state.stage != "local" && c.state.stage != "done") {
    r.Fail("stage", "global, local or done", "'" + c.state.stage + "'");
  }
  // A run counts at most its two stages' budgets, each at most 1e9 (OptimizeOptions::Validate):
  // a larger count is no count this program wrote, and 1e12 would be resumed as it stands.
  constexpr double kMaxEvaluations = 2e9;
  const double evals = r.Number("evaluations");
  if (!(evals >= 0 && evals <= kMaxEvaluations) || evals != std::floor(evals)) {
    r.Fail("evaluations", "a whole number from 0 to " + FormatDouble(kMaxEvaluations), FormatDouble(evals));
  }
  c.state.evaluations = static_cast<std::size_t>(evals);
  r.Allow("best_x");
  if (!r.Has("best_x")) r.Fail("best_x", "an array of numbers (required key missing)", "nothing");
  const auto& bx = j.at("best_x");
  if (!bx.is_array() || bx.empty()) r.Fail("best_x", "a non-empty array of numbers", bx.dump());
  for (const auto& v : bx) {
    if (!v.is_number() || !(v.get<double>() >= 0.0 && v.get<double>() <= 1.0)) {
      r.Fail("best_x", "numbers in the unit box [0, 1]", v.dump());
    }
    c.state.best_x.push_back(v.get<double>());
  }
  // The cost is a sum of ITAE values (∫ t·|e| dt >= 0) and the penalized cost adds penalties >= 0
  // to it: a negative or non-finite one would win every comparison of the resumed run.
  c.state.best_cost = r.Number("best_cost");
  if (!(std::isfinite(c.state.best_cost) && c.state.best_cost >= 0.0)) {
    r.Fail("best_cost", "a finite cost >= 0 (a sum of ITAE values)", FormatDouble(c.state.best_cost));
  }
  c.state.best_penalized = r.Number("best_penalized");
  if (!(std::isfinite(c.state.best_penalized) && c.state.best_penalized >= c.state.best_cost)) {
    r.Fail("best_penalized",
           "a finite number >= best_cost (" + FormatDouble(c.state.best_cost) +
               "; the cost plus penalties >= 0)",
           FormatDouble(c.state.best_penalized));
  }
  c.state.best_feasible = r.Bool("best_feasible", false);
  if (r.Has("info")) c.info = j.at("info");
  r.Allow("info");
  r.Finish();
  return c;
}

}  // namespace pneutune::tune
