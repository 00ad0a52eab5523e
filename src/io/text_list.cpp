// SPDX-License-Identifier: MIT
#include "pneutune/io/text_list.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace pneutune {

std::vector<std::string> SplitList(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (;;) {
    const auto pos = s.find(sep, start);
    out.push_back(s.substr(start, pos == std::string::npos ? std::string::npos : pos - start));
    if (pos == std::string::npos) break;
    start = pos + 1;
  }
  return out;
}

namespace {
std::string Trimmed(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  return s.substr(first, s.find_last_not_of(" \t\r\n") - first + 1);
}
}  // namespace

std::vector<KeyValueItem> SplitKeyValues(const std::string& s, char sep) {
  std::vector<KeyValueItem> out;
  if (Trimmed(s).empty()) return out;
  for (const std::string& raw : SplitList(s, sep)) {
    KeyValueItem kv;
    kv.item = Trimmed(raw);
    const auto eq = kv.item.find('=');
    kv.has_equals = eq != std::string::npos;
    kv.key = Trimmed(kv.item.substr(0, eq));
    if (kv.has_equals) kv.value = Trimmed(kv.item.substr(eq + 1));
    out.push_back(std::move(kv));
  }
  return out;
}

bool ParseFiniteNumber(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

}  // namespace pneutune
