// SPDX-License-Identifier: MIT
#include "pneutune/io/csv_writer.h"

#include <cassert>
#include <charconv>

namespace pneutune {

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& header)
    : file_(path), width_(header.size()) {
  for (std::size_t i = 0; i < header.size(); ++i) buf_ += (i ? "," : "") + header[i];
  buf_ += '\n';
}

void CsvWriter::Row(std::span<const double> values) {
  assert(values.size() == width_);
  char tmp[32];
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) buf_ += ',';
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, values[i]);
    buf_.append(tmp, r.ptr);
  }
  buf_ += '\n';
  if (buf_.size() > (1u << 20)) Flush();
}

void CsvWriter::Flush() {
  file_.Write(buf_);
  buf_.clear();
}

void CsvWriter::Commit() {
  Flush();
  file_.Commit();
}

}  // namespace pneutune
