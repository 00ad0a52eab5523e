// SPDX-License-Identifier: MIT
#pragma once
// The logs given to a fit: how they are named in messages, what makes one unusable, and the
// order in which the fit takes them.

#include <cstddef>
#include <string>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/io/log_csv.h"

namespace pneutune {

/// The log's path, or "log #i+1" for a log without one (`i`: its position in the caller's list).
std::string LogName(const LogData& log, std::size_t i);

/// Throws InputError naming the log when it cannot be fitted: columns of different lengths, too
/// short, non-finite samples, time not increasing, u constant, or y never moving.
void CheckLog(const LogData& log, std::size_t i, const FitOptions& opt);

/// Throws InputError naming --decimate and the logs when the decimation leaves no more y
/// residuals than the fit has unknowns (free parameters and initial states). After CheckLog.
void CheckDecimation(const std::vector<LogData>& logs, const FitOptions& opt);

/// Indices of `logs` sorted by contents (fingerprint, then length, then the caller's order for
/// identical logs, which are interchangeable). A problem built over the logs in this order does
/// the same floating-point operations whatever the order of the --log flags, and so gives the
/// same estimate to the last bit.
std::vector<std::size_t> CanonicalOrder(const std::vector<LogData>& logs);

}  // namespace pneutune
