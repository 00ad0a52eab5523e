// SPDX-License-Identifier: MIT
#pragma once
// Shared by the libFuzzer harnesses: InputError is the expected outcome for bad input; any other
// exception, a crash, a sanitizer report or a non-finite value in an accepted result is a finding
// and aborts (libFuzzer then saves the input as crash-<sha1>).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "pneutune/io/error.h"

namespace pneutune::fuzz {

[[noreturn]] inline void Finding(const std::string& what) {
  std::fprintf(stderr, "FUZZ FINDING: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

inline void Check(bool ok, const std::string& what) {
  if (!ok) Finding(what);
}

inline void CheckFinite(double x, const std::string& what) {
  if (!std::isfinite(x)) Finding(what + " is not finite in an accepted result");
}

/// Runs f(); InputError is a normal outcome (returns false), success returns true, anything else
/// is a finding. The InputError message must not be empty.
template <typename F>
bool Accepted(F&& f) {
  try {
    f();
    return true;
  } catch (const InputError& e) {
    Check(e.what()[0] != '\0', "InputError with an empty message");
    return false;
  } catch (const std::exception& e) {
    Finding(std::string("exception other than InputError: ") + e.what());
  } catch (...) {
    Finding("non-std exception");
  }
}

}  // namespace pneutune::fuzz
