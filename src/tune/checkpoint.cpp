// SPDX-License-Identifier: MIT
#include "pneutune/tune/checkpoint.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune::tune {
namespace {
constexpr const char* kFormat = "pneutune-tune checkpoint";
constexpr int kFormatVersion = 2;  // 2: problem and journal (1 had neither and cannot be resumed)

std::string Cut(const nlohmann::json& v) {
  std::string s = v.dump();
  return s.size() <= 80 ? s : s.substr(0, 77) + "...";
}

std::string Join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string Diff(const nlohmann::json& a, const nlohmann::json& b, const std::string& path,
                 const std::string& an, const std::string& bn) {
  const std::string at = path.empty() ? "(top level)" : path;
  if (a.is_object() && b.is_object()) {
    // nlohmann's objects iterate their keys sorted, so "first" is alphabetical and stable.
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (!b.contains(it.key()))
        return Join(path, it.key()) + ": " + Cut(it.value()) + " in " + an + ", missing in " + bn;
      const std::string d = Diff(it.value(), b.at(it.key()), Join(path, it.key()), an, bn);
      if (!d.empty()) return d;
    }
    for (auto it = b.begin(); it != b.end(); ++it) {
      if (!a.contains(it.key()))
        return Join(path, it.key()) + ": missing in " + an + ", " + Cut(it.value()) + " in " + bn;
    }
    return "";
  }
  if (a.is_array() && b.is_array()) {
    for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
      const std::string d = Diff(a[i], b[i], path + "[" + std::to_string(i) + "]", an, bn);
      if (!d.empty()) return d;
    }
    if (a.size() != b.size()) {
      return at + ": " + std::to_string(a.size()) + " entries in " + an + ", " + std::to_string(b.size()) +
             " in " + bn;
    }
    return "";
  }
  if (a == b) return "";
  return at + ": " + Cut(a) + " in " + an + ", " + Cut(b) + " in " + bn;
}

nlohmann::json EvaluationJson(const JournalEntry& e) {
  nlohmann::json j = nlohmann::json::array({e.x, e.eval.cost, e.eval.constraints, e.eval.tie_keys});
  // An early-stopped evaluation carries its work fraction as a fifth element, so a resumed run
  // knows it was a bound (never the best) and counts it; a full one stays in the 4-element form.
  if (e.eval.stopped) j.push_back(e.eval.work);
  return j;
}

std::vector<double> Numbers(const nlohmann::json& v, const std::string& where, JsonObjectReader& r) {
  if (!v.is_array()) r.Fail(where, "an array of numbers", Cut(v));
  std::vector<double> out;
  for (const auto& x : v) {
    if (!x.is_number() || !std::isfinite(x.get<double>())) r.Fail(where, "finite numbers", Cut(x));
    out.push_back(x.get<double>());
  }
  return out;
}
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
  j["problem"] = c.problem;
  j["stage"] = c.state.stage;
  j["evaluations"] = c.state.evaluations;
  j["best_x"] = c.state.best_x;
  j["best_cost"] = c.state.best_cost;
  j["best_penalized"] = c.state.best_penalized;
  j["best_feasible"] = c.state.best_feasible;
  j["info"] = c.info;
  nlohmann::json journal = nlohmann::json::array();
  for (const JournalEntry& e : c.state.journal) journal.push_back(EvaluationJson(e));
  j["journal"] = std::move(journal);  // last: the file reads top-down as a summary, then the data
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
  r.Allow("problem");
  if (!r.Has("problem") || !j.at("problem").is_object()) {
    r.Fail("problem", "an object (the run the checkpoint belongs to)",
           r.Has("problem") ? Cut(j.at("problem")) : "nothing");
  }
  c.problem = j.at("problem");
  c.state.stage = r.String("stage");
  if (c.state.stage != "start" && c.state.stage != "global" && c.state.stage != "local" &&
      c.state.stage != "done") {
    r.Fail("stage", "start, global, local or done", "'" + c.state.stage + "'");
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
  r.Allow("journal");
  if (!r.Has("journal") || !j.at("journal").is_array())
    r.Fail("journal", "an array of evaluations", "nothing");
  const nlohmann::json& journal = j.at("journal");
  for (std::size_t i = 0; i < journal.size(); ++i) {
    const std::string where = "journal[" + std::to_string(i) + "]";
    const nlohmann::json& e = journal[i];
    if (!e.is_array() || (e.size() != 4 && e.size() != 5) || !e[1].is_number() ||
        (e.size() == 5 && !e[4].is_number())) {
      r.Fail(where, "[x, cost, constraints, tie keys] or, stopped early, [..., work fraction]", Cut(e));
    }
    JournalEntry entry;
    entry.x = Numbers(e[0], where + "[0]", r);
    if (entry.x.size() != c.state.best_x.size()) {
      r.Fail(where + "[0]", std::to_string(c.state.best_x.size()) + " values (as best_x)",
             std::to_string(entry.x.size()));
    }
    entry.eval.cost = e[1].get<double>();
    entry.eval.constraints = Numbers(e[2], where + "[2]", r);
    entry.eval.tie_keys = Numbers(e[3], where + "[3]", r);
    if (e.size() == 5) {
      entry.eval.stopped = true;
      entry.eval.work = e[4].get<double>();
    }
    c.state.journal.push_back(std::move(entry));
  }
  if (c.state.journal.size() != c.state.evaluations) {
    r.Fail("journal", std::to_string(c.state.evaluations) + " evaluations (as 'evaluations' says)",
           std::to_string(c.state.journal.size()));
  }
  r.Finish();
  return c;
}

std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b, const std::string& a_name,
                            const std::string& b_name) {
  return Diff(a, b, "", a_name, b_name);
}

}  // namespace pneutune::tune
