#include "commands.h"
#include "pneutune/io/error.h"

namespace pneutune::app {
void AddExportCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("export", "(not built yet)");
  cmd->callback([] { throw InputError("export: not implemented yet"); });
}
}  // namespace pneutune::app
