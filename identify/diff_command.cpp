// SPDX-License-Identifier: MIT
// `pneutune-identify diff`: two plant files side by side (e.g. fitted vs the true lab stage),
// with the relative difference and, where the first file has a fit section, its standard error.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "commands.h"
#include "pneutune/io/fit_uncertainty.h"
#include "pneutune/io/params_json.h"

namespace pneutune::app {

void AddDiffCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("diff", "Compare two plant files parameter by parameter (e.g. fitted vs reference)");
  static std::string a, b;
  static bool all = false;
  cmd->add_option("--plant", a, "Plant file (e.g. the fitted one)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--reference", b, "Reference plant file (e.g. the true lab stage)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--all", all, "List every parameter, not only those that differ or were fitted");
  cmd->footer(
      "Example: pneutune-identify diff --plant out/plant-fitted.json --reference "
      "data/plants/lab-stage-true.json");
  cmd->callback([] {
    const PlantFile pa = ReadPlantFile(a);
    const PlantFile pb = ReadPlantFile(b);
    const FitUncertainty u =
        ReadFitUncertainty(pa.extra.contains("fit") ? pa.extra.at("fit") : nlohmann::json(), a, false);
    std::printf("  %-8s %-8s %14s %14s %9s %12s\n", "group", "key", "plant", "reference", "diff %",
                "std. error");
    for (std::size_t i = 0; i < kNumPlantParams; ++i) {
      const auto& name = kPlantParamNames[i];
      const double x = PlantParamRef(pa.params, i), r = PlantParamRef(pb.params, i);
      const std::string key(name.key);
      const auto entry = std::find_if(u.standard_errors.begin(), u.standard_errors.end(),
                                      [&](const auto& e) { return e.first == key; });
      const bool fitted = entry != u.standard_errors.end();
      if (!all && x == r && !fitted) continue;
      char diff[32] = "-";
      if (r != 0.0) std::snprintf(diff, sizeof diff, "%+.2f", 100.0 * (x - r) / std::abs(r));
      char err[32] = "";
      if (fitted && entry->second) std::snprintf(err, sizeof err, "%.3g", *entry->second);
      std::printf("  %-8s %-8s %14.6g %14.6g %9s %12s\n", std::string(name.group).c_str(), key.c_str(), x, r,
                  diff, err);
    }
  });
}

}  // namespace pneutune::app
