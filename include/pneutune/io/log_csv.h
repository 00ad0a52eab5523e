// SPDX-License-Identifier: MIT
#pragma once
// Step logs from the DSP (docs/file-formats.md): CSV with a header row, one row per sample.
// Required columns t [s], u [V], y [m]; optional r [m], p [Pa]; other columns ignored. Logs in
// other units (ms, mm, mV, ...), with ';' or tab separators and with comment lines are read with
// a LogFormat; the values are converted to SI on reading.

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

/// Units of the logged columns. Each is a name and its factor to SI (value_SI = value·scale).
/// Parsed from "t=ms,y=mm,u=V" (the --units flag): t in s, ms, us/µs; y and r in m, mm, um/µm
/// (r follows y unless given); u in V, mV; p in Pa, kPa, MPa, bar.
struct LogUnits {
  std::string t = "s", u = "V", y = "m", r = "m", p = "Pa";
  double t_scale = 1.0, u_scale = 1.0, y_scale = 1.0, r_scale = 1.0, p_scale = 1.0;
  /// Throws InputError naming --units for a malformed spec, an unknown column or unit.
  static LogUnits Parse(const std::string& spec);
  /// "t=s,u=V,y=m,r=m,p=Pa": the spec that reads the log again the same way.
  std::string Spec() const;
  bool IsSi() const;
};

/// How a log file is written: units, field separator, comment lines.
struct LogFormat {
  LogUnits units;
  /// ',' ';' or '\t'; 0 = auto: the one the header row uses (',' if it uses none).
  char separator = 0;
  /// Lines whose first non-blank character is this one are skipped (before the header and between
  /// data rows); 0 = no comment lines.
  char comment = '#';
  /// "," ";" "tab" (or a tab character) or "auto". Throws InputError naming --separator.
  static char ParseSeparator(const std::string& s);
  /// One punctuation character, or "none". Throws InputError naming --comment.
  static char ParseComment(const std::string& s);
};

/// "," ";" "tab" or "auto" (separator 0).
std::string SeparatorName(char separator);

/// One log, in memory. Sample k: time t[k], command u[k] held on [t_k, t_{k+1}), measured y(t_k).
struct LogData {
  std::string path;
  std::vector<double> t, u, y;
  std::vector<double> r, p;  ///< empty when the column is absent
  bool irregular = false;    ///< sample intervals differ by more than 1 % of the median
  double median_dt = 0.0;    ///< [s]
  /// How the file was read (provenance): the units, the separator actually used (never 0), the
  /// comment character, and how many comment lines were skipped.
  LogFormat format;
  std::size_t comment_lines = 0;
  std::size_t size() const { return t.size(); }
};

/// Largest file ReadLogCsv accepts [bytes] (1 GiB ≈ 30 M rows of t,u,y): anything bigger is
/// refused from its size alone, before any of it is read.
inline constexpr std::size_t kMaxLogBytes = std::size_t{1} << 30;

/// Reads a log. Tolerates CRLF line ends, a UTF-8 BOM, spaces around fields, quoted fields and
/// trailing empty lines. Throws InputError "file:line:column: ..." (1-based, column in bytes) for
/// an empty or binary file, a missing header or column, a duplicated column that the mapping
/// uses, a field that is not a finite number, a row with the wrong number of fields, time not
/// strictly increasing, a header whose separator is not `format.separator` (or, with auto, is
/// ambiguous), or fewer than `min_rows` rows; and "file: ..." for a file larger than kMaxLogBytes.
/// Values are converted to SI with `format.units` (time differences are checked after scaling).
LogData ReadLogCsv(const std::string& path, const ColumnMap& columns = {}, std::size_t min_rows = 3,
                   const LogFormat& format = {});

/// Parses a log already in memory, with exactly the checks and messages of ReadLogCsv; `source`
/// names the input in messages ("source:line:column: ...") and becomes LogData::path. The size
/// limit kMaxLogBytes is ReadLogCsv's (it applies to files); `text` is parsed whatever its size.
LogData ParseLogCsv(std::string_view text, const std::string& source, const ColumnMap& columns = {},
                    std::size_t min_rows = 3, const LogFormat& format = {});

/// What a stage log in SI units plausibly looks like. A log outside these limits is almost always
/// one in other units (a log in ms read as s samples at 10 Hz for 3000 s; one in mm spans metres).
struct LogLimits {
  double min_dt = 1e-7;        ///< shortest median sample interval [s] (10 MHz)
  double max_dt = 0.02;        ///< longest median sample interval [s] (50 Hz: T_air ~ 0.06 s)
  double max_duration = 3600;  ///< [s]
  double max_y_range = 0.1;    ///< largest span of y [m]: the stage travel (--travel)
  double max_abs_u = 0.0;      ///< largest |u| [V]; 0 = not checked (apps: 10 × the DAC limit)
  double u_rest_max = 0.0;     ///< largest |u| at rest [V]; 0 = not checked (apps: 20 % of the DAC limit)
};

/// One implausible thing about a log: the message ("file: ..."), and the --units item or the
/// --columns exchange that would fix it, if one would.
struct LogProblem {
  std::string message;
  std::string units;     ///< e.g. "t=ms" ("" if no unit fits)
  bool columns = false;  ///< u and y look exchanged
};

/// Every problem CheckLogPlausible finds, not only the first.
std::vector<LogProblem> LogPlausibilityProblems(const LogData& log, const LogLimits& limits);

/// The problems as one message, one line each, closed by the flag set that fixes all of them.
std::string LogProblemsText(const std::vector<LogProblem>& problems);

/// Throws InputError "file: ..." when the log's sample interval, duration, y span, |u| or u at
/// rest is outside `limits`, or u and y look exchanged — every such problem at once; the message
/// names the unit the values look like and the flag that reads them (--units t=ms, --units y=mm,
/// --units u=mV, --columns; --travel for a longer stage).
void CheckLogPlausible(const LogData& log, const LogLimits& limits);

}  // namespace pneutune
