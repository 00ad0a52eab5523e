// SPDX-License-Identifier: MIT
#pragma once
// Plant parameter files (docs/file-formats.md): {"stage": {...}, "valve": {...},
// "friction": {...}} in SI units, keys named after eq. (13) and Table 2; a fitted file adds a "fit"
// section (kept verbatim).

#include <nlohmann/json.hpp>
#include <string>

#include "pneutune/model/plant_params.h"

namespace pneutune {

/// A plant file as read: the parameters and any extra top-level sections ("fit", ...).
struct PlantFile {
  std::string path;
  PlantParams<double> params;
  nlohmann::json extra = nlohmann::json::object();
};

/// Parses and validates. Every key is checked: unknown, missing, wrong type or impossible values
/// (m <= 0, Fs < Fc, n <= 0, T_air < 0, u_min >= u_max, ...) throw InputError
/// "<path>: <group>.<key>: expected ..., got ...". `source` names the file in messages.
PlantParams<double> PlantFromJson(const nlohmann::json& j, const std::string& source);
PlantFile ReadPlantFile(const std::string& path);

/// Throws InputError naming the key if a parameter set is physically impossible.
void ValidatePlant(const PlantParams<double>& p, const std::string& source);

nlohmann::json PlantToJson(const PlantParams<double>& p);
/// Writes params plus `extra` top-level sections, atomically, numbers at full precision.
void WritePlantFile(const std::string& path, const PlantParams<double>& p,
                    const nlohmann::json& extra = nlohmann::json::object());

}  // namespace pneutune
