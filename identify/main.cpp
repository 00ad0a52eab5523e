// pneutune-identify: fit the plant model to logged step data, or replay a log through a plant.
// A thin command line over pneutune::core / pneutune::identify; each subcommand lives in its own file.

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "commands.h"
#include "pneutune/io/error.h"
#include "pneutune/version.h"

int main(int argc, char** argv) {
  CLI::App app{"pneutune-identify: fit LuGre-film friction and servo-valve parameters to logged step data"};
  app.set_version_flag("--version", std::string("pneutune-identify ") + pneutune::kVersion);
  app.require_subcommand(1);
  pneutune::app::AddReplayCommand(app);
  pneutune::app::AddFitCommand(app);
  pneutune::app::AddDiffCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const pneutune::InputError& e) {
    std::cerr << "pneutune-identify: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "pneutune-identify: internal error: " << e.what() << "\n";
    return 3;
  }
  return pneutune::app::ExitCode();
}
