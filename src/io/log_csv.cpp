// SPDX-License-Identifier: MIT
#include "pneutune/io/log_csv.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string_view>
#include <utility>

#include "pneutune/io/error.h"
#include "pneutune/io/text_list.h"

namespace pneutune {

namespace {

constexpr std::array<const char*, 5> kLogical = {"t", "u", "y", "r", "p"};
constexpr std::size_t kRequired = 3;  // t, u, y

bool IsSpace(char c) { return c == ' ' || c == '\t'; }
// Blank inside a field: a tab is a separator, not a blank, in a tab-separated log.
bool IsBlank(char c, char sep) { return c == ' ' || (c == '\t' && sep != '\t'); }

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (IsSpace(s.front()) || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (IsSpace(s.back()) || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// A field for a message: trimmed, at most 40 characters, in single quotes.
std::string Quote(std::string_view s) {
  s = Trim(s);
  std::string out(s.substr(0, 40));
  if (s.size() > 40) out += "...";
  return "'" + out + "'";
}

// The whole file in memory, read in one go.
struct Buffer {
  std::unique_ptr<char[]> data;
  std::size_t size = 0;
};

Buffer ReadAll(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    throw InputError(path + ": is a directory, expected a CSV log file");
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path + ": cannot open: " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  if (::fstat(fd, &st) != 0) throw InputError(path + ": cannot stat: " + std::strerror(errno));
  const auto too_large = [&](std::size_t bytes) {
    return InputError(path + ": file too large to be a log (" + std::to_string(bytes) +
                      " bytes, the limit is 1 GiB = " + std::to_string(kMaxLogBytes) + " bytes)");
  };
  Buffer b;
  if (S_ISREG(st.st_mode)) {
    // Refuse from the size alone: a 2 GB (possibly sparse) file is never read or allocated.
    const auto size = static_cast<std::size_t>(st.st_size);
    if (size > kMaxLogBytes) throw too_large(size);
    b.data = std::make_unique_for_overwrite<char[]>(size + 1);
    while (b.size < size) {
      const ssize_t got = ::read(fd, b.data.get() + b.size, size - b.size);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) throw InputError(path + ": read failed: " + std::strerror(errno));
      if (got == 0) break;  // the file shrank while we read it
      b.size += static_cast<std::size_t>(got);
    }
    return b;
  }
  // A pipe or device: read in chunks up to the limit.
  std::size_t cap = 1 << 20;
  b.data = std::make_unique_for_overwrite<char[]>(cap);
  for (;;) {
    if (b.size == cap) {
      if (cap > kMaxLogBytes) throw too_large(b.size);
      auto bigger = std::make_unique_for_overwrite<char[]>(cap * 2);
      std::memcpy(bigger.get(), b.data.get(), b.size);
      b.data = std::move(bigger);
      cap *= 2;
    }
    const ssize_t got = ::read(fd, b.data.get() + b.size, cap - b.size);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw InputError(path + ": read failed: " + std::strerror(errno));
    if (got == 0) break;
    b.size += static_cast<std::size_t>(got);
  }
  if (b.size > kMaxLogBytes) throw too_large(b.size);
  return b;
}

// End of the field that starts at f (the separator after it, or e). A field whose first non-blank
// character is '"' runs to the matching quote ("" inside is an escaped quote). nullptr if the
// quote is never closed on this line.
const char* FieldEnd(const char* f, const char* e, char sep) {
  const char* q = f;
  while (q < e && IsBlank(*q, sep)) ++q;
  if (q < e && *q == '"') {
    ++q;
    for (;;) {
      q = static_cast<const char*>(std::memchr(q, '"', static_cast<std::size_t>(e - q)));
      if (!q) return nullptr;
      if (q + 1 < e && q[1] == '"') {
        q += 2;
        continue;
      }
      ++q;
      break;
    }
  }
  while (q < e && *q != sep) ++q;
  return q;
}

// A header name: trimmed, quotes removed, "" unescaped.
std::string Unquote(std::string_view s) {
  s = Trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') {
    s = s.substr(1, s.size() - 2);
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
      out += s[i];
      if (s[i] == '"' && i + 1 < s.size() && s[i + 1] == '"') ++i;
    }
    return out;
  }
  return std::string(s);
}

enum class NumberStatus { kOk, kEmpty, kNotANumber, kNotFinite };

// Parses [b, e) as a double: blanks around it and one pair of quotes are allowed, a leading '+'
// too; the whole field must be consumed.
NumberStatus ParseNumber(const char* b, const char* e, double& x) {
  while (b < e && IsSpace(*b)) ++b;
  while (e > b && IsSpace(e[-1])) --e;
  if (e - b >= 2 && *b == '"' && e[-1] == '"') {
    ++b;
    --e;
    while (b < e && IsSpace(*b)) ++b;
    while (e > b && IsSpace(e[-1])) --e;
  }
  if (b == e) return NumberStatus::kEmpty;
  if (*b == '+' && e - b > 1 && b[1] != '-' && b[1] != '+') ++b;
  const auto r = std::from_chars(b, e, x);
  if (r.ptr != e) return NumberStatus::kNotANumber;
  if (r.ec == std::errc::result_out_of_range) {
    // from_chars reports underflow the same way as overflow; only overflow is an error.
    std::string s(b, e);
    x = std::strtod(s.c_str(), nullptr);
    return std::isfinite(x) ? NumberStatus::kOk : NumberStatus::kNotFinite;
  }
  if (r.ec != std::errc()) return NumberStatus::kNotANumber;
  return std::isfinite(x) ? NumberStatus::kOk : NumberStatus::kNotFinite;
}

std::string Position(const std::string& path, std::size_t line, std::size_t col) {
  return path + ":" + std::to_string(line) + ":" + std::to_string(col) + ": ";
}

// A unit name and its factor to SI.
struct UnitDef {
  const char* name;
  double scale;
};
constexpr std::array<UnitDef, 4> kTimeUnits = {{{"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}, {"µs", 1e-6}}};
constexpr std::array<UnitDef, 4> kLengthUnits = {{{"m", 1.0}, {"mm", 1e-3}, {"um", 1e-6}, {"µm", 1e-6}}};
constexpr std::array<UnitDef, 2> kVoltUnits = {{{"V", 1.0}, {"mV", 1e-3}}};
constexpr std::array<UnitDef, 4> kPressureUnits = {{{"Pa", 1.0}, {"kPa", 1e3}, {"MPa", 1e6}, {"bar", 1e5}}};

template <std::size_t N>
std::string UnitList(const std::array<UnitDef, N>& units) {
  std::string s;
  for (const auto& u : units) s += (s.empty() ? "" : ", ") + std::string(u.name);
  return s;
}

// "1e-3" etc. for messages.
std::string Num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

}  // namespace

std::string ColumnMap::NameOf(const std::string& logical) const {
  const auto it = names.find(logical);
  return it == names.end() ? logical : it->second;
}

ColumnMap ColumnMap::Parse(const std::string& spec) {
  ColumnMap map;
  const std::string_view all = Trim(spec);
  if (all.empty()) return map;
  const auto fail = [&](const std::string& what) {
    throw InputError("--columns '" + spec + "': " + what +
                     " (expected logical=header pairs separated by ',', e.g. t=t_s,u=vir_V,y=qm_m; logical "
                     "names are t, u, y, r, p)");
  };
  if (all.find(';') != std::string_view::npos && all.find(',') == std::string_view::npos &&
      all.find('=') != all.rfind('=')) {
    fail("pairs are separated by ',', not ';'");
  }
  for (const KeyValueItem& kv : SplitKeyValues(std::string(all))) {
    if (!kv.has_equals) fail("'" + kv.item + "' has no '='");
    const std::string& logical = kv.key;
    const std::string header = Unquote(kv.value);
    if (std::find(kLogical.begin(), kLogical.end(), logical) == kLogical.end()) {
      fail("unknown logical column '" + logical + "'");
    }
    if (header.empty()) fail("no header name for '" + logical + "'");
    if (map.names.count(logical)) fail("'" + logical + "' is mapped twice");
    for (const auto& [other, name] : map.names) {
      if (name == header)
        fail("header column '" + header + "' is mapped to both " + other + " and " + logical);
    }
    map.names[logical] = header;
  }
  return map;
}

LogUnits LogUnits::Parse(const std::string& spec) {
  LogUnits u;
  const std::string_view all = Trim(spec);
  if (all.empty()) return u;
  const auto fail = [&](const std::string& what) {
    throw InputError("--units '" + spec + "': " + what +
                     " (expected column=unit pairs separated by ',', e.g. t=ms,y=mm,u=V; t: " +
                     UnitList(kTimeUnits) + "; y, r: " + UnitList(kLengthUnits) +
                     "; u: " + UnitList(kVoltUnits) + "; p: " + UnitList(kPressureUnits) + ")");
  };
  bool r_given = false;
  std::vector<std::string> seen;
  for (const KeyValueItem& kv : SplitKeyValues(std::string(all))) {
    if (!kv.has_equals) fail("'" + kv.item + "' has no '='");
    const std::string& col = kv.key;
    const std::string& unit = kv.value;
    if (std::find(seen.begin(), seen.end(), col) != seen.end()) fail("'" + col + "' is given twice");
    seen.push_back(col);
    // "μ" (U+03BC, Greek mu, what most keyboards give) and "µ" (U+00B5, the micro sign of the
    // table) look the same: both are accepted.
    std::string micro = unit;
    if (micro.rfind("\xce\xbc", 0) == 0) micro.replace(0, 2, "\xc2\xb5");
    const auto pick = [&](const auto& table, std::string& name, double& scale) {
      for (const auto& d : table) {
        if (micro == d.name) {
          name = d.name;
          scale = d.scale;
          return;
        }
      }
      fail("unknown unit '" + unit + "' for " + col + " (expected one of: " + UnitList(table) + ")");
    };
    if (col == "t") {
      pick(kTimeUnits, u.t, u.t_scale);
    } else if (col == "y") {
      pick(kLengthUnits, u.y, u.y_scale);
    } else if (col == "r") {
      pick(kLengthUnits, u.r, u.r_scale);
      r_given = true;
    } else if (col == "u") {
      pick(kVoltUnits, u.u, u.u_scale);
    } else if (col == "p") {
      pick(kPressureUnits, u.p, u.p_scale);
    } else {
      fail("unknown column '" + col + "'");
    }
  }
  if (!r_given) {  // the reference is logged in the unit of the position it commands
    u.r = u.y;
    u.r_scale = u.y_scale;
  }
  return u;
}

std::string LogUnits::Spec() const { return "t=" + t + ",u=" + u + ",y=" + y + ",r=" + r + ",p=" + p; }

bool LogUnits::IsSi() const {
  return t_scale == 1.0 && u_scale == 1.0 && y_scale == 1.0 && r_scale == 1.0 && p_scale == 1.0;
}

char LogFormat::ParseSeparator(const std::string& s) {
  if (s == "," || s == "comma") return ',';
  if (s == ";" || s == "semicolon") return ';';
  if (s == "tab" || s == "\t" || s == "\\t") return '\t';
  if (s == "auto") return 0;
  throw InputError("--separator: expected ',', ';', tab or auto, got '" + s + "'");
}

char LogFormat::ParseComment(const std::string& s) {
  if (s == "none" || s.empty()) return 0;
  const auto c = static_cast<unsigned char>(s[0]);
  if (s.size() != 1 || !std::ispunct(c) || std::strchr(",;\"'+-.", s[0]) != nullptr) {
    throw InputError(
        "--comment: expected one punctuation character that cannot start a number or a "
        "name (e.g. '#', '%', '!'), or none; got '" +
        s + "'");
  }
  return s[0];
}

std::string SeparatorName(char separator) {
  switch (separator) {
    case ',':
      return ",";
    case ';':
      return ";";
    case '\t':
      return "tab";
    default:
      return "auto";
  }
}

LogData ReadLogCsv(const std::string& path, const ColumnMap& columns, std::size_t min_rows,
                   const LogFormat& format) {
  const Buffer buf = ReadAll(path);
  return ParseLogCsv(std::string_view(buf.data.get(), buf.size), path, columns, min_rows, format);
}

LogData ParseLogCsv(std::string_view text, const std::string& source, const ColumnMap& columns,
                    std::size_t min_rows, const LogFormat& format) {
  if (text.data() == nullptr) text = std::string_view("", 0);  // memchr needs a valid pointer
  const std::string& path = source;
  const char* begin = text.data();
  const char* const end = begin + text.size();

  if (const void* nul = std::memchr(begin, '\0', text.size())) {
    const char* at = static_cast<const char*>(nul);
    const std::size_t line = 1 + static_cast<std::size_t>(std::count(begin, at, '\n'));
    const char* line_start = at;
    while (line_start > begin && line_start[-1] != '\n') --line_start;
    throw InputError(Position(path, line, static_cast<std::size_t>(at - line_start) + 1) +
                     "NUL byte: this looks like a binary file, expected a CSV text log");
  }
  if (text.size() >= 3 && std::memcmp(begin, "\xEF\xBB\xBF", 3) == 0) begin += 3;  // UTF-8 BOM
  if (std::string_view(begin, static_cast<std::size_t>(end - begin)).find_first_not_of(" \t\r\n") ==
      std::string_view::npos) {
    throw InputError(Position(path, 1, 1) + "empty file, expected a header row naming the columns t,u,y");
  }

  // A comment line: its first non-blank character is the comment character.
  const char comment = format.comment;
  const auto is_comment = [comment](const char* b, const char* e) {
    while (b < e && IsSpace(*b)) ++b;
    return comment != 0 && b < e && *b == comment;
  };
  LogData log;
  log.path = path;
  log.format = format;

  // ---- header: the first line that is not a comment
  std::size_t header_no = 1;
  const char* nl = nullptr;
  const char* header_end = nullptr;
  for (;;) {
    nl = static_cast<const char*>(std::memchr(begin, '\n', static_cast<std::size_t>(end - begin)));
    header_end = nl ? nl : end;
    // Comment lines, and blank lines after a comment, come before the header.
    const bool comment_line = is_comment(begin, header_end);
    const bool blank_after_comment =
        log.comment_lines > 0 &&
        Trim(std::string_view(begin, static_cast<std::size_t>(header_end - begin))).empty();
    if (!(comment_line || blank_after_comment) || !nl) break;
    if (comment_line) ++log.comment_lines;
    ++header_no;
    begin = nl + 1;
  }
  if (header_end > begin && header_end[-1] == '\r') --header_end;
  const std::string_view header_line(begin, static_cast<std::size_t>(header_end - begin));
  if (const auto cr = header_line.find('\r'); cr != std::string_view::npos) {
    throw InputError(Position(path, header_no, cr + 1) +
                     "line ends look like CR only (old Mac format), expected LF or CRLF");
  }
  if (is_comment(begin, header_end) || (log.comment_lines > 0 && Trim(header_line).empty())) {
    throw InputError(Position(path, header_no, 1) + "only comment lines ('" + std::string(1, comment) +
                     "'), expected a header row naming the columns t,u,y");
  }
  if (Trim(header_line).empty()) {
    throw InputError(Position(path, header_no, 1) + "line " + std::to_string(header_no) +
                     " is empty, expected a header row");
  }
  char sep = format.separator;
  {
    const auto commas = std::count(header_line.begin(), header_line.end(), ',');
    const auto semis = std::count(header_line.begin(), header_line.end(), ';');
    // Tabs at the ends of the line are blanks, not separators.
    const std::string_view inner = Trim(header_line);
    const auto tabs = std::count(inner.begin(), inner.end(), '\t');
    const auto col_of = [&](char c) { return header_line.find(c) + 1; };
    if (sep == 0) {
      const int kinds = (commas > 0) + (semis > 0) + (tabs > 0);
      if (kinds > 1) {
        throw InputError(Position(path, header_no, 1) +
                         "the header row holds more than one of ',', ';' and tab: which separates the "
                         "fields? Give --separator ',' (or ';' or tab)");
      }
      sep = semis > 0 ? ';' : tabs > 0 ? '\t' : ',';
    } else {
      const auto named = [](char c) {
        return c == '\t' ? std::string("a tab") : "'" + std::string(1, c) + "'";
      };
      const char seen = commas > 0 ? ',' : semis > 0 ? ';' : tabs > 0 ? '\t' : sep;
      const bool has_sep =
          (sep == ',' && commas > 0) || (sep == ';' && semis > 0) || (sep == '\t' && tabs > 0);
      if (!has_sep && seen != sep) {
        throw InputError(Position(path, header_no, col_of(seen)) + "separator looks like " + named(seen) +
                         ", expected " + named(sep) + " (--separator " + SeparatorName(sep) +
                         "); read it with --separator " + SeparatorName(seen) + " or auto");
      }
    }
    log.format.separator = sep;
  }
  std::vector<std::string> header;
  std::vector<std::size_t> header_col;  // 1-based column of each header field
  for (const char* f = begin;;) {
    const char* fe = FieldEnd(f, header_end, sep);
    if (!fe)
      throw InputError(Position(path, header_no, static_cast<std::size_t>(f - begin) + 1) +
                       "unterminated quote");
    header.push_back(Unquote(std::string_view(f, static_cast<std::size_t>(fe - f))));
    header_col.push_back(static_cast<std::size_t>(f - begin) + 1);
    if (fe == header_end) break;
    f = fe + 1;
  }
  const auto header_list = [&] {
    std::string s;
    for (const auto& h : header) s += (s.empty() ? "" : ", ") + ("'" + h + "'");
    return s;
  };
  {
    bool all_numbers = true;
    double x;
    for (const auto& h : header)
      all_numbers = all_numbers && ParseNumber(h.data(), h.data() + h.size(), x) == NumberStatus::kOk;
    if (all_numbers) {
      throw InputError(Position(path, header_no, 1) + "missing header row: line " +
                       std::to_string(header_no) + " holds numbers (" + header_list() +
                       "), expected column names such as t,u,y");
    }
  }

  // ---- which header field feeds which logical column
  std::array<std::vector<double>*, 5> out = {&log.t, &log.u, &log.y, &log.r, &log.p};
  const std::size_t width = header.size();
  std::vector<int> slot(width, -1);
  std::size_t t_field = 0;
  for (std::size_t l = 0; l < kLogical.size(); ++l) {
    const std::string logical = kLogical[l];
    const std::string name = columns.NameOf(logical);
    const bool mapped = columns.names.count(logical) > 0;
    std::vector<std::size_t> found;
    for (std::size_t i = 0; i < width; ++i) {
      if (header[i] == name) found.push_back(i);
    }
    if (found.size() > 1) {
      throw InputError(Position(path, header_no, header_col[found[1]]) + "duplicated column '" + name +
                       "' (fields " + std::to_string(found[0] + 1) + " and " + std::to_string(found[1] + 1) +
                       "), which one is " + logical + "?");
    }
    if (found.empty()) {
      if (l >= kRequired && !mapped) continue;
      std::string hint;
      for (const auto& h : header) {
        if (h.size() == name.size() &&
            std::equal(h.begin(), h.end(), name.begin(),
                       [](unsigned char a, unsigned char b) { return std::tolower(a) == std::tolower(b); })) {
          hint = "; did you mean '" + h + "'? (names are case-sensitive; or use --columns " + logical + "=" +
                 h + ")";
        }
      }
      if (hint.empty() && !mapped) hint = "; map another name with --columns " + logical + "=NAME";
      throw InputError(Position(path, header_no, 1) +
                       (mapped ? "missing column '" + name + "' (mapped to " + logical + ")"
                               : "missing required column '" + logical + "'") +
                       " (header has: " + header_list() + ")" + hint);
    }
    slot[found[0]] = static_cast<int>(l);
    if (l == 0) t_field = found[0];
  }
  // Columns that are absent stay empty vectors.
  std::array<bool, 5> present{};
  for (const int s : slot) {
    if (s >= 0) present[static_cast<std::size_t>(s)] = true;
  }

  // ---- data rows
  const char* p = nl ? nl + 1 : end;
  {
    const auto rows = static_cast<std::size_t>(std::count(p, end, '\n')) + 1;
    for (std::size_t l = 0; l < out.size(); ++l) {
      if (present[l]) out[l]->reserve(rows);
    }
  }
  std::size_t line = header_no + 1;
  std::size_t blank_line = 0;  // first empty line seen (only trailing ones are allowed)
  std::size_t prev_line = 0;
  std::string_view t_text, prev_t_text;  // the time fields as written, for messages
  for (; p < end; ++line) {
    const char* lnl = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    const char* next = lnl ? lnl + 1 : end;
    const char* e = lnl ? lnl : end;
    if (e > p && e[-1] == '\r') --e;
    const char* q = p;
    while (q < e && IsSpace(*q)) ++q;
    if (q == e) {
      if (!blank_line) blank_line = line;
      p = next;
      continue;
    }
    if (comment != 0 && *q == comment) {
      ++log.comment_lines;
      p = next;
      continue;
    }
    if (blank_line) {
      throw InputError(Position(path, blank_line, 1) + "empty line inside the data, expected " +
                       std::to_string(width) + " fields");
    }
    std::size_t i = 0;
    std::size_t t_col = 1;
    for (const char* f = p;; ++i) {
      const char* fe = FieldEnd(f, e, sep);
      const std::size_t col = static_cast<std::size_t>(f - p) + 1;
      if (!fe) throw InputError(Position(path, line, col) + "unterminated quote");
      if (i >= width) {
        throw InputError(Position(path, line, col) + "too many fields: the header has " +
                         std::to_string(width) + " (" + header_list() + ")");
      }
      if (const int s = slot[i]; s >= 0) {
        double x;
        switch (ParseNumber(f, fe, x)) {
          case NumberStatus::kOk:
            break;
          case NumberStatus::kEmpty:
            throw InputError(Position(path, line, col) + "column '" + header[i] +
                             "': expected a number, got an empty field");
          case NumberStatus::kNotANumber: {
            const std::string_view field(f, static_cast<std::size_t>(fe - f));
            const bool decimal_comma = sep != ',' && field.find(',') != std::string_view::npos;
            throw InputError(
                Position(path, line, col) + "column '" + header[i] + "': expected a number, got " +
                Quote(field) +
                (decimal_comma ? " (a decimal comma? write the log with '.' as the decimal mark)" : ""));
          }
          case NumberStatus::kNotFinite:
            throw InputError(Position(path, line, col) + "column '" + header[i] +
                             "': expected a finite number, got " +
                             Quote(std::string_view(f, static_cast<std::size_t>(fe - f))));
        }
        out[static_cast<std::size_t>(s)]->push_back(x);
        if (i == t_field) {
          t_col = col;
          t_text = Trim(std::string_view(f, static_cast<std::size_t>(fe - f)));
        }
      }
      if (fe == e) break;
      f = fe + 1;
    }
    if (i + 1 < width) {
      throw InputError(Position(path, line, static_cast<std::size_t>(e - p) + 1) + "too few fields: got " +
                       std::to_string(i + 1) + ", the header has " + std::to_string(width) + " (" +
                       header_list() + ")");
    }
    const std::size_t n = log.t.size();
    if (n >= 2 && !(log.t[n - 1] > log.t[n - 2])) {
      throw InputError(Position(path, line, t_col) +
                       "time not strictly increasing: t = " + std::string(t_text) +
                       " after t = " + std::string(prev_t_text) + " on line " + std::to_string(prev_line));
    }
    // Two finite times whose difference overflows (|t| near 1.8e308 s) would make the median
    // interval infinite (fuzz finding); no clock of a log runs there.
    if (n >= 2 && !std::isfinite(log.t[n - 1] - log.t[n - 2])) {
      throw InputError(Position(path, line, t_col) + "time step too large: t = " + std::string(t_text) +
                       " after t = " + std::string(prev_t_text) + " on line " + std::to_string(prev_line) +
                       ", expected an interval that is a finite number of seconds");
    }
    prev_line = line;
    prev_t_text = t_text;
    p = next;
  }

  const std::size_t n = log.t.size();
  if (n < min_rows) {
    throw InputError(Position(path, prev_line ? prev_line : header_no, 1) + "expected at least " +
                     std::to_string(min_rows) + " data rows, got " + std::to_string(n) +
                     " (the data ends here)");
  }

  // ---- units: to SI (a positive factor keeps the time order checked above)
  const LogUnits& units = format.units;
  const auto scale = [](std::vector<double>& v, double k) {
    if (k != 1.0) {
      for (double& x : v) x *= k;
    }
  };
  scale(log.t, units.t_scale);
  scale(log.u, units.u_scale);
  scale(log.y, units.y_scale);
  scale(log.r, units.r_scale);
  scale(log.p, units.p_scale);
  // The conversion can underflow distinct times onto one (subnormal stamps × 1e-6) or overflow a
  // pressure (× 1e5 for bar): an accepted log keeps finite values and strictly increasing time.
  if (!units.IsSi()) {
    for (std::size_t k = 1; k < n; ++k) {
      if (!(log.t[k] > log.t[k - 1]) || !std::isfinite(log.t[k] - log.t[k - 1])) {
        throw InputError(path + ": data row " + std::to_string(k + 1) +
                         ": time not strictly increasing once " + "converted from " + units.t +
                         " to s (--units t=" + units.t + ")");
      }
    }
    const std::array<std::pair<const std::vector<double>*, const char*>, 4> cols = {
        {{&log.u, "u"}, {&log.y, "y"}, {&log.r, "r"}, {&log.p, "p"}}};
    for (const auto& [v, name] : cols) {
      for (std::size_t k = 0; k < v->size(); ++k) {
        if (!std::isfinite((*v)[k])) {
          throw InputError(path + ": data row " + std::to_string(k + 1) + ": column " + name +
                           " overflows once converted to SI (--units)");
        }
      }
    }
  }

  // ---- sampling: median interval and whether any interval departs from it by more than 1 %
  if (n >= 2) {
    std::vector<double> dt(n - 1);
    for (std::size_t k = 0; k + 1 < n; ++k) dt[k] = log.t[k + 1] - log.t[k];
    const auto mid = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
    std::nth_element(dt.begin(), mid, dt.end());
    log.median_dt = *mid;
    const double tol = 0.01 * log.median_dt;
    for (std::size_t k = 0; k + 1 < n && !log.irregular; ++k) {
      log.irregular = std::abs(log.t[k + 1] - log.t[k] - log.median_dt) > tol;
    }
  }
  return log;
}

std::vector<LogProblem> LogPlausibilityProblems(const LogData& log, const LogLimits& limits) {
  std::vector<LogProblem> problems;
  const std::size_t n = log.size();
  if (n < 2) return problems;
  const LogUnits& units = log.format.units;
  const double duration = log.t.back() - log.t.front();
  const double dt = log.median_dt;
  // The first unit (in the table's order) under which the logged numbers would be plausible.
  const auto time_unit_that_fits = [&]() -> std::string {
    for (const auto& d : kTimeUnits) {
      const double k = d.scale / units.t_scale;
      if (dt * k >= limits.min_dt && dt * k <= limits.max_dt && duration * k <= limits.max_duration)
        return d.name;
    }
    return "";
  };
  if (dt < limits.min_dt || dt > limits.max_dt || duration > limits.max_duration) {
    const std::string fits = time_unit_that_fits();
    LogProblem p;
    p.message = log.path + ": median sample interval " + Num(dt) + " s (" + Num(1.0 / dt) + " Hz) over " +
                Num(duration) + " s, read with t in " + units.t +
                ": a stage log is sampled at 50 Hz to 10 MHz and lasts at most " + Num(limits.max_duration) +
                " s";
    if (!fits.empty() && fits != units.t) {
      p.message += "; this looks like time in " + fits + ": give --units t=" + fits;
      p.units = "t=" + fits;
    }
    problems.push_back(p);
  }
  const auto [y_lo, y_hi] = std::minmax_element(log.y.begin(), log.y.end());
  const double y_range = *y_hi - *y_lo;
  double u_abs_max = 0.0;
  for (const double u : log.u) u_abs_max = std::max(u_abs_max, std::abs(u));
  const auto [u_lo, u_hi] = std::minmax_element(log.u.begin(), log.u.end());
  const double u_range = *u_hi - *u_lo;
  // u and y exchanged: a "position" spanning volts beside a "command" spanning millimetres. Said
  // before the units hints, which would otherwise read the volts as millimetres.
  const bool swapped = y_range > limits.max_y_range && y_range <= 100.0 && u_range > 0.0 && u_range <= 0.05;
  if (swapped) {
    LogProblem p;
    p.message = log.path + ": y spans " + Num(y_range) + " (read as m) and u only " + Num(u_range) +
                " (read as V): u and y look exchanged; give --columns u=<the y column>,y=<the u column>";
    p.columns = true;
    problems.push_back(p);
  } else if (y_range > limits.max_y_range) {
    LogProblem p;
    p.message = log.path + ": y spans " + Num(y_range) + " m (" + Num(*y_lo) + " to " + Num(*y_hi) +
                " m), read with y in " + units.y + ", more than the stage travel " + Num(limits.max_y_range) +
                " m";
    for (const auto& d : kLengthUnits) {
      if (d.scale < units.y_scale && y_range * d.scale / units.y_scale <= limits.max_y_range) {
        p.message += "; this looks like a position in " + std::string(d.name) + ": give --units y=" + d.name;
        p.units = "y=" + std::string(d.name);
        break;
      }
    }
    p.message += " (or, for a stage that travels further, --travel M)";
    problems.push_back(p);
  }
  if (!swapped && limits.max_abs_u > 0.0 && u_abs_max > limits.max_abs_u) {
    LogProblem p;
    p.message = log.path + ": |u| reaches " + Num(u_abs_max) + " V, read with u in " + units.u +
                ", more than " + Num(limits.max_abs_u) + " V (10 times the plant's DAC limit)";
    if (units.u_scale == 1.0 && u_abs_max * 1e-3 <= limits.max_abs_u) {
      p.message += "; this looks like a command in mV: give --units u=mV";
      p.units = "u=mV";
    }
    problems.push_back(p);
  } else if (!swapped && limits.u_rest_max > 0.0) {
    // At rest (the first samples, before y has moved by a tenth of its span) the command sits at
    // the valve's null, within a few percent of the DAC range of 0 V. A 0–10 V valve voltage with
    // its null at 5 V, or an offset channel, sits at volts instead.
    const double settle_y = 0.1 * y_range;
    std::vector<double> rest;
    for (std::size_t k = 0; k < n && std::abs(log.y[k] - log.y[0]) <= settle_y; ++k) rest.push_back(log.u[k]);
    if (rest.size() >= 10) {
      auto mid = rest.begin() + static_cast<std::ptrdiff_t>(rest.size() / 2);
      std::nth_element(rest.begin(), mid, rest.end());
      if (std::abs(*mid) > limits.u_rest_max) {
        LogProblem p;
        p.message = log.path + ": u sits at " + Num(*mid) + " V at rest (the median of the first " +
                    std::to_string(rest.size()) + " samples, before y moves), more than " +
                    Num(limits.u_rest_max) +
                    " V from 0: pneutune's u is the command about the valve's null (0 V at rest, u_bias "
                    "apart); a valve voltage logged with its null at " +
                    Num(*mid) + " V must have it subtracted before the fit";
        problems.push_back(p);
      }
    }
  }
  return problems;
}

std::string LogProblemsText(const std::vector<LogProblem>& problems) {
  std::string out;
  std::vector<std::string> units;
  bool columns = false;
  for (const LogProblem& p : problems) {
    out += (out.empty() ? "" : "\n  and ") + p.message;
    if (!p.units.empty() && std::find(units.begin(), units.end(), p.units) == units.end())
      units.push_back(p.units);
    columns = columns || p.columns;
  }
  if (problems.size() > 1 && (!units.empty() || columns)) {
    // Every fix at once, so that one run finds them all.
    std::string flags;
    if (!units.empty()) {
      flags = "--units ";
      for (std::size_t i = 0; i < units.size(); ++i) flags += (i ? "," : "") + units[i];
    }
    if (columns) flags += std::string(flags.empty() ? "" : " ") + "--columns u=...,y=...";
    out += "\n  (all of these at once: " + flags + ")";
  }
  return out;
}

void CheckLogPlausible(const LogData& log, const LogLimits& limits) {
  const std::vector<LogProblem> problems = LogPlausibilityProblems(log, limits);
  if (!problems.empty()) throw InputError(LogProblemsText(problems));
}

}  // namespace pneutune
