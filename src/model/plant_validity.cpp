// SPDX-License-Identifier: MIT
#include "pneutune/model/plant_validity.h"

#include <algorithm>
#include <charconv>
#include <cmath>

namespace pneutune {

namespace {

// Shortest round-trip decimal, as the files print numbers (model depends on nothing).
std::string Shortest(double x) {
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, x).ptr);
}

// Collects the first problem; later checks are skipped once one is found.
class FirstProblem {
 public:
  void Finite(const char* key, double x) {
    if (!std::isfinite(x)) Fail(key, "a finite number", x);
  }
  void Positive(const char* key, double x) {
    Finite(key, x);
    if (!(x > 0.0)) Fail(key, "a number > 0", x);
  }
  void NonNegative(const char* key, double x) {
    Finite(key, x);
    if (!(x >= 0.0)) Fail(key, "a number >= 0", x);
  }
  void Fail(const char* key, std::string expected, double got) {
    if (problem_.ok()) problem_ = {key, std::move(expected), got};
  }
  PlantProblem Result() const { return problem_; }

 private:
  PlantProblem problem_;
};

}  // namespace

PlantProblem CheckPlant(const PlantParams<double>& p) {
  FirstProblem c;
  const auto& st = p.stage;
  c.Positive("stage.m", st.m);
  c.Positive("stage.S_d", st.S_d);
  c.NonNegative("stage.k", st.k);

  const auto& va = p.valve;
  c.NonNegative("valve.T_air", va.T_air);
  c.Positive("valve.K_air", va.K_air);
  c.Finite("valve.u_bias", va.u_bias);
  c.Finite("valve.u_min", va.u_min);
  c.Finite("valve.u_max", va.u_max);
  if (!(va.u_max > va.u_min))
    c.Fail("valve.u_max", "a number > u_min (" + Shortest(va.u_min) + ")", va.u_max);
  // Plausibility. The valve's null (u_eff = clip(u) + u_bias = 0) is at u = −u_bias, a command
  // the DAC must be able to give: a valve it cannot hold at null is not a servo valve, and an
  // offset beyond the DAC range is a unit slip (mV for V) rather than a null offset.
  if (!(-va.u_bias >= va.u_min && -va.u_bias <= va.u_max)) {
    c.Fail("valve.u_bias",
           "a number in [-u_max, -u_min] = [" + Shortest(-va.u_max) + ", " + Shortest(-va.u_min) +
               "] V (the valve's null, u = -u_bias, must be a command the DAC can give)",
           va.u_bias);
  }
  // The steady pressure at a full command, K_air·max|u_eff|, is a pressure difference across the
  // piston and so cannot exceed the supply pressure. Pneumatic supplies stay below about 1.6 MPa
  // (16 bar); kMaxPressureSpan is ten times that, to leave room for a fit that absorbs an error
  // of the piston area S_d into K_air, while 1e300 (or a unit slip, Pa/mV) is still refused.
  const double u_eff_max = std::max(std::abs(va.u_min + va.u_bias), std::abs(va.u_max + va.u_bias));
  if (std::isfinite(va.K_air) && !(va.K_air * u_eff_max <= kMaxPressureSpan)) {
    c.Fail("valve.K_air",
           "a number <= " + Shortest(kMaxPressureSpan / u_eff_max) + " Pa/V (K_air·" + Shortest(u_eff_max) +
               " V at the full command must stay within " + Shortest(kMaxPressureSpan) +
               " Pa, 10 times a pneumatic supply pressure)",
           va.K_air);
  }

  const auto& fr = p.friction;
  c.Positive("friction.sigma0", fr.sigma0);
  c.NonNegative("friction.sigma1", fr.sigma1);
  c.NonNegative("friction.sigma2", fr.sigma2);
  c.NonNegative("friction.Fc", fr.Fc);
  c.Positive("friction.Fs", fr.Fs);
  // g(v, h) = Fc + ((1 − h)Fs − Fc)·exp(...) and K_f = (1 − Fc/Fs)·vb^(−2/3) need Fs >= Fc (eq. 13).
  if (!(fr.Fs >= fr.Fc)) c.Fail("friction.Fs", "a number >= Fc (" + Shortest(fr.Fc) + ")", fr.Fs);
  c.Positive("friction.vs", fr.vs);
  c.Positive("friction.n", fr.n);
  c.Positive("friction.vb", fr.vb);
  c.NonNegative("friction.T", fr.T_inertia);
  c.Positive("friction.tau_hp", fr.tau_hp);
  c.Positive("friction.tau_hn", fr.tau_hn);
  c.Positive("friction.tau_h0", fr.tau_h0);
  c.Positive("friction.v_zero", fr.v_zero);
  return c.Result();
}

}  // namespace pneutune
