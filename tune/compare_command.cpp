#include "commands.h"
#include "pneutune/io/error.h"

namespace pneutune::app {
void AddCompareCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("compare", "(not built yet)");
  cmd->callback([] { throw InputError("compare: not implemented yet"); });
}
}  // namespace pneutune::app
