#pragma once
// Step logs from the DSP (SPEC §5): CSV with a header row, one row per sample.
// Required columns t [s], u [V], y [m]; optional r [m], p [Pa]; other columns ignored.

#include <map>
#include <string>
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

/// Reads a log. Throws InputError "file:line:column: ..." for a missing column, a field that is
/// not a finite number, time not strictly increasing, or fewer than `min_rows` rows.
LogData ReadLogCsv(const std::string& path, const ColumnMap& columns = {}, std::size_t min_rows = 3);

}  // namespace pneutune
