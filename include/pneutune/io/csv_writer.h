// SPDX-License-Identifier: MIT
#pragma once
// Fast CSV output at full precision (shortest round-trip digits, std::to_chars), written through
// an AtomicFile so a failed run leaves no half file.

#include <span>
#include <string>
#include <vector>

#include "pneutune/io/atomic_file.h"

namespace pneutune {

class CsvWriter {
 public:
  /// Opens `path` (atomically) and writes the header row.
  CsvWriter(const std::string& path, const std::vector<std::string>& header);
  /// Appends one row; `values.size()` must equal the header's width.
  void Row(std::span<const double> values);
  void Row(std::initializer_list<double> values) {
    Row(std::span<const double>(values.begin(), values.size()));
  }
  /// Flushes and renames into place.
  void Commit();

 private:
  void Flush();
  AtomicFile file_;
  std::size_t width_;
  std::string buf_;
};

}  // namespace pneutune
