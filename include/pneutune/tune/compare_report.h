// SPDX-License-Identifier: MIT
#pragma once
// The paper's Table 3 comparison: several gain sets run on the same plant and experiment, scored
// with the same metrics, tabulated (text, Markdown, CSV) and plotted with gnuplot (responses,
// errors, the PPC envelope, the commands). A library piece so the main job can reuse it.

#include <cstddef>
#include <string>
#include <vector>

#include "pneutune/control/gains.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/closed_loop.h"
#include "pneutune/sim/experiment.h"
#include "pneutune/tune/requirements.h"

namespace pneutune::tune {

/// One compared gain set and its run.
struct CompareRun {
  std::string label;       ///< column "method" (e.g. "PPC-SMC (tuned)")
  std::string gains_path;  ///< where the gains came from ("" if built in)
  ControllerSpec spec;
  ClosedLoopResult result;
  std::vector<TraceRow> trace;  ///< kept when requested (for the plot)
};

struct CompareEntry {
  std::string label, gains_path;
  ControllerSpec spec;
};

/// Runs every entry on `plant` (controller copies on `model`) with the same experiment (and
/// seed), in parallel on `threads` threads (0 = all cores); results in entry order.
std::vector<CompareRun> RunComparison(const PlantParams<double>& plant, const PlantParams<double>& model,
                                      const std::vector<CompareEntry>& entries, const Experiment& exp,
                                      bool keep_traces, std::size_t threads = 0);

/// The table in Markdown: method, controller, settling time, steady-state error, MAE, ITAE (m·s²
/// and the paper's per-sample mm·s), max |u|, time in saturation, chattering, envelope; with a
/// note on the band, window and experiment.
std::string ComparisonMarkdown(const std::vector<CompareRun>& runs, const Experiment& exp,
                               const std::string& title);

/// The same rows as CSV (SI units, full precision), written atomically.
void WriteComparisonCsv(const std::string& path, const std::vector<CompareRun>& runs);

/// Each requirement held or missed by each run (Markdown): a row per method, a column per
/// requirement, cells "held (0.153 s)" or "MISSED (0.31 s)"; `exp.step` is the runs' step.
std::string RequirementsMarkdown(const std::vector<CompareRun>& runs, const Requirements& req,
                                 const Experiment& exp);

struct PlotResult {
  bool made = false;
  std::string image;   ///< the PNG/SVG written
  std::string script;  ///< the gnuplot script (kept, so the plot can be re-made or edited)
  std::string note;    ///< why no plot, or which terminal was used
};

/// The plot's title: `title` (compare --title) and, in brackets, the step and "same plant and noise
/// seed", each only if the title does not say it already; without a title "Step response comparison
/// (...)" with both.
std::string ComparisonPlotTitle(const std::string& title, double step_m);

/// Writes <dir>/<base>_<i>.csv traces (every `stride`-th sample) and <dir>/<base>.gp, then runs
/// gnuplot (ChooseGnuplotTerminal: pngcairo, else png, else svg). Without gnuplot on PATH it writes the data
/// and script, returns made = false and a note; never throws for a missing or failing gnuplot.
PlotResult PlotComparison(const std::vector<CompareRun>& runs, const Experiment& exp, const std::string& dir,
                          const std::string& base, std::size_t stride = 10, const std::string& title = "");

/// The files PlotComparison may write for `runs` runs: the data file of run i (0-based) is
/// PlotDataFile(dir, base, i); then the script, and the image under either extension.
std::string PlotDataFile(const std::string& dir, const std::string& base, std::size_t i);
std::vector<std::string> PlotFiles(const std::string& dir, const std::string& base, std::size_t runs);

/// One gain set over many plants (robustness): how often the envelope held, the spread of ITAE.
struct RobustnessRow {
  std::string label, controller;
  std::size_t plants = 0, envelope_held = 0, diverged = 0, settled = 0;
  double itae_median = 0, itae_max = 0;          ///< [m·s²]
  double sse_median = 0, sse_max = 0;            ///< steady-state error [m]
  double settling_median = 0, settling_max = 0;  ///< [s]
  std::string settling_band;                     ///< the band they were measured in (SettlingBandText)
  double max_abs_u = 0;                          ///< over all plants [V]
  double chattering_max = 0;                     ///< Σ|Δu| per second, worst plant [V/s]
  double margin_min = 0;                         ///< worst envelope margin [m] (ppc-smc)
};

/// Runs every entry on every plant (controller copies on `model`), all with the same experiment.
std::vector<RobustnessRow> RunRobustness(const std::vector<PlantParams<double>>& plants,
                                         const PlantParams<double>& model,
                                         const std::vector<CompareEntry>& entries, const Experiment& exp,
                                         std::size_t threads = 0);
std::string RobustnessMarkdown(const std::vector<RobustnessRow>& rows, const std::string& title,
                               const std::string& note);
void WriteRobustnessCsv(const std::string& path, const std::vector<RobustnessRow>& rows);

/// Label for a controller name: "PPC-SMC", "PI-D", "PDD2".
std::string ControllerDisplayName(const ControllerSpec& spec);

}  // namespace pneutune::tune
