// SPDX-License-Identifier: MIT
#pragma once
// Plots of a fit (measured vs fitted y, and the residual) as PNG files, with an SVG beside each,
// drawn by gnuplot with the terminal compare uses (ChooseGnuplotTerminal).

#include <string>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/io/log_csv.h"

namespace pneutune {

struct PlotOutcome {
  std::vector<std::string> files;  ///< files written: the CSV data, the PNG and SVG images
  std::string note;                ///< why nothing was drawn (gnuplot missing, a gnuplot error)
};

/// The files WriteFitPlots writes for one log (the images and the script only with gnuplot; the PNG
/// only when gnuplot has a PNG terminal).
struct FitPlotNames {
  std::string stem, csv, png, svg, script;
};

/// The files of each log, in order (fit logs, then validation logs), as WriteFitPlots names them:
/// DIR/<stem>-fit.{csv,png,svg,gp}, <stem> the log's file stem made unique. Writes nothing.
std::vector<FitPlotNames> FitPlotFiles(const std::string& dir, const std::vector<std::string>& log_paths);

/// True if a `gnuplot` executable is on PATH.
bool GnuplotAvailable();

/// For each log i (fit logs, then validation logs): DIR/<stem>-fit.csv with t, y, y_fit, y_seg,
/// residuals, and DIR/<stem>-fit.png and DIR/<stem>-fit.svg (two panels: y and ŷ in mm; y − ŷ in
/// µm). Creates DIR.
/// Without gnuplot only the CSV files are written and `note` says so. Throws InputError if DIR
/// cannot be created or written.
PlotOutcome WriteFitPlots(const std::string& dir, const std::vector<LogData>& logs,
                          const std::vector<LogFitStats>& stats);

}  // namespace pneutune
