// SPDX-License-Identifier: MIT
// libFuzzer harness for the step-log reader (ParseLogCsv, the in-memory core of ReadLogCsv).
// The input is the CSV text. It is read with the default column names and min_rows = 3 and 0,
// and, when its first line parses as a --columns spec, with that mapping too.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_check.h"
#include "pneutune/io/log_csv.h"

namespace {

using pneutune::ColumnMap;
using pneutune::LogData;
using pneutune::fuzz::Check;
using pneutune::fuzz::CheckFinite;

const std::string kSource = "fuzz.csv";

// What an accepted log must satisfy (log_csv.h): aligned finite columns, strictly increasing
// time, at least min_rows rows, a finite non-negative median interval.
void CheckLog(const LogData& log, std::size_t min_rows) {
  const std::size_t n = log.size();
  Check(log.path == kSource, "LogData::path is not the source name");
  Check(n >= min_rows, "fewer rows than min_rows accepted");
  Check(log.u.size() == n && log.y.size() == n, "t, u, y have different lengths");
  Check(log.r.empty() || log.r.size() == n, "r has a different length");
  Check(log.p.empty() || log.p.size() == n, "p has a different length");
  for (std::size_t k = 0; k < n; ++k) {
    CheckFinite(log.t[k], "t");
    CheckFinite(log.u[k], "u");
    CheckFinite(log.y[k], "y");
    if (!log.r.empty()) CheckFinite(log.r[k], "r");
    if (!log.p.empty()) CheckFinite(log.p[k], "p");
    if (k > 0) Check(log.t[k] > log.t[k - 1], "time not strictly increasing in an accepted log");
  }
  CheckFinite(log.median_dt, "median_dt");
  Check(n < 2 ? log.median_dt == 0.0 : log.median_dt > 0.0, "median_dt <= 0 for increasing time");
}

void Parse(std::string_view text, const ColumnMap& columns, std::size_t min_rows) {
  LogData log;
  if (pneutune::fuzz::Accepted([&] { log = pneutune::ParseLogCsv(text, kSource, columns, min_rows); }))
    CheckLog(log, min_rows);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  Parse(text, {}, 3);
  Parse(text, {}, 0);
  const std::string first_line(text.substr(0, text.find('\n')));
  if (first_line.find('=') != std::string::npos) {
    ColumnMap map;
    if (pneutune::fuzz::Accepted([&] { map = ColumnMap::Parse(first_line); })) {
      for (const auto& [logical, header] : map.names) {
        Check(!header.empty(), "ColumnMap::Parse accepted an empty header name");
        Check(map.NameOf(logical) == header, "ColumnMap::NameOf disagrees with names");
      }
      Parse(text, map, 1);
    }
  }
  return 0;
}
