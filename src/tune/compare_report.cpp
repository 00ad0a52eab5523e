// SPDX-License-Identifier: MIT
#include "pneutune/tune/compare_report.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "pneutune/io/atomic_file.h"
#include "pneutune/io/csv_writer.h"
#include "pneutune/io/gnuplot.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/tune/thread_pool.h"

namespace pneutune::tune {
namespace {

// A table cell: '|' would end the cell and a line break the row.
std::string MarkdownCell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n' || c == '\r')
      out += ' ';
    else
      out += c;
  }
  return out;
}

// A CSV text field, quoted, its quotes doubled.
std::string CsvText(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string Fixed(double x, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

std::string General(double x, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

// True if `text` says `phrase` as a whole number ("1 mm step" in "(+1 mm step)", not in "11 mm step").
bool Mentions(const std::string& text, const std::string& phrase) {
  for (std::size_t at = text.find(phrase); at != std::string::npos; at = text.find(phrase, at + 1)) {
    const char before = at == 0 ? ' ' : text[at - 1];
    if (!std::isdigit(static_cast<unsigned char>(before)) && before != '.') return true;
  }
  return false;
}

// Gnuplot single-quoted string: a quote is written twice.
std::string GpQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    out += c;
    if (c == '\'') out += '\'';
  }
  return out + "'";
}

std::string ReadSmall(const std::string& path) {
  try {
    std::string s = ReadFile(path);
    if (s.size() > 600) s = s.substr(0, 600) + "...";
    return s;
  } catch (...) {
    return "";
  }
}

std::string EnvelopeCell(const Metrics& m) {
  if (m.diverged) return "DIVERGED";
  if (!m.envelope_defined) return "-";
  return m.envelope_violated ? "violated" : "held";
}

}  // namespace

std::string ControllerDisplayName(const ControllerSpec& spec) {
  switch (spec.kind()) {
    case ControllerKind::kPpcSmc:
      return "PPC-SMC";
    case ControllerKind::kPiD:
      return "PI-D";
    case ControllerKind::kPdD2:
      return "PDD2";
  }
  return "?";
}

std::vector<CompareRun> RunComparison(const PlantParams<double>& plant, const PlantParams<double>& model,
                                      const std::vector<CompareEntry>& entries, const Experiment& exp,
                                      bool keep_traces, std::size_t threads) {
  std::vector<CompareRun> runs(entries.size());
  ThreadPool pool(
      std::max<std::size_t>(1, std::min(threads == 0 ? HardwareThreads() : threads, entries.size())));
  pool.ParallelFor(entries.size(), [&](std::size_t i) {
    CompareRun& r = runs[i];
    r.label = entries[i].label;
    r.gains_path = entries[i].gains_path;
    r.spec = entries[i].spec;
    VectorTrace trace;
    r.result = RunClosedLoop(plant, model, r.spec, exp, keep_traces ? &trace : nullptr);
    if (keep_traces) r.trace = std::move(trace.rows);
  });
  return runs;
}

std::string ComparisonMarkdown(const std::vector<CompareRun>& runs, const Experiment& exp,
                               const std::string& title) {
  std::ostringstream os;
  if (!title.empty()) os << "### " << title << "\n\n";
  os << "| method | controller | settling time [s] | steady-state error [µm] | MAE [µm] | ITAE [m·s²] | "
        "ITAE, per-sample sum [mm·s] | max abs u [V] | saturated [s] | chattering [V/s] | envelope |\n";
  os << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
  const double duration = exp.duration > 0 ? exp.duration : 1.0;
  for (const auto& r : runs) {
    const Metrics& m = r.result.metrics;
    os << "| " << MarkdownCell(r.label) << " | " << r.spec.name() << " | " << Fixed(m.settling_time_s, 3)
       << (m.settled ? "" : " (not settled)") << " | " << General(m.steady_state_error_m * 1e6, 3) << " | "
       << General(m.mae_m * 1e6, 3) << " | " << General(m.itae_m_s2, 4) << " | "
       << General(m.itae_sample_sum_mm_s, 4) << " | " << Fixed(m.max_abs_u_V, 2) << " | "
       << Fixed(m.time_in_saturation_s, 4) << " | " << General(m.chattering_V / duration, 3) << " | "
       << EnvelopeCell(m) << " |\n";
  }
  const Metrics* any = runs.empty() ? nullptr : &runs.front().result.metrics;
  os << "\nSame plant, experiment and noise seed for every row: " << General(exp.step * 1e3, 4)
     << " mm step at " << General(exp.step_time, 4) << " s, " << General(exp.duration, 4) << " s run at "
     << General(1.0 / exp.dt, 5) << " Hz, LVDT noise " << General(exp.lvdt_noise_rms * 1e6, 3)
     << " µm RMS, seed " << exp.seed << ". ";
  if (any) {
    os << "Settling: " << SettlingBandText(*any, "µm") << "; steady-state error: mean |e| over the last "
       << General(any->steady_window_s, 3) << " s; "
       << "ITAE = ∫(t − t_step)|e| dt on [t_step, t_end]; the per-sample sum Σ(t_k − t_step)|e_k| in mm·s is "
          "the "
          "unit the paper's Table 3 appears to use. Chattering = Σ|Δu| per second of run.\n";
  }
  return os.str();
}

