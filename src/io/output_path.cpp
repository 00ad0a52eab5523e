// SPDX-License-Identifier: MIT
#include "pneutune/io/output_path.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"

namespace pneutune {

namespace fs = std::filesystem;

namespace {

// The folder an output file lands in ("." for a bare name).
fs::path FolderOf(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? fs::path(".") : parent;
}

void RequireWritableFolder(const std::string& flag, const std::string& path, const fs::path& folder) {
  std::error_code ec;
  const auto st = fs::status(folder, ec);
  if (!fs::exists(st)) {
    throw InputError(flag + " " + path + ": folder " + folder.string() +
                     " does not exist (create it first, or choose another " + flag + ")");
  }
  if (!fs::is_directory(st)) {
    throw InputError(flag + " " + path + ": " + folder.string() + " is not a folder");
  }
  if (::access(folder.c_str(), W_OK | X_OK) != 0) {
    throw InputError(flag + " " + path + ": folder " + folder.string() +
                     " is not writable: " + std::strerror(errno));
  }
}

// A writable-looking folder may still refuse a new file (/proc, /sys, a read-only mount): the
// temporary the atomic writer would use is created and removed.
void RequireCreatable(const std::string& flag, const std::string& path, const std::string& probe) {
  const std::string why = ProbeOutputFile(probe);
  if (!why.empty()) {
    throw InputError(flag + " " + path + ": cannot create a file in " + FolderOf(probe).string() + ": " +
                     why + " (choose another " + flag + ")");
  }
}

}  // namespace

void CheckOutputFile(const std::string& flag, const std::string& path) {
  if (path.empty()) return;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    throw InputError(flag + " " + path + ": is a folder, expected a file name");
  }
  RequireWritableFolder(flag, path, FolderOf(path));
  RequireCreatable(flag, path, path);
}

void CheckOutputDir(const std::string& flag, const std::string& path) {
  if (path.empty()) return;
  std::error_code ec;
  fs::path p = fs::path(path);
  if (fs::exists(p, ec)) {
    if (!fs::is_directory(p, ec)) throw InputError(flag + " " + path + ": exists and is not a folder");
    if (::access(p.c_str(), W_OK | X_OK) != 0) {
      throw InputError(flag + " " + path + ": folder is not writable: " + std::strerror(errno));
    }
    RequireCreatable(flag, path, (p / ".pneutune-probe").string());
    return;
  }
  // Created on demand (create_directories): the nearest existing ancestor must take it.
  fs::path ancestor = p.parent_path();
  while (!ancestor.empty() && !fs::exists(ancestor, ec)) ancestor = ancestor.parent_path();
  if (ancestor.empty()) ancestor = p.is_absolute() ? fs::path("/") : fs::path(".");
  RequireWritableFolder(flag, path, ancestor);
  RequireCreatable(flag, path, (ancestor / ".pneutune-probe").string());
}

void OutputWrites::ThrowIfFailed() const {
  if (failures_.empty()) return;
  std::string all;
  for (const auto& f : failures_) all += (all.empty() ? "" : "; ") + f;
  throw InputError(all);
}

}  // namespace pneutune
