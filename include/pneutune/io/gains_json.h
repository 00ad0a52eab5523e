// SPDX-License-Identifier: MIT
#pragma once
// Gains files (docs/file-formats.md):
// {"controller": "ppc-smc" | "pi-d" | "pdd2", "gains": {...}}, SI units.
// Optional top-level sections kept verbatim: "reading" and "notes" (documentation of how the
// printed values are read), "tuning" (written by the tuner), "name", "description",
// "provenance", "export" (written by `pneutune-tune export --json`).

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "pneutune/control/gains.h"

namespace pneutune {

struct GainsFile {
  std::string path;
  ControllerSpec spec;
  nlohmann::json extra = nlohmann::json::object();  ///< the optional sections, verbatim
};

/// The numeric gains of a spec by file key, in file order (e.g. {"K", 20.0}, {"g_s", 99.0}, ...).
std::vector<std::pair<std::string, double>> NumericGainList(const ControllerSpec& spec);

/// Throws InputError "<source>: gains.<key>: expected ..., got ..." for the first impossible
/// value (CheckGains).
void ValidateGains(const ControllerSpec& spec, const std::string& source);

/// Parses and validates: unknown, missing and mistyped keys and impossible values throw
/// InputError naming `source` and the key.
ControllerSpec GainsFromJson(const nlohmann::json& j, const std::string& source);
GainsFile ReadGainsFile(const std::string& path);

/// {"controller": ..., "gains": {...}} at full precision.
nlohmann::json GainsToJson(const ControllerSpec& spec);
/// Writes spec plus `extra` top-level sections (only the optional ones above), atomically.
void WriteGainsFile(const std::string& path, const ControllerSpec& spec,
                    const nlohmann::json& extra = nlohmann::json::object());

}  // namespace pneutune
