// SPDX-License-Identifier: MIT
#pragma once
// Plots of a fit (measured vs fitted y, and the residual) as SVG files drawn by gnuplot.

#include <string>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/io/log_csv.h"

namespace pneutune {

struct PlotOutcome {
  std::vector<std::string> files;  ///< SVG files written
  std::string note;                ///< why nothing was drawn (gnuplot missing, a gnuplot error)
};

/// True if a `gnuplot` executable is on PATH.
bool GnuplotAvailable();

/// For each log i (fit logs, then validation logs): DIR/<stem>-fit.csv with t, y, y_fit, y_seg,
/// residuals, and DIR/<stem>-fit.svg (two panels: y and ŷ in mm; y − ŷ in µm). Creates DIR.
/// Without gnuplot only the CSV files are written and `note` says so. Throws InputError if DIR
/// cannot be created or written.
PlotOutcome WriteFitPlots(const std::string& dir, const std::vector<LogData>& logs,
                          const std::vector<LogFitStats>& stats);

}  // namespace pneutune
