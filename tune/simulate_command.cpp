#include "commands.h"
#include "pneutune/io/error.h"

namespace pneutune::app {
void AddSimulateCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "(not built yet)");
  cmd->callback([] { throw InputError("simulate: not implemented yet"); });
}
}  // namespace pneutune::app
