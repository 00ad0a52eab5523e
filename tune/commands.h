#pragma once
#include <CLI/CLI.hpp>

namespace pneutune::app {
/// Each Add*Command registers a subcommand whose callback does the work (exceptions propagate
/// to main, which maps InputError to exit 2).
void AddSimulateCommand(CLI::App& app);
void AddExportCommand(CLI::App& app);
void AddOptimizeCommand(CLI::App& app);
void AddCompareCommand(CLI::App& app);
/// Exit code set by the command that ran (0 unless it reported a failure it did not throw).
int ExitCode();
void SetExitCode(int code);
}  // namespace pneutune::app
