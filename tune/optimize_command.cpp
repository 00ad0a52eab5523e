#include "commands.h"
#include "pneutune/io/error.h"

namespace pneutune::app {
void AddOptimizeCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("optimize", "(not built yet)");
  cmd->callback([] { throw InputError("optimize: not implemented yet"); });
}
}  // namespace pneutune::app
