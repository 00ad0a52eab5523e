// SPDX-License-Identifier: MIT
#include "pneutune/control/gains.h"

#include <charconv>
#include <cmath>
#include <numbers>

namespace pneutune {

double PpcSmcGains::HdRadPerS() const { return h_d_unit == "Hz" ? 2.0 * std::numbers::pi * h_d : h_d; }

std::string_view ControllerKindName(ControllerKind k) {
  switch (k) {
    case ControllerKind::kPpcSmc:
      return "ppc-smc";
    case ControllerKind::kPiD:
      return "pi-d";
    case ControllerKind::kPdD2:
      return "pdd2";
  }
  return "?";
}

namespace {

GainsProblem Bad(const char* key, const std::string& expected, double got) {
  return {key, expected, got, ""};
}

bool Finite(double x) { return std::isfinite(x); }

// Shortest round-trip decimal, as the files print numbers (control does not depend on io).
std::string Shortest(double x) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, x).ptr);
}

GainsProblem Check(const PpcSmcGains& g) {
  if (!(Finite(g.K) && g.K > 0.0)) return Bad("K", "a number > 0", g.K);
  if (!(Finite(g.g_d) && g.g_d > 0.0)) return Bad("g_d", "a number > 0", g.g_d);
  if (!(Finite(g.g_s) && g.g_s > 0.0)) return Bad("g_s", "a number > 0", g.g_s);
  // f(t) = g_d(1 − e^(−t/T_LPF)) must exceed g_s for the law to start (eq. 35: 0 < g_s < f(t)).
  if (!(g.g_s < g.g_d)) return Bad("g_s", "a number < g_d (" + Shortest(g.g_d) + ")", g.g_s);
  if (!(Finite(g.T_LPF) && g.T_LPF > 0.0)) return Bad("T_LPF", "a number > 0", g.T_LPF);
  if (!(Finite(g.p_inf) && g.p_inf > 0.0)) return Bad("p_inf", "a number > 0", g.p_inf);
  if (!(Finite(g.p0) && g.p0 > g.p_inf))
    return Bad("p0", "a number > p_inf (" + Shortest(g.p_inf) + ")", g.p0);
  if (!(Finite(g.lambda) && g.lambda > 0.0)) return Bad("lambda", "a number > 0", g.lambda);
  if (!(Finite(g.sigma_L) && g.sigma_L > 0.0 && g.sigma_L <= 1.0))
    return Bad("sigma_L", "a number in (0, 1]", g.sigma_L);
  if (!(Finite(g.sigma_R) && g.sigma_R > 0.0 && g.sigma_R <= 1.0))
    return Bad("sigma_R", "a number in (0, 1]", g.sigma_R);
  if (!(Finite(g.rdd_max) && g.rdd_max >= 0.0)) return Bad("rdd_max", "a number >= 0", g.rdd_max);
  if (!(Finite(g.f_s) && g.f_s >= 0.0)) return Bad("f_s", "a number >= 0", g.f_s);
  if (!(Finite(g.b0) && g.b0 > 0.0)) return Bad("b0", "a number > 0", g.b0);
  if (!(Finite(g.h_d) && g.h_d > 0.0)) return Bad("h_d", "a number > 0", g.h_d);
  if (g.accel_unit != "m/s^2" && g.accel_unit != "mm/s^2") {
    return {"accel_unit", "\"m/s^2\" or \"mm/s^2\"", 0.0, "\"" + g.accel_unit + "\""};
  }
  if (g.h_d_unit != "rad/s" && g.h_d_unit != "Hz")
    return {"h_d_unit", "\"rad/s\" or \"Hz\"", 0.0, "\"" + g.h_d_unit + "\""};
  // 2π·h_d overflows for h_d in Hz near DBL_MAX (fuzz finding): the law would run on inf.
  if (!Finite(g.HdRadPerS())) return Bad("h_d", "a number whose value in rad/s is finite", g.h_d);
  return {};
}

GainsProblem Check(const PiDGains& g) {
  if (!(Finite(g.Kp) && g.Kp >= 0.0)) return Bad("Kp", "a number >= 0", g.Kp);
  if (!(Finite(g.Ki) && g.Ki >= 0.0)) return Bad("Ki", "a number >= 0", g.Ki);
  if (!(Finite(g.Kd) && g.Kd >= 0.0)) return Bad("Kd", "a number >= 0", g.Kd);
  if (!(g.Kp > 0.0 || g.Ki > 0.0))
    return Bad("Kp", "Kp > 0 or Ki > 0 (no position feedback otherwise)", g.Kp);
  if (!(Finite(g.g_d) && g.g_d > 0.0)) return Bad("g_d", "a number > 0", g.g_d);
  if (!(Finite(g.f_s) && g.f_s >= 0.0)) return Bad("f_s", "a number >= 0", g.f_s);
  if (!(Finite(g.T_LPF) && g.T_LPF >= 0.0)) return Bad("T_LPF", "a number >= 0 (0 = unfiltered)", g.T_LPF);
  if (!(Finite(g.h_d) && g.h_d > 0.0)) return Bad("h_d", "a number > 0", g.h_d);
  return {};
}

GainsProblem Check(const PdD2Gains& g) {
  if (!(Finite(g.Kp) && g.Kp > 0.0)) return Bad("Kp", "a number > 0", g.Kp);
  if (!(Finite(g.Kd) && g.Kd >= 0.0)) return Bad("Kd", "a number >= 0", g.Kd);
  if (!(Finite(g.Kdd) && g.Kdd >= 0.0)) return Bad("Kdd", "a number >= 0", g.Kdd);
  if (!(Finite(g.h_d) && g.h_d > 0.0)) return Bad("h_d", "a number > 0", g.h_d);
  return {};
}

}  // namespace

GainsProblem CheckGains(const ControllerSpec& spec) {
  return std::visit([](const auto& g) { return Check(g); }, spec.gains);
}

}  // namespace pneutune
