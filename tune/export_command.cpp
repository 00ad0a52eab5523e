// `pneutune-tune export`: a gains file → a C99 header for the DSP firmware (and optionally a
// normalized JSON copy), with the provenance of the source file.

#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/export_header.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/params_json.h"
#include "pneutune/io/sha256.h"
#include "pneutune/version.h"

namespace pneutune::app {
namespace {

struct ExportArgs {
  std::string gains, header, json, plant, prefix = "PNEUTUNE_", guard;
  bool quiet = false;
};

void RunExport(const ExportArgs& a) {
  if (a.header.empty() && a.json.empty())
    throw InputError("export: nothing to write (give --header and/or --json)");
  std::vector<std::string> inputs = {a.gains};
  if (!a.plant.empty()) inputs.push_back(a.plant);
  if (!a.header.empty()) RefuseOverwrite(a.header, inputs);
  if (!a.json.empty()) RefuseOverwrite(a.json, inputs);
  if (!a.header.empty() && a.header == a.json)
    throw InputError("--json: must differ from --header (" + a.header + ")");

  const GainsFile gains = ReadGainsFile(a.gains);
  ExportProvenance prov;
  prov.source = a.gains;
  prov.source_sha256 = Sha256File(a.gains);
  prov.date_utc = UtcDateNow();
  prov.tool_version = std::string("pneutune-tune ") + kVersion;
  PlantFile plant;
  if (!a.plant.empty()) {
    plant = ReadPlantFile(a.plant);
    prov.model = a.plant;
    prov.model_sha256 = Sha256File(a.plant);
  }
  ExportOptions opt;
  opt.prefix = a.prefix;
  opt.guard = a.guard;
  const PlantParams<double>* model = a.plant.empty() ? nullptr : &plant.params;
  const std::string header = MakeGainsHeader(gains.spec, prov, opt, model);

  if (!a.json.empty()) {
    nlohmann::json extra = gains.extra;
    nlohmann::json e = nlohmann::json::object();
    e["source"] = prov.source;
    e["source_sha256"] = prov.source_sha256;
    if (model != nullptr) {
      e["model"] = prov.model;
      e["model_sha256"] = prov.model_sha256;
    }
    e["date_utc"] = prov.date_utc;
    e["tool_version"] = prov.tool_version;
    nlohmann::json constants = nlohmann::json::object();
    for (const auto& c : ExportedConstants(gains.spec, model, opt)) constants[c.macro] = c.value;
    e["header_constants"] = constants;
    if (!a.header.empty()) e["header"] = a.header;
    extra["export"] = e;
    WriteGainsFile(a.json, gains.spec, extra);
  }
  if (!a.header.empty()) WriteFileAtomic(a.header, header);
  if (!a.quiet) {
    std::printf("export: %s gains from %s (SHA-256 %s)\n", std::string(gains.spec.name()).c_str(),
                a.gains.c_str(), prov.source_sha256.c_str());
    if (!a.header.empty()) {
      std::printf("export: wrote %s (%zu constants, guard %s)\n", a.header.c_str(),
                  ExportedConstants(gains.spec, model, opt).size(),
                  (a.guard.empty() ? a.prefix + "GAINS_H" : a.guard).c_str());
    }
    if (!a.json.empty()) std::printf("export: wrote %s\n", a.json.c_str());
  }
}

}  // namespace

void AddExportCommand(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  auto* cmd = app.add_subcommand(
      "export",
      "Export a gains file as a C99 header for the DSP firmware (and optionally as normalized JSON)");
  cmd->footer(
      "The header has an include guard, one #define per gain (unit and paper symbol in a comment) and the "
      "provenance (source file, SHA-256, date, tool version). Values are exported as the controller uses "
      "them "
      "(h_d in rad/s, accelerations in m/s^2). SOURCE_DATE_EPOCH fixes the date for reproducible output.\n"
      "Example: pneutune-tune export --gains data/gains/default-ppc-smc.json --header gains.h --json "
      "gains.json");
  cmd->add_option("--gains", args->gains, "Gains file to export")->required()->type_name("G.json");
  cmd->add_option("--header", args->header, "C header to write")->type_name("gains.h");
  cmd->add_option(
         "--json", args->json,
         "Also write the gains as JSON, with an \"export\" section (provenance and the header's constants)")
      ->type_name("out.json");
  cmd->add_option(
         "--plant", args->plant,
         "Also export the model constants the controller's copy needs (plant JSON), as <prefix>MODEL_*")
      ->type_name("P.json");
  cmd->add_option("--prefix", args->prefix, "Prefix of every macro (default PNEUTUNE_)")->type_name("PREFIX");
  cmd->add_option("--guard", args->guard, "Include guard (default <prefix>GAINS_H)")->type_name("NAME");
  cmd->add_flag("--quiet", args->quiet, "Print nothing");
  cmd->callback([args] { RunExport(*args); });
}

}  // namespace pneutune::app
