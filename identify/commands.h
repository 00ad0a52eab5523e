#pragma once
#include <CLI/CLI.hpp>

namespace pneutune::app {
/// Each Add*Command registers a subcommand whose callback does the work (exceptions propagate
/// to main, which maps InputError to exit 2).
void AddReplayCommand(CLI::App& app);
void AddFitCommand(CLI::App& app);
/// Two plant files side by side with relative differences.
void AddDiffCommand(CLI::App& app);
/// Exit code set by the command that ran (0 unless it reported a failure it did not throw).
int ExitCode();
void SetExitCode(int code);
}  // namespace pneutune::app
