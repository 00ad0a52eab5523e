// SPDX-License-Identifier: MIT
#include "pneutune/identify/fit_logs.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

namespace pneutune {
namespace {

constexpr std::size_t kMinSamples = 100;

/// FNV-1a over the bytes of t, u and y: a fingerprint of a log's contents.
std::uint64_t Fingerprint(const LogData& log) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const std::vector<double>& v) {
    for (double x : v) {
      unsigned char b[sizeof(double)];
      std::memcpy(b, &x, sizeof b);
      for (unsigned char c : b) h = (h ^ c) * 1099511628211ull;
    }
  };
  mix(log.t);
  mix(log.u);
  mix(log.y);
  return h;
}

}  // namespace

std::string LogName(const LogData& log, std::size_t i) {
  return log.path.empty() ? "log #" + std::to_string(i + 1) : log.path;
}

void CheckLog(const LogData& log, std::size_t i, const FitOptions& opt) {
  const std::string name = LogName(log, i);
  const std::size_t n = log.t.size();
  if (log.u.size() != n || log.y.size() != n) {
    throw InputError(name + ": columns t, u, y have different lengths (" + std::to_string(n) + ", " +
                     std::to_string(log.u.size()) + ", " + std::to_string(log.y.size()) + ")");
  }
  if (n < kMinSamples) {
    throw InputError(name + ": too short: " + std::to_string(n) + " samples" +
                     (n > 1 ? " (" + FormatDouble(log.t.back() - log.t.front()) + " s)" : std::string()) +
                     "; a fit needs at least " + std::to_string(kMinSamples) + " samples");
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(log.t[k]) || !std::isfinite(log.u[k]) || !std::isfinite(log.y[k])) {
      throw InputError(name + ": sample " + std::to_string(k) + " is not finite");
    }
    if (k > 0 && !(log.t[k] > log.t[k - 1])) {
      throw InputError(name + ": time is not strictly increasing at sample " + std::to_string(k));
    }
  }
  const auto [umin, umax] = std::minmax_element(log.u.begin(), log.u.end());
  if (*umax - *umin <= 1e-12 * (1.0 + std::abs(*umax))) {
    throw InputError(name + ": no excitation: u is constant (" + FormatDouble(*umin) + " V) over all " +
                     std::to_string(n) + " samples; a fit needs a log in which the command changes");
  }
  const auto [ymin, ymax] = std::minmax_element(log.y.begin(), log.y.end());
  if (*ymax - *ymin <= 10.0 * opt.y_scale) {
    throw InputError(name + ": the stage does not move: y spans only " + FormatDouble(*ymax - *ymin) +
                     " m (<= 10·y_scale = " + FormatDouble(10.0 * opt.y_scale) + " m); nothing to fit");
  }
}

void CheckDecimation(const std::vector<LogData>& logs, const FitOptions& opt) {
  // The y residuals MakeSegmentData takes: every sample k with k % decimation == 0, and the last.
  // The inverse model takes fewer (it drops filter edges, and its own spacing may be wider), and
  // checks its count itself; this bound already refuses a --decimate that leaves nearly nothing.
  const std::size_t dec = static_cast<std::size_t>(opt.decimation);
  std::size_t residuals = 0;
  std::string per_log;
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const std::size_t last = logs[i].size() - 1;
    const std::size_t r = last / dec + 1 + (last % dec != 0 ? 1 : 0);
    residuals += r;
    per_log += (per_log.empty() ? "" : ", ") + LogName(logs[i], i) + " (" + std::to_string(logs[i].size()) +
               " samples: " + std::to_string(r) + ")";
  }
  // The residuals must outnumber what they determine, the free parameters and each log's initial
  // state (at most y0, v0, p0; later segment starts come with as many continuity residuals), so
  // that at least one degree of freedom is left for the residual variance behind every standard
  // error. With none, the fit interpolates: cost 0, σ̂ = 0, and nothing determined.
  const std::size_t unknowns = opt.CanonicalFree().size() +
                               static_cast<std::size_t>(StartBlockSize(SegmentStart::kMoving)) * logs.size();
  if (residuals > unknowns) return;
  throw InputError("--decimate " + std::to_string(opt.decimation) + ": leaves " + std::to_string(residuals) +
                   " y residual(s) in " + per_log + ", not more than the " + std::to_string(unknowns) +
                   " unknowns they must determine (" + std::to_string(opt.CanonicalFree().size()) +
                   " free parameters + up to " + std::to_string(StartBlockSize(SegmentStart::kMoving)) +
                   " initial-state values per log); a fit needs more residuals than unknowns: a smaller "
                   "--decimate, or longer logs");
}

std::vector<std::size_t> CanonicalOrder(const std::vector<LogData>& logs) {
  std::vector<std::uint64_t> key(logs.size());
  for (std::size_t i = 0; i < logs.size(); ++i) key[i] = Fingerprint(logs[i]);
  std::vector<std::size_t> order(logs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (key[a] != key[b]) return key[a] < key[b];
    return logs[a].size() < logs[b].size();
  });
  return order;
}

}  // namespace pneutune