void WriteComparisonCsv(const std::string& path, const std::vector<CompareRun>& runs) {
  // Text columns (label, controller, file) do not fit CsvWriter's numeric rows: write directly.
  std::ostringstream os;
  os << "label,controller,gains_file,settling_time_s,settled,settling_band_m,steady_state_error_m,mae_m,itae_"
        "m_s2,"
        "itae_sample_sum_mm_s,max_abs_u_V,time_in_saturation_s,chattering_V,overshoot_m,max_abs_e_m,"
        "envelope_violated,envelope_min_margin_m,diverged\n";
  for (const auto& r : runs) {
    const Metrics& m = r.result.metrics;
    os << CsvText(r.label) << "," << r.spec.name() << "," << CsvText(r.gains_path) << ","
       << FormatDouble(m.settling_time_s) << "," << (m.settled ? 1 : 0) << ","
       << FormatDouble(m.settling_band_m) << "," << FormatDouble(m.steady_state_error_m) << ","
       << FormatDouble(m.mae_m) << "," << FormatDouble(m.itae_m_s2) << ","
       << FormatDouble(m.itae_sample_sum_mm_s) << "," << FormatDouble(m.max_abs_u_V) << ","
       << FormatDouble(m.time_in_saturation_s) << "," << FormatDouble(m.chattering_V) << ","
       << FormatDouble(m.overshoot_m) << "," << FormatDouble(m.max_abs_e_m) << ","
       << (m.envelope_violated ? 1 : 0) << ","
       << FormatDouble(m.envelope_defined ? m.envelope_min_margin_m : 0.0) << "," << (m.diverged ? 1 : 0)
       << "\n";
  }
  WriteFileAtomic(path, os.str());
}

namespace {
double Median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
}  // namespace

std::vector<RobustnessRow> RunRobustness(const std::vector<PlantParams<double>>& plants,
                                         const PlantParams<double>& model,
                                         const std::vector<CompareEntry>& entries, const Experiment& exp,
                                         std::size_t threads) {
  const std::size_t np = plants.size(), n = entries.size() * np;
  std::vector<Metrics> m(n);
  ThreadPool pool(std::max<std::size_t>(1, std::min(threads == 0 ? HardwareThreads() : threads, n)));
  pool.ParallelFor(n, [&](std::size_t k) {
    m[k] = RunClosedLoop(plants[k % np], model, entries[k / np].spec, exp).metrics;
  });
  std::vector<RobustnessRow> rows;
  const double duration = exp.duration > 0 ? exp.duration : 1.0;
  for (std::size_t e = 0; e < entries.size(); ++e) {
    RobustnessRow r;
    r.label = entries[e].label;
    r.controller = std::string(entries[e].spec.name());
    r.plants = np;
    std::vector<double> itae, sse, settle;
    r.margin_min = INFINITY;
    for (std::size_t p = 0; p < np; ++p) {
      const Metrics& x = m[e * np + p];
      if (x.diverged) ++r.diverged;
      if (!x.envelope_violated && !x.diverged) ++r.envelope_held;
      if (x.settled) ++r.settled;
      itae.push_back(x.itae_m_s2);
      sse.push_back(x.steady_state_error_m);
      settle.push_back(x.settling_time_s);
      r.max_abs_u = std::max(r.max_abs_u, x.max_abs_u_V);
      r.chattering_max = std::max(r.chattering_max, x.chattering_V / duration);
      if (x.envelope_defined) r.margin_min = std::min(r.margin_min, x.envelope_min_margin_m);
    }
    if (!std::isfinite(r.margin_min)) r.margin_min = 0.0;
    r.itae_median = Median(itae);
    r.itae_max = itae.empty() ? 0.0 : *std::max_element(itae.begin(), itae.end());
    r.sse_median = Median(sse);
    r.sse_max = sse.empty() ? 0.0 : *std::max_element(sse.begin(), sse.end());
    r.settling_median = Median(settle);
    r.settling_max = settle.empty() ? 0.0 : *std::max_element(settle.begin(), settle.end());
    if (np > 0) r.settling_band = SettlingBandText(m[e * np], "µm");  // one experiment: one band
    rows.push_back(r);
  }
  return rows;
}

