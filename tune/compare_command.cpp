// SPDX-License-Identifier: MIT
// `pneutune-tune compare`: the paper's Table 3 — several gains files run on the same plant and
// experiment (same noise seed), scored with the same metrics; printed, written as Markdown and CSV,
// and plotted with gnuplot.

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "experiment_flags.h"
#include "option_flags.h"
#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/experiment_json.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/output_path.h"
#include "pneutune/io/params_json.h"
#include "pneutune/io/text_list.h"
#include "pneutune/tune/compare_report.h"
#include "pneutune/tune/scenarios.h"

namespace pneutune::app {
namespace {

struct CompareArgs {
  std::string plant, model, out_dir = ".", name = "compare", title;
  std::vector<std::string> gains, labels;
  ExperimentFlags experiment;  ///< --experiment and its overrides (shared with simulate)
  std::size_t stride = 10, threads = 0;
  std::string plants;  // robustness set, e.g. box:20x50
  std::uint64_t plants_seed = 101;
  std::string vary;
  std::string require;
  bool no_plot = false, quiet = false;
};

void RunCompare(const CompareArgs& a) {
  if (a.gains.empty()) throw InputError("compare: expected at least one --gains file");
  if (!a.labels.empty() && a.labels.size() != a.gains.size()) {
    throw InputError("compare: --label: expected one per --gains (" + std::to_string(a.gains.size()) +
                     "), got " + std::to_string(a.labels.size()));
  }
  if (a.name.empty() || a.name.find('/') != std::string::npos) {
    throw InputError("--name: expected a file name stem without '/', got '" + a.name + "'");
  }
  // Fail fast: the output folder is checked before any run.
  CheckOutputDir("--out-dir", a.out_dir);
  const PlantFile plant = ReadPlantFile(a.plant);
  const PlantFile model = a.model.empty() ? plant : ReadPlantFile(a.model);
  Experiment x = BuildExperiment(a.experiment);
  {
    // The stage's own sample period and noise: from the fitted plant's logs unless given.
    const SamplingFit f = FitForSampling(plant, a.plant, model, a.model);
    DefaultToFittedLogs(x, a.experiment.dt.has_value(), a.experiment.noise.has_value(),
                        a.experiment.experiment, f.fit, f.source, "compare", a.quiet);
  }
  tune::Requirements req;
  if (!a.require.empty()) {
    constexpr OptionFlag kRequireFlag[] = {{"requirements", "--require"}};
    req = NamingFlags(kRequireFlag, [&] { return tune::ParseRequirements(a.require); });
    if (req.band_m) x.metrics.settling_band_m = *req.band_m;  // settling is judged in the required band
  }

  std::vector<tune::CompareEntry> entries;
  std::map<std::string, int> count;
  for (std::size_t i = 0; i < a.gains.size(); ++i) {
    const GainsFile g = ReadGainsFile(a.gains[i]);
    tune::CompareEntry e;
    e.gains_path = a.gains[i];
    e.spec = g.spec;
    e.label = a.labels.empty() ? tune::ControllerDisplayName(g.spec) : a.labels[i];
    ++count[e.label];
    entries.push_back(e);
  }
  if (a.labels.empty()) {  // duplicate names get the file stem
    for (auto& e : entries) {
      if (count[e.label] > 1) e.label += " (" + std::filesystem::path(e.gains_path).stem().string() + ")";
    }
  }

  const std::filesystem::path dir(a.out_dir);
  const std::string md = (dir / (a.name + ".md")).string(), csv = (dir / (a.name + ".csv")).string();
  std::vector<std::string> inputs = a.gains;
  inputs.push_back(a.plant);
  if (!a.model.empty()) inputs.push_back(a.model);
  for (const auto& f : ExperimentInputs(a.experiment)) inputs.push_back(f);
  RefuseOverwrite(md, inputs);
  RefuseOverwrite(csv, inputs);
  if (!a.no_plot) {
    for (const std::string& f : tune::PlotFiles(a.out_dir, a.name, entries.size()))
      RefuseOverwrite(f, inputs);
  }

  // The plants of --plants are drawn before any run, so that a bad variation or fit section fails
  // before the first output is written.
  std::vector<PlantParams<double>> plants;
  tune::VariationOptions v;
  const std::string rpath = (dir / (a.name + "_robust.md")).string(),
                    rcsv = (dir / (a.name + "_robust.csv")).string();
  if (!a.plants.empty()) {
    RefuseOverwrite(rpath, inputs);
    RefuseOverwrite(rcsv, inputs);
    v.seed = a.plants_seed;
    if (!a.vary.empty()) {
      v.params_explicit = true;
      v.params.clear();
      v.params = SplitList(a.vary);
    }
    // The library options that --plants and --vary set, for errors (option_flags.h).
    constexpr OptionFlag kPlantsFlags[] = {{"scenarios.variation.samples", "--plants"},
                                           {"scenarios.variation.params", "--vary"},
                                           {"scenarios.variation", "--plants"}};
    v = NamingFlags(kPlantsFlags, [&] { return tune::ParseVariation(a.plants, v); });
    if (v.kind == tune::VariationKind::kNone)
      throw InputError("--plants: expected box:PERCENTxN or fit[:SCALE]xN");
    tune::ScenarioOptions check;
    check.variation = v;
    NamingFlags(kPlantsFlags, [&] { check.Validate(); });
    const nlohmann::json fit = plant.extra.contains("fit") ? plant.extra.at("fit") : nlohmann::json();
    plants = NamingFlags(kPlantsFlags,
                         [&] { return tune::SamplePlants(plant.params, v, v.samples, fit, a.plant); });
  }
  std::filesystem::create_directories(a.out_dir);
  const auto runs = tune::RunComparison(plant.params, model.params, entries, x, !a.no_plot, a.threads);
  std::string title = a.title;
  if (title.empty()) {
    title = "Comparison on " + a.plant + (a.model.empty() ? "" : " (controller model " + a.model + ")");
  }
  std::string table = tune::ComparisonMarkdown(runs, x, title);
  if (req.any()) table += tune::RequirementsMarkdown(runs, req, x);
  // A failure to write one output never drops another: all are tried, then reported.
  OutputWrites writes;
  writes.Write([&] { WriteFileAtomic(md, table); });
  writes.Write([&] { tune::WriteComparisonCsv(csv, runs); });
  // --quiet only silences progress: the results are always printed.
  std::printf("%s\n", table.c_str());
  std::string plot_note;
  if (!a.no_plot) {
    writes.Write([&] {
      const tune::PlotResult p = tune::PlotComparison(runs, x, a.out_dir, a.name, a.stride, title);
      plot_note = p.made ? "compare: wrote " + p.image + " (" + p.note + ")" : "compare: note: " + p.note;
    });
  }
  std::printf("compare: wrote %s and %s\n", md.c_str(), csv.c_str());
  if (!plot_note.empty()) std::printf("%s\n", plot_note.c_str());
  if (!a.plants.empty()) {
    const auto rows = tune::RunRobustness(plants, model.params, entries, x, a.threads);
    const std::string note = std::to_string(plants.size()) + " plants drawn from " + a.plants + " around " +
                             a.plant + " (seed " + std::to_string(a.plants_seed) +
                             "), the controllers' copies on " + (a.model.empty() ? a.plant : a.model) +
                             "; same experiment as above.";
    const std::string rmd = tune::RobustnessMarkdown(
        rows, "Robustness over " + std::to_string(plants.size()) + " plants (" + a.plants + ")", note);
    writes.Write([&] { WriteFileAtomic(rpath, rmd); });
    writes.Write([&] { tune::WriteRobustnessCsv(rcsv, rows); });
    std::printf("%s\ncompare: wrote %s and %s\n", rmd.c_str(), rpath.c_str(), rcsv.c_str());
  }
  writes.ThrowIfFailed();
  for (const auto& r : runs) {
    if (r.result.diverged) {
      std::fprintf(stderr, "compare: warning: %s diverged: %s\n", r.label.c_str(), r.result.message.c_str());
      SetExitCode(1);
    }
  }
}

}  // namespace

void AddCompareCommand(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  auto* cmd = app.add_subcommand("compare",
                                 "The paper's Table 3: run several gains files on the same plant and "
                                 "experiment, tabulate settling time, "
                                 "steady-state error, MAE, ITAE and max |u| (Markdown + CSV) and plot "
                                 "responses, errors, the PPC envelope "
                                 "and u with gnuplot");
  cmd->footer(
      "Writes DIR/NAME.md, DIR/NAME.csv and, with gnuplot, DIR/NAME.png (pngcairo or png terminal; else "
      ".svg) "
      "from DIR/NAME.gp and DIR/NAME_<i>.csv. Without gnuplot the plot is skipped with a note. Exit code 1 "
      "if a "
      "run diverged.\n"
      "Example: pneutune-tune compare --plant data/plants/paper-table2.json --gains ppc.json --gains "
      "pid.json "
      "--gains pdd2.json --out-dir cmp");
  cmd->add_option("--plant", a->plant, "Plant that is simulated (plant JSON)")
      ->required()
      ->type_name("P.json");
  cmd->add_option("--gains", a->gains, "Gains file (repeat for each controller)")
      ->required()
      ->type_name("G.json");
  cmd->add_option("--label", a->labels, "Row label for each --gains, in order (default: the controller)")
      ->type_name("TEXT");
  cmd->add_option("--model", a->model, "Plant the controllers' copies assume (default --plant)")
      ->type_name("M.json");
  AddExperimentOptions(cmd, a->experiment);
  cmd->add_option("--out-dir", a->out_dir, "Directory for the table, CSV and plot (default .)")
      ->type_name("DIR");
  cmd->add_option("--name", a->name, "File name stem of the outputs (default compare)")->type_name("NAME");
  cmd->add_option("--title", a->title, "Title of the table and the plot")->type_name("TEXT");
  cmd->add_option("--plot-stride", a->stride, "Plot every N-th sample (default 10)")->type_name("N");
  cmd->add_option("--threads", a->threads, "Threads (default 0 = all cores)")->type_name("N");
  cmd->add_option(
         "--plants", a->plants,
         "Also run every gain set on N plants drawn from box:PERCENTxN or fit[:SCALE]xN and tabulate "
         "robustness (envelope held, ITAE spread) in NAME_robust.md/.csv")
      ->type_name("VARIATION");
  cmd->add_option("--plants-seed", a->plants_seed, "Seed of the --plants sampler (default 101)")
      ->type_name("N");
  cmd->add_option("--vary", a->vary,
                  "Parameters varied by --plants (default sigma0,sigma2,Fc,Fs,vs,T_air,K_air)")
      ->type_name("LIST");
  cmd->add_option(
         "--require", a->require,
         "Mark each step-response requirement held or missed, e.g. settle=0.2,band=20um,overshoot=5% "
         "(as for optimize; the band also becomes the settling band of the table)")
      ->type_name("LIST");
  cmd->add_flag("--no-plot", a->no_plot, "Skip the plot");
  cmd->add_flag("--quiet", a->quiet, "No progress on stderr (the results are still printed)");
  cmd->callback([a] { RunCompare(*a); });
}

}  // namespace pneutune::app
