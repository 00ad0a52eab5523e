// SPDX-License-Identifier: MIT
#include "pneutune/app/log_options.h"

#include <algorithm>
#include <cmath>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune::app {

void AddLogReadOptions(CLI::App* cmd, LogReadArgs& a) {
  cmd->add_option("--columns", a.columns,
                  "Header names of the log's columns when they differ from t,u,y,r,p, as logical=header "
                  "pairs, e.g. t=t_s,u=vir_V,y=qm_m")
      ->type_name("MAP");
  cmd->add_option("--units", a.units,
                  "Units of the log's columns (default SI: t=s,u=V,y=m), e.g. t=ms,y=mm,u=mV; t: s, ms, us; "
                  "y and r: m, mm, um; u: V, mV; p: Pa, kPa, MPa, bar. Values are converted to SI on reading")
      ->type_name("UNITS");
  cmd->add_option("--separator", a.separator,
                  "Field separator of the log: ',', ';', tab or auto (the one the header row uses)")
      ->capture_default_str()
      ->type_name("SEP");
  cmd->add_option("--comment", a.comment,
                  "Lines starting with this character are comments (skipped, before the header and "
                  "between rows); none for no comments")
      ->capture_default_str()
      ->type_name("CHAR");
  cmd->add_option("--travel", a.travel,
                  "Stage travel [m]: a log whose y spans more is refused as probably not in metres "
                  "(see --units)")
      ->capture_default_str()
      ->type_name("M");
}

std::vector<LogData> ReadLogs(const std::vector<std::string>& paths, const LogReadArgs& a,
                              const PlantParams<double>& plant) {
  if (!std::isfinite(a.travel) || !(a.travel > 0.0)) {
    throw InputError("--travel: expected a number > 0 [m], got " + FormatDouble(a.travel));
  }
  const ColumnMap columns = ColumnMap::Parse(a.columns);
  LogFormat format;
  format.units = LogUnits::Parse(a.units);
  format.separator = LogFormat::ParseSeparator(a.separator);
  format.comment = LogFormat::ParseComment(a.comment);
  LogLimits limits;
  limits.max_y_range = a.travel;
  // A command beyond 10 × the DAC range is no voltage this stage was driven with (a log in mV).
  limits.max_abs_u = 10.0 * std::max(std::abs(plant.valve.u_min), std::abs(plant.valve.u_max));
  // At rest the command sits at the valve's null, u = −u_bias, a few % of the DAC range from 0.
  limits.u_rest_max = 0.2 * std::max(std::abs(plant.valve.u_min), std::abs(plant.valve.u_max));
  std::vector<LogData> logs;
  logs.reserve(paths.size());
  std::vector<LogProblem> problems;  // of every log, so that one run reports them all
  for (const auto& path : paths) {
    logs.push_back(ReadLogCsv(path, columns, 3, format));
    for (LogProblem& p : LogPlausibilityProblems(logs.back(), limits)) problems.push_back(std::move(p));
  }
  if (!problems.empty()) throw InputError(LogProblemsText(problems));
  return logs;
}

nlohmann::json LogFormatJson(const LogData& log, const LogReadArgs& a) {
  nlohmann::json j;
  j["units"] = log.format.units.Spec();
  j["separator"] = SeparatorName(log.format.separator);
  j["comment"] = log.format.comment ? std::string(1, log.format.comment) : std::string("none");
  j["comment_lines"] = log.comment_lines;
  j["columns"] = a.columns.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.columns);
  j["samples"] = log.size();
  j["median_dt_s"] = log.median_dt;
  return j;
}

}  // namespace pneutune::app
