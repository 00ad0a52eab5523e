// SPDX-License-Identifier: MIT
#include "pneutune/tune/deploy_replay.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "pneutune/control/pdd2.h"
#include "pneutune/control/pi_d.h"
#include "pneutune/control/ppc_smc.h"

namespace pneutune::tune {

std::string_view FirmwarePrecisionName(FirmwarePrecision p) {
  return p == FirmwarePrecision::kFloat ? "float" : "double";
}

namespace {

// A non-zero finite value's shortest decimal form at most kMaxInferredDigits significant digits:
// its digit count and the decimal exponent of its first digit.
struct Digits {
  int count = 0, exponent = 0;
};

Digits DigitsOf(double v) {
  char buf[64];
  // Scientific with 14 digits after the point: d.dddddddddddddde±XX, then trailing zeros dropped.
  const auto res =
      std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific, kMaxInferredDigits - 1);
  const std::string_view s(buf, static_cast<std::size_t>(res.ptr - buf));
  const std::size_t e = s.find('e');
  std::string_view mantissa = s.substr(0, e);
  if (!mantissa.empty() && mantissa.front() == '-') mantissa.remove_prefix(1);
  int count = 0, last_nonzero = 0;
  for (char c : mantissa) {
    if (c < '0' || c > '9') continue;
    ++count;
    if (c != '0') last_nonzero = count;
  }
  Digits d;
  d.count = std::max(1, last_nonzero);
  d.exponent = std::atoi(std::string(s.substr(e + 1)).c_str());
  return d;
}

double Pow10(int n) { return std::pow(10.0, static_cast<double>(n)); }

}  // namespace

double PrintedResolution::At(double v) const {
  if (significant_digits == 0) return finest_place;
  if (!(std::isfinite(v) && v != 0.0)) return finest_place;
  const Digits d = DigitsOf(v);
  return std::max(finest_place, Pow10(d.exponent - significant_digits + 1));
}

PrintedResolution InferPrintedResolution(std::span<const double> values) {
  PrintedResolution res;
  int finest_exponent = std::numeric_limits<int>::max();
  for (double v : values) {
    if (!(std::isfinite(v) && v != 0.0)) continue;
    const Digits d = DigitsOf(v);
    res.significant_digits = std::max(res.significant_digits, d.count);
    finest_exponent = std::min(finest_exponent, d.exponent - d.count + 1);
  }
  if (res.significant_digits > 0) res.finest_place = Pow10(finest_exponent);
  return res;
}

namespace {

template <typename T, typename Ctrl>
ControllerReplay Run(const Ctrl& ctrl, const ReplayInputs& in) {
  ControllerReplay out;
  const std::size_t n = in.t.size();
  out.u.reserve(n);
  out.e_lo.reserve(n);
  out.e_hi.reserve(n);
  out.saturated.reserve(n);
  out.clamped.reserve(n);
  auto state = ctrl.Rest(T(in.y_rest));
  for (std::size_t k = 0; k < n; ++k) {
    const ControllerOutput<T> o =
        ctrl.Step(state, in.t[k], T(in.r[k]), T(in.rd[k]), T(in.rdd[k]), T(in.y[k]));
    const double u = static_cast<double>(o.u);
    if (!std::isfinite(u)) {
      out.ok = false;
      out.message = "the replayed controller's u is not finite at sample " + std::to_string(k);
      break;
    }
    out.u.push_back(u);
    out.e_lo.push_back(static_cast<double>(o.e_lo));
    out.e_hi.push_back(static_cast<double>(o.e_hi));
    out.saturated.push_back(o.saturated ? 1 : 0);
    out.clamped.push_back(o.clamped ? 1 : 0);
  }
  out.samples = out.u.size();
  return out;
}

template <typename T>
ControllerReplay RunAs(const ControllerSpec& spec, const PlantParams<double>& model_d, double dt,
                       double t_env, const ReplayInputs& in) {
  const PlantParams<T> model = CastParams<T>(model_d);
  switch (spec.kind()) {
    case ControllerKind::kPpcSmc:
      return Run<T>(PpcSmc<T>(std::get<PpcSmcGains>(spec.gains), model, dt, t_env), in);
    case ControllerKind::kPiD:
      return Run<T>(PiD<T>(std::get<PiDGains>(spec.gains), model, dt), in);
    case ControllerKind::kPdD2:
      return Run<T>(PdD2<T>(std::get<PdD2Gains>(spec.gains), model, dt), in);
  }
  ControllerReplay bad;
  bad.ok = false;
  bad.message = "unknown controller";
  return bad;
}

}  // namespace

ControllerReplay ReplayController(const ControllerSpec& spec, const PlantParams<double>& model, double dt,
                                  double t_envelope, const ReplayInputs& in, FirmwarePrecision precision) {
  const std::size_t n = in.t.size();
  if (n == 0 || in.r.size() != n || in.rd.size() != n || in.rdd.size() != n || in.y.size() != n) {
    ControllerReplay bad;
    bad.ok = false;
    bad.message = "replay inputs of different lengths";
    return bad;
  }
  return precision == FirmwarePrecision::kFloat ? RunAs<float>(spec, model, dt, t_envelope, in)
                                                : RunAs<double>(spec, model, dt, t_envelope, in);
}

double FloatBound(const ControllerReplay& as_double, const ControllerReplay& as_float) {
  const std::size_t n = std::min(as_double.samples, as_float.samples);
  double max_diff = 0.0, max_u = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    max_diff = std::max(max_diff, std::abs(as_float.u[k] - as_double.u[k]));
    max_u = std::max(max_u, std::abs(as_double.u[k]));
  }
  return kFloatSafetyFactor * max_diff + std::ldexp(max_u, -24);
}

double UTolerance::At(double u_logged) const {
  const double printed_v = 0.5 * printed.At(u_logged / u_scale) * std::abs(u_scale);
  return printed_v + 0.5 * quantization + float_bound +
         4.0 * std::numeric_limits<double>::epsilon() * std::abs(u_logged);
}

UComparison CompareU(std::span<const double> t, std::span<const double> u_logged,
                     const ControllerReplay& replay, const UTolerance& tol) {
  UComparison c;
  const std::size_t n = std::min(u_logged.size(), t.size());
  c.tolerance_min = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < n; ++k) {
    const double tk = tol.At(u_logged[k]);
    c.tolerance_min = std::min(c.tolerance_min, tk);
    c.tolerance_max = std::max(c.tolerance_max, tk);
    if (k >= replay.samples) {
      if (!c.differs) {
        c.differs = true;
        c.replay_stopped = true;
        c.first_index = k;
        c.first_t = t[k];
        c.first_tolerance = tk;
        c.first_u_logged = u_logged[k];
      }
      continue;
    }
    ++c.samples;
    const double du = std::abs(replay.u[k] - u_logged[k]);
    if (du > c.max_abs_du) {
      c.max_abs_du = du;
      c.max_index = k;
    }
    if (du > tk && !c.differs) {
      c.differs = true;
      c.first_index = k;
      c.first_t = t[k];
      c.first_abs_du = du;
      c.first_tolerance = tk;
      c.first_u_logged = u_logged[k];
      c.first_u_replayed = replay.u[k];
    }
  }
  if (n == 0) c.tolerance_min = 0.0;
  return c;
}

}  // namespace pneutune::tune
