// SPDX-License-Identifier: MIT
#pragma once
// How a check-deploy result is told: the console text (what was checked, the three checks with
// their tolerances, a last verdict line) and the --report JSON.

#include <nlohmann/json.hpp>
#include <string>

#include "pneutune/tune/deploy_check.h"

namespace pneutune::tune {

/// The human-readable result: what was checked, the three checks, and a last line
/// "check-deploy: OK ..." / "check-deploy: controller DIFFERS ..." / ... .
std::string DeployCheckText(const DeployCheckResult& r);

/// The result as JSON (no NaN or infinity: such values are null).
nlohmann::json DeployCheckJson(const DeployCheckResult& r);

}  // namespace pneutune::tune
