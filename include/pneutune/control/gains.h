// SPDX-License-Identifier: MIT
#pragma once
// Gains of the three position controllers (paper §4, Table 2): PPC-SMC on the filtered right coprime
// factorization (the paper's method), and the paper's two baselines PI-D (Aoki et al., unfiltered
// coprime factorization) and PDD2 (Ishii et al., linear mass-spring-damper design).
// Plain structs of doubles; SI units unless a field says otherwise.

#include <array>
#include <string>
#include <string_view>
#include <variant>

namespace pneutune {

/// PPC-SMC outer loop + filtered coprime inner loop (paper §4). Defaults: Table 2 read in SI
/// units, except b0 = 20 (the printed 0.6 ends in a limit cycle in SI; see
/// data/gains/README.md). PaperTable2() gives the printed values with their mm/s² reading.
struct PpcSmcGains {
  double K = 20.0;       ///< slope of the switching surface s = ė̃ + K·ẽ, K [1/s] (eq. 24)
  double g_s = 99.0;     ///< lower bound of f(t) used by the law, g_s [1/s²]; 0 < g_s < g_d (eq. 35)
  double g_d = 100.0;    ///< unimodular M(w) = w/g_d, g_d [1/s²] (eq. 17)
  double T_LPF = 0.01;   ///< time constant of the filter Q, T_LPF [s] (eq. 14)
  double p0 = 0.02;      ///< initial envelope width p0 [m] (eq. 5)
  double p_inf = 0.01;   ///< final envelope width p∞ [m]
  double lambda = 1.0;   ///< envelope decay rate λ [1/s]
  double sigma_L = 0.6;  ///< lower envelope fraction σ_L [-]: −σ_L·p < e
  double sigma_R = 0.6;  ///< upper envelope fraction σ_R [-]: e < σ_R·p
  double rdd_max = 5.0;  ///< bound on |r̈|, r̈_max (the paper's r̈~) [accel_unit]
  double f_s = 218.0;    ///< damping of the nominal mass-spring-damper f_s [N·s/m] (eq. 15)
  double b0 = 20.0;      ///< boundary-layer width of sat(s/b0) [1/s, the unit of s]
  double h_d = 100.0;    ///< cut-off of the pseudo-differentiator h_d·s/(s + h_d) [h_d_unit]

  /// Reading of the paper's printed units (docs/architecture.md, "The b0 / h_d reading"). "m/s^2": rdd_max
  /// and the "+1" reaching term of eq. (40) are in m/s² (SI). "mm/s^2": both are in mm/s² (a DSP working in
  /// mm).
  std::string accel_unit = "m/s^2";
  /// "rad/s" or "Hz" (h_d = 100 Hz is 628 rad/s).
  std::string h_d_unit = "rad/s";
  /// Keep the controller's model copy consistent with the clipped u (saturation breaks P = N·D⁻¹).
  /// false reproduces the naive convention in which the copy runs on the demand the plant never got.
  bool anti_windup = true;

  /// rdd_max in m/s² after the unit reading.
  double RddMaxSi() const { return rdd_max * AccelScale(); }
  /// The "+1" of eq. (40) in m/s².
  double ReachSi() const { return 1.0 * AccelScale(); }
  /// h_d in rad/s.
  double HdRadPerS() const;
  double AccelScale() const { return accel_unit == "mm/s^2" ? 1e-3 : 1.0; }

