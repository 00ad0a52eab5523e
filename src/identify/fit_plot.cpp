// SPDX-License-Identifier: MIT
#include "pneutune/identify/fit_plot.h"

#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/csv_writer.h"
#include "pneutune/io/error.h"
#include "pneutune/io/gnuplot.h"

namespace pneutune {
namespace {

std::string Stem(const std::string& path, std::size_t i, std::set<std::string>& used) {
  std::string s = path.empty() ? "log" + std::to_string(i + 1) : std::filesystem::path(path).stem().string();
  for (char& c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '_';
  }
  std::string out = s;
  for (int k = 2; !used.insert(out).second; ++k) out = s + "-" + std::to_string(k);
  return out;
}

// Single-quoted gnuplot string: a quote inside is doubled.
std::string GpQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::vector<FitPlotNames> FitPlotFiles(const std::string& dir, const std::vector<std::string>& log_paths) {
  std::set<std::string> used;
  std::vector<FitPlotNames> out;
  for (std::size_t i = 0; i < log_paths.size(); ++i) {
    const std::string stem = Stem(log_paths[i], i, used);
    const std::filesystem::path d(dir);
    out.push_back({stem, (d / (stem + "-fit.csv")).string(), (d / (stem + "-fit.png")).string(),
                   (d / (stem + "-fit.svg")).string(), (d / (stem + "-fit.gp")).string()});
  }
  return out;
}

bool GnuplotAvailable() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

PlotOutcome WriteFitPlots(const std::string& dir, const std::vector<LogData>& logs,
                          const std::vector<LogFitStats>& stats) {
  PlotOutcome out;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError("--plot " + dir + ": cannot create the directory: " + ec.message());
  // The image terminal compare uses (pngcairo, else png; svg when gnuplot has neither), and an SVG
  // beside each PNG.
  const std::string gnuplot_exe = FindOnPath("gnuplot");
  const bool gnuplot = !gnuplot_exe.empty();
  const GnuplotTerminal terminal = gnuplot ? ChooseGnuplotTerminal(gnuplot_exe, 900, 700) : GnuplotTerminal{};
  const bool png = terminal.ext == ".png";
  std::vector<std::string> paths;
  for (const LogData& log : logs) paths.push_back(log.path);
  const std::vector<FitPlotNames> names = FitPlotFiles(dir, paths);
  for (std::size_t i = 0; i < logs.size() && i < stats.size(); ++i) {
    const LogData& log = logs[i];
    const LogFitStats& st = stats[i];
    const std::string& stem = names[i].stem;
    const std::string& csv_path = names[i].csv;
    const std::string& png_path = names[i].png;
    const std::string& svg_path = names[i].svg;
    {
      CsvWriter csv(csv_path, {"t", "y", "y_fit", "y_segments", "residual", "residual_segments"});
      // At most ~5000 points per plot: every k-th sample.
      const std::size_t every = std::max<std::size_t>(1, log.size() / 5000);
      for (std::size_t k = 0; k < log.size(); k += every) {
        const double yf = k < st.y_free.size() ? st.y_free[k] : std::nan("");
        const double ys = k < st.y_segments.size() ? st.y_segments[k] : std::nan("");
        csv.Row({log.t[k], log.y[k], yf, ys, log.y[k] - yf, log.y[k] - ys});
      }
      csv.Commit();
    }
    out.files.push_back(csv_path);
    if (!gnuplot) continue;
    char title[256];
    std::snprintf(title, sizeof title, "%s: fit %.3f %% (free run), %.3f %% (segments)", stem.c_str(),
                  st.fit_percent, st.fit_percent_segments);
    std::ostringstream plot;
    plot << "set datafile separator ','\nset datafile missing 'nan'\n"
         << "set multiplot layout 2,1 title " << GpQuote(title) << " noenhanced\n"
         << "set grid\nset ylabel 'y [mm]'\nset key top left\n"
         << "plot " << GpQuote(csv_path)
         << " skip 1 using 1:($2*1e3) with lines lw 1 title 'measured', '' skip 1 "
         << "using 1:($3*1e3) with lines lw 1 dt 2 title 'fitted (free run)'\n"
         << "set xlabel 't [s]'\nset ylabel 'y - fit [um]'\n"
         << "plot " << GpQuote(csv_path)
         << " skip 1 using 1:($5*1e6) with lines lw 1 title 'residual (free run)', '' "
         << "skip 1 using 1:($6*1e6) with lines lw 1 title 'residual (segments)'\n"
         << "unset multiplot\n";
    std::ostringstream gp;
    if (png) {
      gp << "set terminal " << terminal.terminal << "\nset output " << GpQuote(png_path) << "\n"
         << plot.str() << "reset\n";  // the SVG from the same defaults (reset keeps the terminal)
    }
    gp << "set terminal svg size 900,700 dynamic enhanced font 'sans,11'\n"
       << "set output " << GpQuote(svg_path) << "\n"
       << plot.str();
    const std::string& script = names[i].script;
    WriteFileAtomic(script, gp.str());
    const int rc = std::system(("gnuplot " + ShellQuote(script) + " 2>/dev/null").c_str());
    if (rc != 0) {
      out.note = "gnuplot failed on " + script + " (exit " + std::to_string(rc) + ")";
    } else {
      if (png) out.files.push_back(png_path);
      out.files.push_back(svg_path);
    }
  }
  if (!gnuplot) out.note = "gnuplot is not installed: wrote the plot data (CSV) only, no PNG or SVG";
  return out;
}

}  // namespace pneutune
