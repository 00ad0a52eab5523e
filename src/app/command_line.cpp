// SPDX-License-Identifier: MIT
#include "pneutune/app/command_line.h"

#include <cmath>
#include <exception>
#include <iostream>
#include <thread>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"

namespace pneutune::app {
namespace {
int g_exit_code = 0;
}  // namespace

int ExitCode() { return g_exit_code; }
void SetExitCode(int code) { g_exit_code = code; }

namespace {
void CheckCounts(CLI::App& app) {
  const CLI::Validator whole(
      [](std::string& s) -> std::string {
        const bool digits = !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
        return digits ? std::string() : "expected a whole number >= 0, got '" + s + "'";
      },
      "", "whole number");
  for (CLI::Option* o : app.get_options()) {
    if (o->get_type_name() == "N") o->check(whole);
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) CheckCounts(*sub);
}

// Whether an option's type name says it takes a path: FILE, DIR, or a file name with an
// extension ("P.json", "TRACE.csv", "gains.h").
bool IsPathType(const std::string& type) {
  if (type == "FILE" || type == "DIR") return true;
  for (const char* ext : {".csv", ".json", ".h"}) {
    const std::string e(ext);
    if (type.size() > e.size() && type.compare(type.size() - e.size(), e.size(), e) == 0) return true;
  }
  return false;
}

// A path given as "" would otherwise pass for "not given" (an optional output skipped) or fail
// only when the file is opened, after the work: refused while parsing, naming the flag.
void CheckPaths(CLI::App& app) {
  for (CLI::Option* o : app.get_options()) {
    const std::string type = o->get_type_name();
    if (!IsPathType(type)) continue;
    const std::string what = type == "DIR" ? "a folder" : "a file name";
    o->check(CLI::Validator(
        [what](std::string& s) -> std::string { return s.empty() ? "expected " + what + ", got \"\"" : ""; },
        "", "path"));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) CheckPaths(*sub);
}

// More threads than cores is allowed (they share the cores, the results are the same) but is
// likely a mistake copied from another machine: noted on stderr while parsing, before the work.
void NoteThreads(CLI::App& app, const std::string& program) {
  for (CLI::Option* o : app.get_options()) {
    if (!o->check_lname("threads")) continue;
    o->check(CLI::Validator(
        [program](std::string& s) -> std::string {
          const unsigned cores = std::thread::hardware_concurrency();
          unsigned long long n = 0;
          if (cores > 0 && CLI::detail::lexical_cast(s, n) && n > cores) {
            std::cerr << program << ": note: --threads " << s << " exceeds the " << cores
                      << " cores of this machine; the threads share them\n";
          }
          return "";
        },
        "", "threads"));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) NoteThreads(*sub, program);
}
}  // namespace

CLI::Validator NonNegativeFinite() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0.0;
        const bool ok = CLI::detail::lexical_cast(s, v) && std::isfinite(v) && v >= 0.0;
        return ok ? std::string() : "expected a finite number >= 0, got '" + s + "'";
      },
      "", "finite number >= 0");
}

int RunCommandLine(CLI::App& app, int argc, char** argv, const std::string& program) {
  RemoveTemporariesOnSignal();  // Ctrl-C during a write leaves no "<out>.tmp.*" behind
  CheckCounts(app);
  CheckPaths(app);
  NoteThreads(app, program);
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
