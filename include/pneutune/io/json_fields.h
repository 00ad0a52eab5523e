// SPDX-License-Identifier: MIT
#pragma once
// Validating access to JSON parameter files (plant, gains, experiment). Every message names the
// file and the dotted key and says what was expected and what was found.

#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>

namespace pneutune {

/// Parses `text` as JSON; a syntax error becomes InputError "<source>:<line>:<column>: ...".
nlohmann::json ParseJson(const std::string& text, const std::string& source);
/// ReadFile + ParseJson.
nlohmann::json ReadJsonFile(const std::string& path);

/// Whether `key` is one of `keys`.
bool IsOneOf(std::string_view key, std::span<const std::string_view> keys);
/// The top-level members of the object `j` named in `keys`, verbatim, as one object (empty if
/// none): the optional sections a parameter file carries besides its parameters.
nlohmann::json PickSections(const nlohmann::json& j, std::span<const std::string_view> keys);

/// A JSON object being read: tracks the keys it was asked for so Finish() can reject the rest.
class JsonObjectReader {
 public:
  /// Throws InputError if `j` is not an object. `where` is the dotted path ("friction").
  JsonObjectReader(const nlohmann::json& j, std::string source, std::string where);

  /// A required finite number. Throws for a missing key, a non-number, NaN/inf.
  double Number(const std::string& key);
  /// An optional finite number (fallback when absent).
  double Number(const std::string& key, double fallback);
  std::string String(const std::string& key);
  std::string String(const std::string& key, const std::string& fallback);
  bool Bool(const std::string& key, bool fallback);
  bool Has(const std::string& key) const;
  /// A sub-object; marks the key as used.
  JsonObjectReader Object(const std::string& key);
  /// Marks a key as allowed without reading it (sections kept verbatim, such as "fit").
  void Allow(const std::string& key);
  /// Throws InputError naming the first key that was never read or allowed.
  void Finish() const;

  /// Error helper: "<source>: <where>.<key>: expected <expected>, got <got>".
  [[noreturn]] void Fail(const std::string& key, const std::string& expected, const std::string& got) const;
  std::string Path(const std::string& key) const;
  const std::string& source() const { return source_; }

 private:
  const nlohmann::json& j_;
  std::string source_, where_;
  std::vector<std::string> used_;
};

/// Shortest text that reads back to exactly the same double (std::to_chars).
std::string FormatDouble(double x);
/// JSON dump with 2-space indent and full-precision numbers.
std::string DumpJson(const nlohmann::json& j);

}  // namespace pneutune
