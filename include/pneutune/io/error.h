// SPDX-License-Identifier: MIT
#pragma once
// Errors in what the user gave us (files, flags, parameter values). The apps turn an InputError
// into a one-line message on stderr and exit code 2; anything else is a bug (exit 3).

#include <stdexcept>
#include <string>

namespace pneutune {

/// Bad user input. The message names the file and line/column or key, and says what was
/// expected and what was found, e.g. "plant.json: friction.Fs: expected a number >= Fc (0.4), got 0.3".
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace pneutune
