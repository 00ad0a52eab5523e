// SPDX-License-Identifier: MIT
#pragma once
// The gnuplot both plotting commands use (`identify fit --plot`, `tune compare`): where it is, how
// to run it, and which terminal draws the images, so that both write the same image format.

#include <string>
#include <vector>

namespace pneutune {

/// The full path of `exe` on PATH (an executable file), or "" if there is none.
std::string FindOnPath(const std::string& exe);

/// Runs argv (argv[0] a path) with stdin from /dev/null and stdout and stderr to `log` (created or
/// truncated); returns its exit status, -1 if it could not be started or did not exit normally.
int RunLogged(const std::vector<std::string>& args, const std::string& log);

/// A gnuplot terminal line ("pngcairo size 900,700 font ',10'") and the extension of its images.
struct GnuplotTerminal {
  std::string terminal;
  std::string ext;  ///< ".png" or ".svg"
};

/// The terminal for images of width × height pixels: pngcairo if `gnuplot` has it, else png, else
/// svg. With no gnuplot (`gnuplot` empty) pngcairo, for a script kept to be run later.
GnuplotTerminal ChooseGnuplotTerminal(const std::string& gnuplot, int width, int height);

}  // namespace pneutune
