// SPDX-License-Identifier: MIT
#pragma once
// Checkpoint files of a tuning run (--checkpoint FILE): the problem they belong to, the stage, the
// best point so far and the journal of every evaluation, written atomically (temp + rename) every
// N evaluations and at the end. A resumed run replays the journal (OptimizeOptions::resume) and
// so continues the stage it was stopped in, bit for bit.

#include <nlohmann/json.hpp>
#include <string>

#include "pneutune/tune/optimize.h"

namespace pneutune::tune {

struct Checkpoint {
  std::string fingerprint;  ///< Fingerprint(problem.dump()): a short name for the problem
  /// Everything that decides the run's evaluations: controller, start gains, decision space,
  /// plant(s), model copy, scenarios, experiment, objective, optimizer and budgets.
  nlohmann::json problem = nlohmann::json::object();
  CheckpointState state;
  nlohmann::json info = nlohmann::json::object();  ///< free-form (best gains, seed...), not read back
};

/// FNV-1a 64-bit hash of a text, as 16 hex digits (stable across runs and builds).
std::string Fingerprint(const std::string& text);

/// Writes atomically. Throws InputError if the file cannot be written.
void WriteCheckpoint(const std::string& path, const Checkpoint& c);
/// Reads and validates. Throws InputError naming the file and key for a malformed file.
Checkpoint ReadCheckpoint(const std::string& path);

/// The first place where two JSON values differ, as "key.sub[3]: <a> here, <b> there" with each
/// value cut to 80 characters; "" when they are equal.
std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b, const std::string& a_name,
                            const std::string& b_name);

}  // namespace pneutune::tune
