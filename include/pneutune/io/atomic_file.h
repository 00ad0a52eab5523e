#pragma once
// Outputs are written to a temporary file beside the target and renamed over it only when
// complete, so an interrupted run never leaves a half-written file or destroys the old one.

#include <cstdio>
#include <string>
#include <vector>

namespace pneutune {

/// A file being written; becomes `path` on Commit(), is removed if destroyed uncommitted.
class AtomicFile {
 public:
  /// Opens "<path>.tmp.<pid>" for writing. Throws InputError naming `path` if it cannot.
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
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
};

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
