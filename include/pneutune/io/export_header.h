// SPDX-License-Identifier: MIT
#pragma once
// C99 header with a gain set for the DSP firmware (`pneutune-tune export`): an include guard,
// one #define per constant with its unit and the paper's symbol in a comment, and the provenance
// (source files, their SHA-256, date, tool version) in a comment block.
//
// What the firmware needs to run the controller as the simulator does: the gains as the
// controller uses them (h_d in rad/s, r̈_max and the reaching term of eq. (40) in m/s² whatever
// the file's unit reading), the sample period the discrete filters and the model copy were built
// for, and — with a plant file — every constant of the inner loop's model copy (stage, valve with
// its DAC limits, LuGre-film friction; eqs. (13)–(16)).
//
// Types: switches are int 0/1 (usable in #if, which cannot compare floating constants); every
// other constant is a double literal, or with ExportOptions::float_literals a float literal (f
// suffix) holding the nearest float. Literals are the shortest digits that read back to exactly
// the exported value. ASCII only, so any embedded C compiler accepts it.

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
  std::string dt_source;     ///< where the sample period came from, e.g. "--dt" (empty: not stated)
};

struct ExportOptions {
  std::string prefix = "PNEUTUNE_";  ///< prefix of every macro; must be a C identifier start
  std::string guard;                 ///< include guard; default <prefix>GAINS_H
  bool float_literals = false;       ///< real constants as float literals (single-precision DSPs)
  double dt = 1e-4;                  ///< sample period the controller runs at [s] (10 kHz)
};

/// One exported constant (what the header defines), for tests and the --json output.
struct ExportedConstant {
  std::string macro;    ///< e.g. PNEUTUNE_K
  double value;         ///< exactly the value written (the nearest float's value with float_literals)
  std::string comment;  ///< description, unit, paper symbol
  bool flag = false;    ///< an int switch, 0 or 1 (written without a decimal point)
};

/// The constants of a spec (and of the model, if given), in header order. Throws InputError if
/// dt is not > 0 or, with float_literals, a nonzero value has no normal float.
std::vector<ExportedConstant> ExportedConstants(const ControllerSpec& spec, const PlantParams<double>* model,
                                                const ExportOptions& opt = {});

/// The header text. Throws InputError if the prefix or guard is not a valid C identifier.
std::string MakeGainsHeader(const ControllerSpec& spec, const ExportProvenance& prov,
                            const ExportOptions& opt = {}, const PlantParams<double>* model = nullptr);

/// A C double literal that reads back to exactly x ("20.0", "1.5e-05"). x must be finite.
std::string CDoubleLiteral(double x);

/// A C float literal that reads back to exactly the float nearest x ("20.0f", "1e-06f"). Throws
/// InputError if x is not finite or is nonzero and rounds to zero, a subnormal or infinity.
std::string CFloatLiteral(double x);

/// Current UTC time as ISO 8601; SOURCE_DATE_EPOCH (reproducible builds) overrides the clock.
std::string UtcDateNow();

}  // namespace pneutune
