#include "commands.h"
#include "pneutune/io/error.h"

namespace pneutune::app {
void AddReplayCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("replay", "(not built yet)");
  cmd->callback([] { throw InputError("replay: not implemented yet"); });
}
}  // namespace pneutune::app