  /// Table 2 as printed (b0 = 0.6, h_d = 100, r̈_max = 5) with the reading under which it
  /// settles: r̈_max and the "+1" in mm/s², h_d in rad/s.
  static PpcSmcGains PaperTable2() {
    PpcSmcGains g;
    g.b0 = 0.6;
    g.accel_unit = "mm/s^2";
    return g;
  }
};

/// PI-D (Aoki et al.): PI on the error and D on the measured output, feeding r* into the
/// right coprime factorization inner loop, w = g_d·(r* − y + y_n), u = D(w).
/// r* = Kp·e + Ki·∫e dt − Kd·ẏ [m].
struct PiDGains {
  double Kp = 6.75;         ///< proportional gain Kp [-] (r* per m of error)
  double Ki = 33.75;        ///< integral gain Ki [1/s]
  double Kd = 0.305;        ///< derivative gain on the output Kd [s]
  double g_d = 100.0;       ///< M(w) = w/g_d, g_d [1/s²]
  double f_s = 218.0;       ///< nominal damping f_s [N·s/m]
  double T_LPF = 0.0;       ///< filter time constant [s]; 0 = unfiltered factorization (Aoki et al.)
  double h_d = 100.0;       ///< pseudo-differentiator cut-off for ẏ [rad/s]
  bool anti_windup = true;  ///< model copy consistent with the clipped u + conditional integration
};

/// PDD2 (Ishii et al.): u = Kp·e + Kd·ė + Kdd·ë directly on the valve voltage, with ė = ṙ − ẏ and
/// ë = r̈ − ÿ estimated by a critically damped second-order state-variable filter
/// (ω_d²·s/(s+ω_d)² and ω_d²·s²/(s+ω_d)²) of the measured y. Gains come from pole placement on
/// the linear mass-spring-damper-valve model (m·s² + f_s·s + k)(T_air·s + 1).
struct PdD2Gains {
  double Kp = 974.0;   ///< proportional gain Kp [V/m]
  double Kd = 90.9;    ///< derivative gain Kd [V·s/m]
  double Kdd = 2.27;   ///< second-derivative gain Kdd [V·s²/m]
  double h_d = 300.0;  ///< cut-off ω_d of the state-variable filter [rad/s]
};

/// A numeric gain of a gains struct with its gains-file key. The one table of keys that
/// the gains file reader/writer and the tuner's variable map both use.
template <typename G>
struct GainField {
  const char* key;
  double G::*member;
};

inline constexpr std::array<GainField<PpcSmcGains>, 13> kPpcSmcGainFields = {{
    {"K", &PpcSmcGains::K},
    {"g_s", &PpcSmcGains::g_s},
    {"g_d", &PpcSmcGains::g_d},
    {"T_LPF", &PpcSmcGains::T_LPF},
    {"p0", &PpcSmcGains::p0},
    {"p_inf", &PpcSmcGains::p_inf},
    {"lambda", &PpcSmcGains::lambda},
    {"sigma_L", &PpcSmcGains::sigma_L},
    {"sigma_R", &PpcSmcGains::sigma_R},
    {"rdd_max", &PpcSmcGains::rdd_max},
    {"f_s", &PpcSmcGains::f_s},
    {"b0", &PpcSmcGains::b0},
    {"h_d", &PpcSmcGains::h_d},
}};
inline constexpr std::array<GainField<PiDGains>, 7> kPiDGainFields = {{
    {"Kp", &PiDGains::Kp},
    {"Ki", &PiDGains::Ki},
    {"Kd", &PiDGains::Kd},
    {"g_d", &PiDGains::g_d},
    {"f_s", &PiDGains::f_s},
    {"T_LPF", &PiDGains::T_LPF},
    {"h_d", &PiDGains::h_d},
}};
inline constexpr std::array<GainField<PdD2Gains>, 4> kPdD2GainFields = {{
    {"Kp", &PdD2Gains::Kp},
    {"Kd", &PdD2Gains::Kd},
    {"Kdd", &PdD2Gains::Kdd},
    {"h_d", &PdD2Gains::h_d},
}};

/// The numeric fields of a gains struct, in gains-file order.
inline const auto& GainFields(const PpcSmcGains&) { return kPpcSmcGainFields; }
inline const auto& GainFields(const PiDGains&) { return kPiDGainFields; }
inline const auto& GainFields(const PdD2Gains&) { return kPdD2GainFields; }

enum class ControllerKind { kPpcSmc, kPiD, kPdD2 };

/// "ppc-smc", "pi-d", "pdd2".
std::string_view ControllerKindName(ControllerKind k);

/// Which controller, with its gains.
struct ControllerSpec {
  std::variant<PpcSmcGains, PiDGains, PdD2Gains> gains;
  ControllerKind kind() const { return static_cast<ControllerKind>(gains.index()); }
  std::string_view name() const { return ControllerKindName(kind()); }
};

/// One problem with a gain set: the key and what was expected.
struct GainsProblem {
  std::string key;       ///< "" when the set is valid
  std::string expected;  ///< e.g. "a number > 0"
  double got = 0.0;
  std::string got_text;  ///< for string options
  bool ok() const { return key.empty(); }
};

/// Checks a gain set without throwing (the tuner calls it at every candidate). The first
/// impossible value is reported: K <= 0, g_s <= 0, g_s >= g_d, T_LPF <= 0, p_inf <= 0,
/// p0 <= p_inf, σ outside (0, 1], b0 <= 0, h_d <= 0, unknown unit strings, ...
GainsProblem CheckGains(const ControllerSpec& spec);

}  // namespace pneutune
