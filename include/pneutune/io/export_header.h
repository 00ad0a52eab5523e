#pragma once
// C99 header with a gain set for the DSP firmware (`pneutune-tune export`): an include guard,
// one #define per gain with its unit and the paper's symbol in a comment, and the provenance
// (source file, its SHA-256, date, tool version) in a comment block. Values are written with the
// shortest digits that read back to the same double, as the controller uses them: h_d in rad/s,
// r̈_max and the reaching term of eq. (40) in m/s² whatever the file's unit reading.
// ASCII only, so any embedded C compiler accepts it.

#include <string>
#include <vector>

#include "pneutune/control/gains.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

struct ExportProvenance {
  std::string source;         ///< gains file path as given
  std::string source_sha256;  ///< SHA-256 of its bytes
  std::string model;          ///< plant file path (empty = no model constants exported)
  std::string model_sha256;
  std::string date_utc;      ///< ISO 8601, e.g. 2025-07-15T09:30:00Z
  std::string tool_version;  ///< e.g. "pneutune-tune 0.1.0"
};

struct ExportOptions {
  std::string prefix = "PNEUTUNE_";  ///< prefix of every macro; must be a C identifier start
  std::string guard;                 ///< include guard; default <prefix>GAINS_H
};

/// One exported constant (what the header defines), for tests and the --json output.
struct ExportedConstant {
  std::string macro;    ///< e.g. PNEUTUNE_K
  double value;         ///< exactly the value written
  std::string comment;  ///< description, unit, paper symbol
};

/// The constants of a spec (and of the model, if given), in header order.
std::vector<ExportedConstant> ExportedConstants(const ControllerSpec& spec, const PlantParams<double>* model,
                                                const ExportOptions& opt = {});

/// The header text. Throws InputError if the prefix or guard is not a valid C identifier.
std::string MakeGainsHeader(const ControllerSpec& spec, const ExportProvenance& prov,
                            const ExportOptions& opt = {}, const PlantParams<double>* model = nullptr);

/// A C double literal that reads back to exactly x ("20.0", "1.5e-05"). x must be finite.
std::string CDoubleLiteral(double x);

/// Current UTC time as ISO 8601; SOURCE_DATE_EPOCH (reproducible builds) overrides the clock.
std::string UtcDateNow();

}  // namespace pneutune
