// SPDX-License-Identifier: MIT
#pragma once
// Checkpoint files of a tuning run (--checkpoint FILE): the best point so far, the evaluation
// count and the stage, written atomically (temp + rename) every N evaluations and at the end.
// A run resumed from one starts its local stage from the checkpointed best.

#include <nlohmann/json.hpp>
#include <string>

#include "pneutune/tune/optimize.h"

namespace pneutune::tune {

struct Checkpoint {
  std::string fingerprint;  ///< hash of the problem (space, scenarios, objective); must match
  CheckpointState state;
  nlohmann::json info = nlohmann::json::object();  ///< free-form (best gains, seed...), not read back
};

/// FNV-1a 64-bit hash of a text, as 16 hex digits (stable across runs and builds).
std::string Fingerprint(const std::string& text);

/// Writes atomically. Throws InputError if the file cannot be written.
void WriteCheckpoint(const std::string& path, const Checkpoint& c);
/// Reads and validates. Throws InputError naming the file and key for a malformed file.
Checkpoint ReadCheckpoint(const std::string& path);

}  // namespace pneutune::tune
