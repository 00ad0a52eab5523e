// SPDX-License-Identifier: MIT
#pragma once
#include <CLI/CLI.hpp>

#include "pneutune/app/command_line.h"  // SetExitCode

namespace pneutune::app {
/// Each Add*Command registers a subcommand whose callback does the work (exceptions propagate
/// to main, which maps InputError to exit 2).
void AddReplayCommand(CLI::App& app);
void AddFitCommand(CLI::App& app);
/// Two plant files side by side with relative differences.
void AddDiffCommand(CLI::App& app);
}  // namespace pneutune::app