std::string RobustnessMarkdown(const std::vector<RobustnessRow>& rows, const std::string& title,
                               const std::string& note) {
  std::ostringstream os;
  if (!title.empty()) os << "### " << title << "\n\n";
  os << "| method | controller | envelope held | diverged | settled | ITAE median [m·s²] | ITAE worst [m·s²] "
        "| "
        "steady-state error median / worst [µm] | settling median / worst [s]"
     << (rows.empty() || rows.front().settling_band.empty() ? "" : " (" + rows.front().settling_band + ")")
     << " | max abs u [V] | "
        "chattering worst [V/s] |\n";
  os << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& r : rows) {
    const bool ppc = r.controller == "ppc-smc";
    os << "| " << MarkdownCell(r.label) << " | " << r.controller << " | "
       << (ppc ? std::to_string(r.envelope_held) + "/" + std::to_string(r.plants) : std::string("-")) << " | "
       << r.diverged << " | " << r.settled << "/" << r.plants << " | " << General(r.itae_median, 4) << " | "
       << General(r.itae_max, 4) << " | " << General(r.sse_median * 1e6, 3) << " / "
       << General(r.sse_max * 1e6, 3) << " | " << Fixed(r.settling_median, 3) << " / "
       << Fixed(r.settling_max, 3) << " | " << Fixed(r.max_abs_u, 2) << " | " << General(r.chattering_max, 3)
       << " |\n";
  }
  if (!note.empty()) os << "\n" << note << "\n";
  return os.str();
}

void WriteRobustnessCsv(const std::string& path, const std::vector<RobustnessRow>& rows) {
  std::ostringstream os;
  os << "label,controller,plants,envelope_held,diverged,settled,itae_median_m_s2,itae_max_m_s2,sse_median_m,"
        "sse_max_m,"
        "settling_median_s,settling_max_s,max_abs_u_V,chattering_max_V_per_s,envelope_min_margin_m\n";
  for (const auto& r : rows) {
    os << CsvText(r.label) << "," << r.controller << "," << r.plants << "," << r.envelope_held << ","
       << r.diverged << "," << r.settled << "," << FormatDouble(r.itae_median) << ","
       << FormatDouble(r.itae_max) << "," << FormatDouble(r.sse_median) << "," << FormatDouble(r.sse_max)
       << "," << FormatDouble(r.settling_median) << "," << FormatDouble(r.settling_max) << ","
       << FormatDouble(r.max_abs_u) << "," << FormatDouble(r.chattering_max) << ","
       << FormatDouble(r.margin_min) << "\n";
  }
  WriteFileAtomic(path, os.str());
}

std::string ComparisonPlotTitle(const std::string& title, double step_m) {
  const std::string step = General(step_m * 1e3, 4) + " mm step";
  const std::string same = "same plant and noise seed";
  if (title.empty()) return "Step response comparison (" + step + ", " + same + ")";
  // What the title says already is not said again: "Lab (+1 mm step)" gets "(same plant and noise
  // seed)", not "(1 mm step, same plant and noise seed)".
  std::string add;
  for (const std::string& part : {step, same}) {
    if (!Mentions(title, part)) add += (add.empty() ? "" : ", ") + part;
  }
  return add.empty() ? title : title + " (" + add + ")";
}

