// pneutune-tune: tune the controller offline on a plant model; simulate, compare and export gains.
// A thin command line over pneutune::core / pneutune::tune; each subcommand lives in its own file.

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "commands.h"
#include "pneutune/io/error.h"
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const pneutune::InputError& e) {
    std::cerr << "pneutune-tune: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pneutune-tune: internal error: " << e.what() << "\n";
    return 3;
  }
  return pneutune::app::ExitCode();
}
