// SPDX-License-Identifier: MIT
#include "pneutune/io/json_fields.h"

#include <sys/stat.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <unordered_set>
#include <vector>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"

namespace pneutune {

namespace {
std::string TypeName(const nlohmann::json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return std::string("boolean ") + (v.get<bool>() ? "true" : "false");
  if (v.is_number()) return "number " + v.dump();
  if (v.is_string()) return "string " + v.dump();
  if (v.is_array()) return "an array";
  return "an object";
}

// nlohmann reports a byte offset; turn it into line:column for the message.
std::string LineColumn(const std::string& text, std::size_t byte) {
  byte = std::min(byte, text.size());
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i + 1 < byte; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return std::to_string(line) + ":" + std::to_string(col);
}
}  // namespace

bool IsOneOf(std::string_view key, std::span<const std::string_view> keys) {
  return std::find(keys.begin(), keys.end(), key) != keys.end();
}

nlohmann::json PickSections(const nlohmann::json& j, std::span<const std::string_view> keys) {
  nlohmann::json out = nlohmann::json::object();
  for (const auto key : keys) {
    const std::string k(key);
    if (j.contains(k)) out[k] = j.at(k);
  }
  return out;
}

nlohmann::json ParseJson(const std::string& text, const std::string& source) {
  // Two things JSON allows and nlohmann accepts that a parameter file must not contain:
  // - a key twice in one object ("K": 20, "K": 1e9): nlohmann keeps the last silently;
  // - nesting far beyond any pneutune file (they nest ≤ 8 levels): copying or writing a value
  //   nested 10^5 deep recurses once per level and overflows the stack.
  constexpr int kMaxDepth = 64;
  std::vector<std::unordered_set<std::string>> seen;  // keys of each open object ({} for arrays)
  std::vector<std::string> path;                      // key (or "[]") at each open level
  auto key_path = [&path](const std::string& last) {
    std::string w;
    auto add = [&w](const std::string& k) {
      if (k == "[]")
        w += k;
      else if (!k.empty())
        w += (w.empty() ? "" : ".") + k;
    };
    for (const std::string& k : path) add(k);
    add(last);
    return w;
  };
  using Event = nlohmann::json::parse_event_t;
  const nlohmann::json::parser_callback_t check = [&](int /*depth*/, Event event, nlohmann::json& parsed) {
    switch (event) {
      case Event::object_start:
      case Event::array_start:
        if (static_cast<int>(seen.size()) >= kMaxDepth) {
          throw InputError(source + ": " + (path.empty() ? std::string("top level") : key_path("")) +
                           ": JSON nested more than " + std::to_string(kMaxDepth) +
                           " levels deep; no pneutune file nests like that");
        }
        seen.emplace_back();
        path.emplace_back(event == Event::array_start ? "[]" : "");
        break;
      case Event::key: {
        const std::string& key = parsed.get_ref<const std::string&>();
        if (!seen.back().insert(key).second) {
          path.back().clear();
          throw InputError(source + ": duplicate key \"" + key_path(key) +
                           "\" (only one value would be used; remove the other)");
        }
        path.back() = key;
        break;
      }
      case Event::object_end:
      case Event::array_end:
        seen.pop_back();
        path.pop_back();
        break;
      case Event::value:
        break;
    }
    return true;
  };
  try {
    return nlohmann::json::parse(text, check);
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    const auto pos = what.find("parse error");
    if (pos != std::string::npos) what = what.substr(pos);
    throw InputError(source + ":" + LineColumn(text, e.byte) + ": invalid JSON: " + what);
  } catch (const nlohmann::json::out_of_range& e) {
    // A number too large for a double ("1e400") is out_of_range, not parse_error, and carries no
    // position: locate the literal nlohmann quotes ("... parsing '1e400'") in the text.
    const std::string what = e.what();
    const auto q1 = what.find('\'');
    const auto q2 = q1 == std::string::npos ? q1 : what.find('\'', q1 + 1);
    std::string where = "1:1";
    if (q2 != std::string::npos) {
      const auto at = text.find(what.substr(q1 + 1, q2 - q1 - 1));
      if (at != std::string::npos) where = LineColumn(text, at + 1);
    }
    const auto pos = what.find("number overflow");
    throw InputError(source + ":" + where + ": invalid JSON: " +
                     (pos == std::string::npos ? what : what.substr(pos)) + " (expected a finite number)");
  }
}

nlohmann::json ReadJsonFile(const std::string& path) {
  // Parameter files are a few kB: refuse a huge (or sparse) file from its size instead of
  // reading gigabytes into memory before the parser says it is not JSON.
  constexpr long long kMaxJsonBytes = 64LL << 20;
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > kMaxJsonBytes) {
    throw InputError(path + ": file too large to be a JSON parameter file (" + std::to_string(st.st_size) +
                     " bytes, the limit is 64 MiB)");
  }
  return ParseJson(ReadFile(path), path);
}

