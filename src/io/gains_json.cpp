// SPDX-License-Identifier: MIT
#include "pneutune/io/gains_json.h"

#include <array>
#include <stdexcept>
#include <string_view>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {

namespace {

constexpr std::array<std::string_view, 7> kExtraSections = {"reading",     "notes",      "tuning", "name",
                                                            "description", "provenance", "export"};

bool IsExtraSection(std::string_view key) { return IsOneOf(key, kExtraSections); }

std::string Quote(const std::string& s) { return "\"" + s + "\""; }

// The options that are not numbers, per controller.
void ReadOptions(JsonObjectReader& r, PpcSmcGains& g) {
  g.accel_unit = r.String("accel_unit", g.accel_unit);
  g.h_d_unit = r.String("h_d_unit", g.h_d_unit);
  g.anti_windup = r.Bool("anti_windup", g.anti_windup);
}
void ReadOptions(JsonObjectReader& r, PiDGains& g) { g.anti_windup = r.Bool("anti_windup", g.anti_windup); }
void ReadOptions(JsonObjectReader&, PdD2Gains&) {}

void WriteOptions(nlohmann::json& j, const PpcSmcGains& g) {
  j["accel_unit"] = g.accel_unit;
  j["h_d_unit"] = g.h_d_unit;
  j["anti_windup"] = g.anti_windup;
}
void WriteOptions(nlohmann::json& j, const PiDGains& g) { j["anti_windup"] = g.anti_windup; }
void WriteOptions(nlohmann::json&, const PdD2Gains&) {}

}  // namespace

std::vector<std::pair<std::string, double>> NumericGainList(const ControllerSpec& spec) {
  std::vector<std::pair<std::string, double>> out;
  std::visit(
      [&](const auto& g) {
        for (const auto& f : GainFields(g)) out.emplace_back(f.key, g.*(f.member));
      },
      spec.gains);
  return out;
}

void ValidateGains(const ControllerSpec& spec, const std::string& source) {
  const GainsProblem p = CheckGains(spec);
  if (p.ok()) return;
  const std::string got = p.got_text.empty() ? FormatDouble(p.got) : p.got_text;
  throw InputError(source + ": gains." + p.key + ": expected " + p.expected + ", got " + got +
                   " (controller " + std::string(spec.name()) + ")");
}

ControllerSpec GainsFromJson(const nlohmann::json& j, const std::string& source) {
  // A plant file given for a gains file would be refused as "controller: expected a string":
  // say what it is instead (the reverse is in params_json.cpp).
  if (j.is_object() && !j.contains("controller") && !j.contains("gains") &&
      (j.contains("stage") || j.contains("valve") || j.contains("friction"))) {
    throw InputError(
        source +
        ": is a plant file (top-level stage, valve, friction), not a gains file (controller, gains)");
  }
  JsonObjectReader top(j, source, "");
  const std::string kind = top.String("controller");
  ControllerSpec spec;
  if (kind == "ppc-smc") {
    spec.gains = PpcSmcGains{};
  } else if (kind == "pi-d") {
    spec.gains = PiDGains{};
  } else if (kind == "pdd2") {
    spec.gains = PdD2Gains{};
  } else {
    top.Fail("controller", "\"ppc-smc\", \"pi-d\" or \"pdd2\"", Quote(kind));
  }
  JsonObjectReader gr = top.Object("gains");
  std::visit(
      [&](auto& g) {
        for (const auto& f : GainFields(g)) g.*(f.member) = gr.Number(f.key);
        ReadOptions(gr, g);
      },
      spec.gains);
  gr.Finish();
  for (const auto key : kExtraSections) {
    const std::string k(key);
    if (!top.Has(k)) continue;
    const auto& v = j.at(k);
    if (k == "tuning" || k == "export") {
      top.Object(k);  // must be an object; its content is the tuner's / exporter's
    } else if (k == "name" || k == "description") {
      top.String(k);
    } else {
      if (!v.is_string() && !v.is_object() && !v.is_array())
        top.Fail(k, "a string, an array or an object", v.dump());
      top.Allow(k);
    }
  }
  top.Finish();
  ValidateGains(spec, source);
  return spec;
}

GainsFile ReadGainsFile(const std::string& path) {
  const nlohmann::json j = ReadJsonFile(path);
  GainsFile f;
  f.path = path;
  f.spec = GainsFromJson(j, path);
  f.extra = PickSections(j, kExtraSections);
  return f;
}

nlohmann::json GainsToJson(const ControllerSpec& spec) {
  nlohmann::json j = nlohmann::json::object();
  j["controller"] = std::string(spec.name());
  nlohmann::json g = nlohmann::json::object();
  std::visit(
      [&](const auto& gains) {
        for (const auto& f : GainFields(gains)) g[f.key] = gains.*(f.member);
        WriteOptions(g, gains);
      },
      spec.gains);
  j["gains"] = g;
  return j;
}

void WriteGainsFile(const std::string& path, const ControllerSpec& spec, const nlohmann::json& extra) {
  if (!extra.is_object()) throw std::invalid_argument("WriteGainsFile: extra must be a JSON object");
  nlohmann::json j = GainsToJson(spec);
  for (auto it = extra.begin(); it != extra.end(); ++it) {
    if (!IsExtraSection(it.key())) {
      throw std::invalid_argument("WriteGainsFile: section '" + it.key() +
                                  "' is not one a gains file may hold");
    }
    j[it.key()] = it.value();
  }
  GainsFromJson(j, path + " (gains to write)");  // never write a file we could not read back
  WriteFileAtomic(path, DumpJson(j));
}

}  // namespace pneutune
