// SPDX-License-Identifier: MIT
// pneutune-identify: fit the plant model to logged step data, or replay a log through a plant.
// A thin command line over pneutune::identify; each subcommand lives in its own file.

#include <CLI/CLI.hpp>
#include <string>

#include "commands.h"
#include "pneutune/app/command_line.h"
#include "pneutune/version.h"

int main(int argc, char** argv) {
  CLI::App app{"pneutune-identify: fit LuGre-film friction and servo-valve parameters to logged step data"};
  app.set_version_flag("--version", std::string("pneutune-identify ") + pneutune::kVersion);
  app.require_subcommand(1);
  pneutune::app::AddReplayCommand(app);
  pneutune::app::AddFitCommand(app);
  pneutune::app::AddDiffCommand(app);
  return pneutune::app::RunCommandLine(app, argc, argv, "pneutune-identify");
}
