// SPDX-License-Identifier: MIT
#pragma once
// What the two command-line programs share: the exit code a command sets, and the one way a
// program parses its command line and maps errors to exit codes:
//   0  success (and --help, --version);
//   1  the run itself failed (a simulation diverged, an internal error);
//   2  bad input: a usage error (unknown command or flag, missing or malformed value: the message
//      names the flag) or a bad file (InputError: the message names the file and where);
//   3  identify fit: written, but the verdict is NOT TRUSTED; 4 identify fit: the plant file not
//      written (the report and plots are, to show why);
//   5  tune check-deploy: the deployed controller is not the tuned one (or runs at another rate);
//   6  tune check-deploy: the controller is the tuned one, the stage does not behave as tuned;
//   130/143 interrupted. Commands set the codes other than 0 and 2 with SetExitCode.

#include <CLI/CLI.hpp>
#include <string>

namespace pneutune::app {

/// The exit code the command set (0 unless it called SetExitCode).
int ExitCode();
void SetExitCode(int code);

/// Parses argv into `app` (whose subcommands are registered) and runs the chosen command; returns
/// the program's exit code. `program` prefixes every message ("pneutune-fit: error: ...").
/// Options whose type name is "N" (counts, seeds) take whole numbers >= 0 only: CLI11 would read
/// "-1" into an unsigned option as 2^64 − 1. Options whose type name is a path (FILE, DIR,
/// "X.csv", "X.json", "X.h") refuse an empty value, naming the flag. A --threads above the
/// machine's cores is taken, with a note on stderr.
int RunCommandLine(CLI::App& app, int argc, char** argv, const std::string& program);

/// A finite number >= 0 ("nan" and "-1" refused, naming the flag): limits where 0 means "off".
CLI::Validator NonNegativeFinite();

}  // namespace pneutune::app
