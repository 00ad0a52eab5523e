#include "pneutune/app/command_line.h"

#include <exception>
#include <iostream>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"

namespace pneutune::app {
namespace {
int g_exit_code = 0;
}  // namespace

int ExitCode() { return g_exit_code; }
void SetExitCode(int code) { g_exit_code = code; }

int RunCommandLine(CLI::App& app, int argc, char** argv, const std::string& program) {
  RemoveTemporariesOnSignal();  // Ctrl-C during a write leaves no "<out>.tmp.*" behind
  const auto commands = [&app] {
    std::string list;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
      list += (list.empty() ? "" : ", ") + sub->get_name();
    return list;
  };
  // CLI11 says "A subcommand is required" for a misspelt command: name it and list the valid ones.
  if (argc >= 2 && argv[1][0] != '-') {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
      known = known || sub->check_name(argv[1]);
    if (!known) {
      std::cerr << program << ": error: unknown command '" << argv[1] << "'; the commands are: " << commands()
                << " (see " << program << " --help)\n";
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::cerr << program << ": error: " << e.what();
    if (argc < 2) std::cerr << " (the commands are: " << commands() << ")";
    std::cerr << "\nRun with --help for the options.\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << program << ": internal error: " << e.what() << "\n";
    return 1;
  }
  return ExitCode();
}

}  // namespace pneutune::app
