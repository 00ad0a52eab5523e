// SPDX-License-Identifier: MIT
#include "pneutune/identify/log_condition.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace pneutune {

LogCondition AssessLog(const LogData& log) {
  LogCondition c;
  const std::size_t n = log.y.size();
  if (n < 3 || log.t.size() != n) return c;
  std::vector<double> d(n - 2);
  double sum2 = 0.0;
  for (std::size_t k = 1; k + 1 < n; ++k) {
    d[k - 1] = std::abs(log.y[k + 1] - 2.0 * log.y[k] + log.y[k - 1]);
    sum2 += d[k - 1] * d[k - 1];
  }
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  const double med = d[d.size() / 2];
  // 0.6745: the median of |N(0, 1)|.
  c.noise_floor =
      med > 0.0 ? med / (0.6745 * std::sqrt(6.0)) : std::sqrt(sum2 / static_cast<double>(d.size()) / 6.0);

  // Start window: kStartWindow seconds, at least kStartWindowSamples samples.
  std::size_t w = kStartWindowSamples;
  while (w < n && log.t[w - 1] - log.t[0] < kStartWindow) ++w;
  w = std::min(w, n);
  double tm = 0.0, ym = 0.0;
  for (std::size_t k = 0; k < w; ++k) {
    tm += log.t[k];
    ym += log.y[k];
  }
  tm /= static_cast<double>(w);
  ym /= static_cast<double>(w);
  double stt = 0.0, sty = 0.0;
  for (std::size_t k = 0; k < w; ++k) {
    stt += (log.t[k] - tm) * (log.t[k] - tm);
    sty += (log.t[k] - tm) * (log.y[k] - ym);
  }
  c.start_window = log.t[w - 1] - log.t[0];
  c.start_position = log.y[0];
  if (!(stt > 0.0)) return c;
  c.start_velocity = sty / stt;
  c.start_velocity_se = c.noise_floor / std::sqrt(stt);
  const double av = std::abs(c.start_velocity);
  c.starts_at_rest = !(av > kStartSlopeSigmas * c.start_velocity_se && av > kStartSlopeFloor);
  c.start_position = c.starts_at_rest ? ym : ym + c.start_velocity * (log.t[0] - tm);
  return c;
}

std::string DescribeStart(const LogCondition& c) {
  if (c.starts_at_rest) return "at rest";
  std::ostringstream os;
  os.precision(3);
  os << "in motion at " << c.start_velocity << " m/s";
  if (c.start_velocity_se > 0.0)
    os << " (" << std::abs(c.start_velocity) / c.start_velocity_se << " standard errors)";
  return os.str();
}

}  // namespace pneutune
