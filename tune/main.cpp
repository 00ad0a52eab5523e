// SPDX-License-Identifier: MIT
// pneutune-tune: tune the controller offline on a plant model; simulate, compare and export gains.
// A thin command line over pneutune::tune; each subcommand lives in its own file.

#include <CLI/CLI.hpp>
#include <string>

#include "commands.h"
#include "pneutune/app/command_line.h"
#include "pneutune/version.h"

int main(int argc, char** argv) {
  CLI::App app{
      "pneutune-tune: tune the PPC-SMC position controller (and PI-D, PDD2 baselines) offline against ITAE"};
  app.set_version_flag("--version", std::string("pneutune-tune ") + pneutune::kVersion);
  app.require_subcommand(1);
  pneutune::app::AddSimulateCommand(app);
  pneutune::app::AddExportCommand(app);
  pneutune::app::AddOptimizeCommand(app);
  pneutune::app::AddCompareCommand(app);
  pneutune::app::AddCheckDeployCommand(app);
  return pneutune::app::RunCommandLine(app, argc, argv, "pneutune-tune");
}
