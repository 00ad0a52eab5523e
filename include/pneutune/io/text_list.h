// SPDX-License-Identifier: MIT
#pragma once
// Comma lists and numbers in option texts ("±1mm,3mm", "settle=0.2,band=20um", "sigma2,Fc").

#include <string>
#include <vector>

namespace pneutune {

/// The items of `s` between separators, in order; empty items are kept ("a,,b" → a, "", b) so
/// that the caller can reject them by name.
std::vector<std::string> SplitList(const std::string& s, char sep = ',');

/// One KEY=VALUE item of an option list ("t=ms,y=mm", "settle=0.2,band=20um").
struct KeyValueItem {
  std::string item;        ///< the item as written, without surrounding whitespace
  std::string key, value;  ///< either side of the first '=', without surrounding whitespace
  bool has_equals = false;
};

/// The items of `s` split at `sep`, each split at its first '='. A blank `s` gives none; blank
/// items are kept (item "", has_equals false) so that the caller can name them.
std::vector<KeyValueItem> SplitKeyValues(const std::string& s, char sep = ',');

/// The whole of `s` as a finite number (strtod syntax); false for "", "1x", "inf", "nan", overflow.
bool ParseFiniteNumber(const std::string& s, double& out);

}  // namespace pneutune
