// SPDX-License-Identifier: MIT
#pragma once
// Outputs are written to a temporary file beside the target and renamed over it only when
// complete, so an interrupted run never leaves a half-written file or destroys the old one.
// A target that is not a regular file (/dev/null, /dev/stdout, a FIFO) is written directly:
// renaming over it would replace the device with a file. A symbolic link keeps pointing where it
// did: the temporary goes beside the file it names. An existing file keeps its permissions.

#include <cstdio>
#include <string>
#include <vector>

namespace pneutune {

/// A file being written; becomes `path` on Commit(), is removed if destroyed uncommitted (or
/// if the process is stopped by a signal, see RemoveTemporariesOnSignal).
class AtomicFile {
 public:
  /// Opens "<target>.tmp.<pid>.<n>" for writing (target: `path`, or the file a symbolic link
  /// `path` names), or `path` itself if it is a device or FIFO. Throws InputError naming `path`
  /// if it cannot.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::FILE* get() { return f_; }
  void Write(const std::string& s);
  /// Flushes, closes and renames over the target. Throws InputError on any I/O failure.
  void Commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_, target_, tmp_;
  std::FILE* f_ = nullptr;
  bool direct_ = false;  // writing to a device or FIFO: no temporary, no rename
  int slot_ = -1;        // registered for removal on a signal
};

/// Makes SIGINT, SIGTERM and SIGHUP remove the temporaries of every AtomicFile still being
/// written, then end the process as the signal would have. Signals already ignored stay ignored;
/// handlers installed later (a cooperative stop) take precedence while they are installed.
void RemoveTemporariesOnSignal();

/// Tries the one step of writing `path` that fails on a folder refusing new files (/proc, /sys,
/// a read-only mount): creates and removes the temporary an AtomicFile of `path` would write.
/// Returns "" if it could (or if `path` is a device or FIFO, which is written directly), else the
/// reason (strerror). Writes nothing else.
std::string ProbeOutputFile(const std::string& path);

/// Writes `content` to `path` atomically.
void WriteFileAtomic(const std::string& path, const std::string& content);

/// Reads a whole file. Throws InputError naming the file if it cannot be read.
std::string ReadFile(const std::string& path);

/// Whether `a` and `b` name the same file: the same inode (both exist), or the same path after
/// normalisation (absolute, ".", ".." and symlinks resolved), which also holds before either exists.
bool SameFile(const std::string& a, const std::string& b);

/// Throws InputError if `output` names the same file as any of `inputs` (SameFile): an output
/// must never overwrite an input.
void RefuseOverwrite(const std::string& output, const std::vector<std::string>& inputs);

}  // namespace pneutune
