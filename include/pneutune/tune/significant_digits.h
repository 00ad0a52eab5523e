// SPDX-License-Identifier: MIT
#pragma once
// Rounding to significant decimal digits, used where the tuner must not see digits the problem
// does not determine (the cost the search sees, the plant it tunes on).

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace pneutune::tune {

/// v to `digits` significant decimal digits (0 or a non-finite v: unchanged). Correctly rounded
/// by printf/strtod, so the same bits on every platform with IEEE doubles and a conforming C library.
inline double RoundToSignificantDigits(double v, int digits) {
  if (digits <= 0 || v == 0.0 || !std::isfinite(v)) return v;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*e", digits - 1, v);
  return std::strtod(buf, nullptr);
}

}  // namespace pneutune::tune
