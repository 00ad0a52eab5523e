#pragma once
// Step logs from the DSP (SPEC §5): CSV with a header row, one row per sample.
// Required columns t [s], u [V], y [m]; optional r [m], p [Pa]; other columns ignored.

#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace pneutune {

/// Which header names hold the logical columns t, u, y, r, p. Default: the names themselves.
/// Parsed from "t=t_s,u=vir_V,y=qm_m" (the --columns flag).
struct ColumnMap {
  std::map<std::string, std::string> names;  ///< logical ("t") → header name ("t_s")
  std::string NameOf(const std::string& logical) const;
  /// Throws InputError for a malformed spec or an unknown logical name.
  static ColumnMap Parse(const std::string& spec);
};

/// One log, in memory. Sample k: time t[k], command u[k] held on [t_k, t_{k+1}), measured y(t_k).
struct LogData {
  std::string path;
  std::vector<double> t, u, y;
  std::vector<double> r, p;  ///< empty when the column is absent
  bool irregular = false;    ///< sample intervals differ by more than 1 % of the median
  double median_dt = 0.0;    ///< [s]
  std::size_t size() const { return t.size(); }
};

/// Largest file ReadLogCsv accepts [bytes] (1 GiB ≈ 30 M rows of t,u,y): anything bigger is
/// refused from its size alone, before any of it is read.
inline constexpr std::size_t kMaxLogBytes = std::size_t{1} << 30;

/// Reads a log. Tolerates CRLF line ends, a UTF-8 BOM, spaces around fields, quoted fields and
/// trailing empty lines. Throws InputError "file:line:column: ..." (1-based, column in bytes) for
/// an empty or binary file, a missing header or column, a duplicated column that the mapping
/// uses, a field that is not a finite number, a row with the wrong number of fields, time not
/// strictly increasing, a ';' or tab separator, or fewer than `min_rows` rows; and "file: ..."
/// for a file larger than kMaxLogBytes.
LogData ReadLogCsv(const std::string& path, const ColumnMap& columns = {}, std::size_t min_rows = 3);

/// Parses a log already in memory, with exactly the checks and messages of ReadLogCsv; `source`
/// names the input in messages ("source:line:column: ...") and becomes LogData::path. The size
/// limit kMaxLogBytes is ReadLogCsv's (it applies to files); `text` is parsed whatever its size.
LogData ParseLogCsv(std::string_view text, const std::string& source, const ColumnMap& columns = {},
                    std::size_t min_rows = 3);

}  // namespace pneutune
