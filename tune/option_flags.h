// SPDX-License-Identifier: MIT
#pragma once
// The library's errors name its options ("scenarios.steps '0': expected ..."); the command line
// names its flags. NamingFlags runs a step of a command and, when an InputError from it starts
// with one of the listed options, rethrows it with the flag in the option's place
// ("--steps '0': expected ..."). List a longer option before its prefix.

#include <span>
#include <string>
#include <string_view>

#include "pneutune/io/error.h"

namespace pneutune::app {

/// A library option (as its errors name it) and the flag that sets it.
struct OptionFlag {
  std::string_view option, flag;
};

/// Calls f(); an InputError whose message starts with "<option> " or "<option>:" of an entry in
/// `flags` is rethrown with that option replaced by its flag; other errors pass unchanged.
template <typename F>
decltype(auto) NamingFlags(std::span<const OptionFlag> flags, F&& f) {
  try {
    return f();
  } catch (const InputError& e) {
    const std::string_view what = e.what();
    for (const OptionFlag& x : flags) {
      const std::size_t n = x.option.size();
      if (what.size() > n && what.substr(0, n) == x.option && (what[n] == ' ' || what[n] == ':')) {
        throw InputError(std::string(x.flag) + std::string(what.substr(n)));
      }
    }
    throw;
  }
}

}  // namespace pneutune::app
