// SPDX-License-Identifier: MIT
#include "pneutune/io/params_json.h"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string_view>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/model/plant_validity.h"

namespace pneutune {

namespace {

// Top-level sections other than the parameter groups that a plant file may carry; they are kept
// verbatim. "fit" is written by `pneutune-identify fit`.
constexpr std::array<std::string_view, 4> kExtraSections = {"fit", "name", "description", "provenance"};

bool IsExtraSection(std::string_view key) { return IsOneOf(key, kExtraSections); }

// A number as the error messages print it ("nan", "inf" where the JSON writer has no spelling).
std::string FormatValue(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return FormatDouble(x);
}

// Rejects unknown keys before anything is read, so a misspelt key ("sigma_0") is reported as
// unknown rather than as the required key it was meant to be.
void RejectUnknownKeys(const nlohmann::json& j, const std::string& source) {
  JsonObjectReader top(j, source, "");
  for (const char* group : {"stage", "valve", "friction"}) top.Allow(group);
  for (const auto key : kExtraSections) top.Allow(std::string(key));
  top.Finish();
  for (const char* group : {"stage", "valve", "friction"}) {
    if (!j.contains(group) || !j.at(group).is_object()) continue;  // reported when read
    JsonObjectReader g(j.at(group), source, group);
    for (const auto& name : kPlantParamNames) {
      if (name.group == group) g.Allow(std::string(name.key));
    }
    g.Finish();
  }
}

}  // namespace

void ValidatePlant(const PlantParams<double>& p, const std::string& source) {
  const PlantProblem problem = CheckPlant(p);
  if (!problem.ok()) {
    // "<source>: <group>.<key>: expected <what>, got <value>"
    throw InputError(source + ": " + problem.key + ": expected " + problem.expected + ", got " +
                     FormatValue(problem.got));
  }
}

PlantParams<double> PlantFromJson(const nlohmann::json& j, const std::string& source) {
  // A gains file given for a plant file would be refused as "controller: unknown key": say what it
  // is instead (the reverse is in gains_json.cpp).
  if (j.is_object() && !j.contains("stage") && !j.contains("valve") && !j.contains("friction") &&
      (j.contains("controller") || j.contains("gains"))) {
    throw InputError(
        source +
        ": is a gains file (top-level controller, gains), not a plant file (stage, valve, friction)");
  }
  RejectUnknownKeys(j, source);
  JsonObjectReader top(j, source, "");
  PlantParams<double> p;

  JsonObjectReader st = top.Object("stage");
  p.stage.m = st.Number("m");
  p.stage.S_d = st.Number("S_d");
  p.stage.k = st.Number("k");
  st.Finish();

  const ValveParams<double> valve_defaults;
  JsonObjectReader va = top.Object("valve");
  p.valve.T_air = va.Number("T_air");
  p.valve.K_air = va.Number("K_air");
  p.valve.u_bias = va.Number("u_bias", valve_defaults.u_bias);
  p.valve.u_min = va.Number("u_min", valve_defaults.u_min);
  p.valve.u_max = va.Number("u_max", valve_defaults.u_max);
  va.Finish();

  const FrictionParams<double> friction_defaults;
  JsonObjectReader fr = top.Object("friction");
  p.friction.sigma0 = fr.Number("sigma0");
  p.friction.sigma1 = fr.Number("sigma1");
  p.friction.sigma2 = fr.Number("sigma2");
  p.friction.Fc = fr.Number("Fc");
  p.friction.Fs = fr.Number("Fs");
  p.friction.vs = fr.Number("vs");
  p.friction.n = fr.Number("n");
  p.friction.vb = fr.Number("vb");
  p.friction.T_inertia = fr.Number("T", friction_defaults.T_inertia);
  p.friction.tau_hp = fr.Number("tau_hp");
  p.friction.tau_hn = fr.Number("tau_hn");
  p.friction.tau_h0 = fr.Number("tau_h0");
  p.friction.v_zero = fr.Number("v_zero", friction_defaults.v_zero);
  fr.Finish();

  if (top.Has("fit")) top.Object("fit");  // must be an object; content is the fitter's business
  if (top.Has("name")) top.String("name");
  if (top.Has("description")) top.String("description");
  if (top.Has("provenance")) {
    const auto& v = j.at("provenance");
    if (!v.is_string() && !v.is_object()) top.Fail("provenance", "a string or an object", v.dump());
    top.Allow("provenance");
  }
  top.Finish();

  ValidatePlant(p, source);
  return p;
}

PlantFile ReadPlantFile(const std::string& path) {
  const nlohmann::json j = ReadJsonFile(path);
  PlantFile file;
  file.path = path;
  file.params = PlantFromJson(j, path);
  file.extra = PickSections(j, kExtraSections);
  return file;
}

nlohmann::json PlantToJson(const PlantParams<double>& p) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    const auto& name = kPlantParamNames[i];
    j[std::string(name.group)][std::string(name.key)] = PlantParamRef(p, i);
  }
  return j;
}

void WritePlantFile(const std::string& path, const PlantParams<double>& p, const nlohmann::json& extra) {
  if (!extra.is_object()) throw std::invalid_argument("WritePlantFile: extra must be a JSON object");
  nlohmann::json j = PlantToJson(p);
  for (auto it = extra.begin(); it != extra.end(); ++it) {
    if (!IsExtraSection(it.key())) {
      throw std::invalid_argument("WritePlantFile: extra section '" + it.key() +
                                  "' is not one a plant file may hold (fit, name, description, provenance)");
    }
    j[it.key()] = it.value();
  }
  // A file we could not read back is worse than no file: validate exactly what will be written.
  PlantFromJson(j, path + " (parameters to write)");
  // Written in file order (stage, valve, friction; keys named after eq. 13) for the human reader;
  // nlohmann's serializer prints the shortest digits that read back to the same double.
  nlohmann::ordered_json ordered = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < kNumPlantParams; ++i) {
    const auto& name = kPlantParamNames[i];
    ordered[std::string(name.group)][std::string(name.key)] = PlantParamRef(p, i);
  }
  for (auto it = extra.begin(); it != extra.end(); ++it)
    ordered[it.key()] = nlohmann::ordered_json(it.value());
  WriteFileAtomic(path, ordered.dump(2) + "\n");
}

}  // namespace pneutune