std::string PlotDataFile(const std::string& dir, const std::string& base, std::size_t i) {
  return (std::filesystem::path(dir) / (base + "_" + std::to_string(i + 1) + ".csv")).string();
}

std::vector<std::string> PlotFiles(const std::string& dir, const std::string& base, std::size_t runs) {
  std::vector<std::string> files;
  for (std::size_t i = 0; i < runs; ++i) files.push_back(PlotDataFile(dir, base, i));
  for (const char* ext : {".gp", ".png", ".svg"})
    files.push_back((std::filesystem::path(dir) / (base + ext)).string());
  return files;
}

PlotResult PlotComparison(const std::vector<CompareRun>& runs, const Experiment& exp, const std::string& dir,
                          const std::string& base, std::size_t stride, const std::string& title) {
  PlotResult res;
  stride = std::max<std::size_t>(1, stride);
  const std::filesystem::path d(dir);
  std::vector<std::string> data;
  double max_e = 0.0;
  const double t0 = std::max(0.0, exp.step_time - 0.05);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string path = PlotDataFile(dir, base, i);
    CsvWriter csv(path, {"t", "r", "y", "e", "e_lo", "e_hi", "u"});
    const auto& tr = runs[i].trace;
    for (std::size_t k = 0; k < tr.size(); ++k) {
      const TraceRow& x = tr[k];
      if (x.t >= t0) max_e = std::max(max_e, std::abs(x.e));
      if (k % stride != 0 && k + 1 != tr.size()) continue;
      // gnuplot cannot draw ±inf: an absent envelope is written as NaN (not plotted).
      const double lo = std::isfinite(x.e_lo) ? x.e_lo : NAN, hi = std::isfinite(x.e_hi) ? x.e_hi : NAN;
      csv.Row({x.t, x.r, x.y, x.e, lo, hi, x.u});
    }
    csv.Commit();
    data.push_back(path);
  }

  const std::string gnuplot = FindOnPath("gnuplot");
  const std::string log = (d / (base + ".gnuplot.log")).string();
  const auto [terminal, ext] = ChooseGnuplotTerminal(gnuplot, 1100, 1300);
  res.image = (d / (base + ext)).string();
  res.script = (d / (base + ".gp")).string();

  const double emax_um = std::max(1.0, 1.2 * max_e * 1e6);
  const double t_end = exp.duration;
  std::ostringstream gp;
  gp << "# pneutune compare plot; re-run with: gnuplot " << GpQuote(res.script) << "\n";
  gp << "set terminal " << terminal << "\n";
  gp << "set output " << GpQuote(res.image) << "\n";
  gp << "set datafile separator ','\nset datafile missing 'NaN'\nset key autotitle columnhead\n";
  // The title the table carries (compare --title), so two plots of one job tell which is which.
  gp << "set multiplot layout 4,1 title " << GpQuote(ComparisonPlotTitle(title, exp.step)) << "\n";
  gp << "set grid\nset lmargin 12\nset xrange [" << t0 << ":" << t_end << "]\n";
  const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                          "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"};
  auto color = [&](std::size_t i) { return std::string(colors[i % 8]); };
  auto label_of = [&](std::size_t i) { return GpQuote(runs[i].label); };

  // 1: responses.
  gp << "set ylabel 'y [mm]'\nplot " << GpQuote(data.empty() ? "" : data[0])
     << " using 1:($2*1e3) with lines dt 2 lc 'black' title 'reference r'";
  for (std::size_t i = 0; i < data.size(); ++i) {
    gp << ", \\\n  " << GpQuote(data[i]) << " using 1:($3*1e3) with lines lw 1.5 lc '" << color(i)
       << "' title " << label_of(i);
  }
  gp << "\n";
  // 2: |e| on a log scale: the transient, the settling band and the steady-state level at once, and
  // PPC-SMC's envelope beside them (the nearer edge, min(σ_L, σ_R)·p), which on panel 3's linear
  // scale shrinks to a line long before it reaches the band it was set to prescribe.
  gp << "set ylabel '|e| [µm]'\nset logscale y\nset yrange [0.01:" << emax_um
     << "]\nset format y '10^{%L}'\n";
  gp << "band = " << (runs.empty() ? 0.0 : runs.front().result.metrics.settling_band_m * 1e6) << "\nplot ";
  for (std::size_t i = 0; i < data.size(); ++i) {
    gp << (i ? ", \\\n  " : "") << GpQuote(data[i]) << " using 1:(abs($4)*1e6) with lines lc '" << color(i)
       << "' title " << label_of(i);
    if (runs[i].spec.kind() == ControllerKind::kPpcSmc) {
      gp << ", \\\n  " << GpQuote(data[i])
         << " using 1:((abs($5) < $6 ? abs($5) : $6)*1e6) with lines dt 3 lc '" << color(i) << "' title "
         << GpQuote(runs[i].label + ": envelope");
    }
  }
  gp << ", \\\n  band with lines dt 2 lc 'gray' title 'settling band'\n";
  gp << "unset logscale y\nset format y '%g'\nset autoscale y\n";
  // 3: errors inside the PPC envelope.
  gp << "set ylabel 'e and PPC envelope [mm]'\nplot ";
  for (std::size_t i = 0; i < data.size(); ++i) {
    gp << (i ? ", \\\n  " : "") << GpQuote(data[i]) << " using 1:($4*1e3) with lines lc '" << color(i)
       << "' title " << label_of(i);
    if (runs[i].spec.kind() == ControllerKind::kPpcSmc) {
      gp << ", \\\n  " << GpQuote(data[i]) << " using 1:($5*1e3) with lines dt 3 lc '" << color(i)
         << "' title " << GpQuote(runs[i].label + ": -σ_L p(t)") << ", \\\n  " << GpQuote(data[i])
         << " using 1:($6*1e3) with lines dt 3 lc '" << color(i) << "' title "
         << GpQuote(runs[i].label + ": σ_R p(t)");
    }
  }
  gp << "\n";
  // 4: commands.
  gp << "set ylabel 'u [V]'\nset xlabel 't [s]'\nplot ";
  for (std::size_t i = 0; i < data.size(); ++i) {
    gp << (i ? ", \\\n  " : "") << GpQuote(data[i]) << " using 1:7 with lines lc '" << color(i) << "' title "
       << label_of(i);
  }
  gp << "\nunset multiplot\n";
  WriteFileAtomic(res.script, gp.str());

  if (gnuplot.empty()) {
    res.note = "gnuplot not found on PATH: no plot made (data and script written: " + res.script + ")";
    return res;
  }
  const int rc = RunLogged({gnuplot, res.script}, log);
  if (rc != 0 || !std::filesystem::exists(res.image)) {
    res.note = "gnuplot failed (exit " + std::to_string(rc) + "): " + ReadSmall(log);
    return res;
  }
  std::error_code ec;
  if (std::filesystem::file_size(log, ec) == 0) std::filesystem::remove(log, ec);
  res.made = true;
  res.note = "plot made with gnuplot terminal " + terminal.substr(0, terminal.find(' '));
  return res;
}

