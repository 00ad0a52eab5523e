// SPDX-License-Identifier: MIT
#pragma once
#include <CLI/CLI.hpp>

#include "pneutune/app/command_line.h"  // SetExitCode

namespace pneutune::app {
/// Each Add*Command registers a subcommand whose callback does the work (exceptions propagate
/// to main, which maps InputError to exit 2).
void AddSimulateCommand(CLI::App& app);
void AddExportCommand(CLI::App& app);
void AddOptimizeCommand(CLI::App& app);
void AddCompareCommand(CLI::App& app);
void AddCheckDeployCommand(CLI::App& app);
}  // namespace pneutune::app
