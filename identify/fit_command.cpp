#include "commands.h"
#include "pneutune/io/error.h"

namespace pneutune::app {
void AddFitCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("fit", "(not built yet)");
  cmd->callback([] { throw InputError("fit: not implemented yet"); });
}
}  // namespace pneutune::app