JsonObjectReader::JsonObjectReader(const nlohmann::json& j, std::string source, std::string where)
    : j_(j), source_(std::move(source)), where_(std::move(where)) {
  if (!j_.is_object()) {
    throw InputError(source_ + ": " + (where_.empty() ? std::string("top level") : where_) +
                     ": expected an object, got " + TypeName(j_));
  }
}

std::string JsonObjectReader::Path(const std::string& key) const {
  return where_.empty() ? key : where_ + "." + key;
}

void JsonObjectReader::Fail(const std::string& key, const std::string& expected,
                            const std::string& got) const {
  throw InputError(source_ + ": " + Path(key) + ": expected " + expected + ", got " + got);
}

bool JsonObjectReader::Has(const std::string& key) const { return j_.contains(key); }

double JsonObjectReader::Number(const std::string& key) {
  used_.push_back(key);
  if (!j_.contains(key)) Fail(key, "a number (required key missing)", "nothing");
  const auto& v = j_.at(key);
  if (!v.is_number()) Fail(key, "a number", TypeName(v));
  const double x = v.get<double>();
  // (only values set in code can be non-finite: a parsed file cannot hold nan, and dump() writes
  // it as null)
  if (!std::isfinite(x)) Fail(key, "a finite number", std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf"));
  return x;
}

double JsonObjectReader::Number(const std::string& key, double fallback) {
  if (!j_.contains(key)) {
    used_.push_back(key);
    return fallback;
  }
  return Number(key);
}

std::string JsonObjectReader::String(const std::string& key) {
  used_.push_back(key);
  if (!j_.contains(key)) Fail(key, "a string (required key missing)", "nothing");
  const auto& v = j_.at(key);
  if (!v.is_string()) Fail(key, "a string", TypeName(v));
  return v.get<std::string>();
}

std::string JsonObjectReader::String(const std::string& key, const std::string& fallback) {
  if (!j_.contains(key)) {
    used_.push_back(key);
    return fallback;
  }
  return String(key);
}

bool JsonObjectReader::Bool(const std::string& key, bool fallback) {
  used_.push_back(key);
  if (!j_.contains(key)) return fallback;
  const auto& v = j_.at(key);
  if (!v.is_boolean()) Fail(key, "true or false", TypeName(v));
  return v.get<bool>();
}

JsonObjectReader JsonObjectReader::Object(const std::string& key) {
  used_.push_back(key);
  if (!j_.contains(key)) Fail(key, "an object (required key missing)", "nothing");
  return JsonObjectReader(j_.at(key), source_, Path(key));
}

void JsonObjectReader::Allow(const std::string& key) { used_.push_back(key); }

void JsonObjectReader::Finish() const {
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (std::find(used_.begin(), used_.end(), it.key()) == used_.end()) {
      std::string known;
      for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
      throw InputError(source_ + ": " + Path(it.key()) + ": unknown key (expected one of: " + known + ")");
    }
  }
}

std::string FormatDouble(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string DumpJson(const nlohmann::json& j) { return j.dump(2) + "\n"; }

}  // namespace pneutune
