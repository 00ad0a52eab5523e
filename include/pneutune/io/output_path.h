// SPDX-License-Identifier: MIT
#pragma once
// Fail fast on outputs: every output a command will write is checked before the work starts, so
// a long fit or tuning run is never lost to a typo in --out.

#include <string>
#include <vector>

#include "pneutune/io/error.h"

namespace pneutune {

/// Throws InputError "<flag> <path>: ..." unless a file can be created at `path`: its folder
/// exists, is a folder and is writable, `path` is not itself a folder, and the temporary the
/// atomic writer would use can be created there (ProbeOutputFile: /proc and /sys refuse it).
/// ("" is not checked: an option given as "" is refused by the command line, command_line.h.)
void CheckOutputFile(const std::string& flag, const std::string& path);

/// Throws InputError "<flag> <path>: ..." unless `path` is a writable folder or can be created:
/// the nearest existing ancestor must be a writable folder that takes a new file, and nothing on
/// the way a file.
void CheckOutputDir(const std::string& flag, const std::string& path);

/// Collects the failures of independent outputs so that one failing write never drops another:
/// each Write runs `write` and records an InputError instead of letting it end the command.
class OutputWrites {
 public:
  template <typename F>
  void Write(F&& write) {
    try {
      write();
    } catch (const InputError& e) {
      failures_.emplace_back(e.what());
    }
  }
  const std::vector<std::string>& failures() const { return failures_; }
  /// Throws one InputError listing every failure ("; "-separated), if there was any.
  void ThrowIfFailed() const;

 private:
  std::vector<std::string> failures_;
};

}  // namespace pneutune