std::string RequirementsMarkdown(const std::vector<CompareRun>& runs, const Requirements& req,
                                 const Experiment& exp) {
  std::ostringstream os;
  os << "\n### Requirements (" << req.ToText() << ")\n\n| method |";
  const std::vector<std::string> names = req.Names();
  for (const std::string& n : names) {
    os << " " << (n == "settle" ? "settling time" : n == "band" ? "steady-state error" : "overshoot");
    // Every run shares the experiment, and so the band its settling time is measured in.
    if (n == "settle" && !runs.empty())
      os << " (" << SettlingBandText(runs.front().result.metrics, "µm") << ")";
    os << " |";
  }
  os << " all |\n|---|";
  for (std::size_t i = 0; i <= names.size(); ++i) os << "---|";
  os << "\n";
  for (const CompareRun& r : runs) {
    const std::vector<RequirementVerdict> verdicts = JudgeRequirements(req, {r.result.metrics}, {exp.step});
    bool all = true;
    os << "| " << MarkdownCell(r.label) << " |";
    for (const RequirementVerdict& v : verdicts) {
      os << " " << (v.held() ? "held" : "MISSED") << " (" << v.WorstText() << ") |";
      all = all && v.held();
    }
    os << " " << (all ? "held" : "MISSED") << " |\n";
  }
  return os.str();
}

}  // namespace pneutune::tune
