// SPDX-License-Identifier: MIT
#pragma once
// The flags that say how a log file is written (columns, units, separator, comment lines, stage
// travel), shared by every command that reads logs, and the one function that reads and checks
// them before any work starts.

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pneutune/io/log_csv.h"
#include "pneutune/model/plant_params.h"

namespace pneutune::app {

struct LogReadArgs {
  std::string columns, units, separator = "auto", comment = "#";
  double travel = LogLimits{}.max_y_range;  ///< [m]
};

/// Registers --columns, --units, --separator, --comment and --travel on `cmd`.
void AddLogReadOptions(CLI::App* cmd, LogReadArgs& a);

/// Reads every log with the flags' format and checks it is plausible for a stage driven through
/// `plant`'s DAC (sample rate, duration, y span ≤ --travel, |u| ≤ 10 × the DAC limit): a log in
/// ms, mm or mV is refused with the --units flag that reads it. Throws InputError.
std::vector<LogData> ReadLogs(const std::vector<std::string>& paths, const LogReadArgs& a,
                              const PlantParams<double>& plant);

/// How a log was read, for provenance: {"units": "t=ms,u=V,y=mm,r=mm,p=Pa", "separator": ";",
/// "comment": "#", "comment_lines": 2, "columns": {...}}.
nlohmann::json LogFormatJson(const LogData& log, const LogReadArgs& a);

}  // namespace pneutune::app
