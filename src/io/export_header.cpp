// SPDX-License-Identifier: MIT
#include "pneutune/io/export_header.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <string_view>
#include <type_traits>
#include <utility>

#include "pneutune/control/ppc_smc.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/model/lugre_film_friction.h"

namespace pneutune {

namespace {

struct GainDoc {
  std::string_view key, what, unit, symbol;
};

// Documentation of every gain: what it is, its unit as exported, the paper's symbol (ASCII).
constexpr GainDoc kDocs[] = {
    {"K", "slope of the switching surface s = de~/dt + K*e~", "1/s", "K, eq. (24)"},
    {"g_s", "lower bound of f(t) used by the law, 0 < g_s < g_d", "1/s^2", "g_s, eq. (35)"},
    {"g_d", "unimodular operator M(w) = w/g_d", "1/s^2", "g_d, eq. (17)"},
    {"T_LPF", "time constant of the filter Q (0 = unfiltered)", "s", "T_LPF, eq. (14)"},
    {"p0", "initial width of the performance function p(t)", "m", "p_0, eq. (5)"},
    {"p_inf", "final width of the performance function p(t)", "m", "p_inf, eq. (5)"},
    {"lambda", "decay rate of p(t)", "1/s", "lambda, eq. (5)"},
    {"sigma_L", "lower envelope fraction: -sigma_L*p < e", "-", "sigma_L, eq. (6)"},
    {"sigma_R", "upper envelope fraction: e < sigma_R*p", "-", "sigma_R, eq. (6)"},
    {"rdd_max", "bound on |d2r/dt2|", "m/s^2", "r-ddot-tilde, eq. (35)"},
    {"f_s", "damping of the nominal mass-spring-damper", "N*s/m", "f_s, eq. (15)"},
    {"b0", "boundary-layer width of sat(s/b0)", "1/s", "b_0, Table 2"},
    {"h_d", "cut-off of the pseudo-differentiator h_d*s/(s + h_d)", "rad/s", "h_d, Table 2"},
    {"Kp", "proportional gain", "", "K_P"},
    {"Ki", "integral gain", "1/s", "K_I"},
    {"Kd", "derivative gain", "", "K_D"},
    {"Kdd", "second-derivative gain", "V*s^2/m", "K_DD"},
};

std::string Upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

bool IsIdentifier(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

// C reserves every identifier that starts with '_' and an uppercase letter or a second '_'
// (C99 7.1.3) for the implementation; a macro with such a name may clash with the compiler's.
bool IsReserved(const std::string& s) {
  return s.size() >= 2 && s[0] == '_' && (s[1] == '_' || std::isupper(static_cast<unsigned char>(s[1])));
}

std::string Comment(std::string_view key, ControllerKind kind) {
  for (const auto& d : kDocs) {
    if (d.key != key) continue;
    std::string unit(d.unit);
    // Units that differ between the controllers.
    if (key == "Kp") unit = kind == ControllerKind::kPdD2 ? "V/m" : "-";
    if (key == "Kd") unit = kind == ControllerKind::kPdD2 ? "V*s/m" : "s";
    if (key == "h_d" && kind == ControllerKind::kPdD2) {
      return "cut-off of the second-order state-variable filter for dy/dt, d2y/dt2 [rad/s] (paper: h_d)";
    }
    return std::string(d.what) + " [" + unit + "] (paper: " + std::string(d.symbol) + ")";
  }
  return std::string(key);
}

// Strips anything that could end a C comment or is not printable ASCII.
std::string CommentSafe(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c > 0x7e) {
      out += '?';
    } else if (s[i] == '*' && i + 1 < s.size() && s[i + 1] == '/') {
      out += "* /";
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

// The model copy's constants, in kPlantParamNames order: what each is and its unit.
struct ModelDoc {
  std::string_view what, unit;
};
constexpr ModelDoc kModelDocs[kNumPlantParams] = {
    {"moving mass m", "kg"},
    {"piston area S_d (force 4*S_d*p)", "m^2"},
    {"spring constant k", "N/m"},
    {"valve/chamber time constant T_air (0 = ideal actuator)", "s"},
    {"static pressure gain K_air", "Pa/V"},
    {"valve null offset u_bias, added after the clip", "V"},
    {"DAC lower limit u_min on the commanded u", "V"},
    {"DAC upper limit u_max on the commanded u", "V"},
    {"bristle stiffness sigma0", "N/m"},
    {"bristle damping sigma1", "N*s/m"},
    {"viscous coefficient sigma2", "N*s/m"},
    {"Coulomb force Fc", "N"},
    {"static (breakaway) force Fs", "N"},
    {"Stribeck velocity vs", "m/s"},
    {"Stribeck exponent n", "-"},
    {"film saturation velocity vb", "m/s"},
    {"inertial friction term T (adds to m in p_ref)", "kg"},
    {"film time constant while thickening tau_hp", "s"},
    {"film time constant while thinning tau_hn", "s"},
    {"film time constant at rest tau_h0", "s"},
    {"rest threshold v_zero of the film blend", "m/s"},
};

}  // namespace

std::string CDoubleLiteral(double x) {
  std::string s = FormatDouble(x);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string CFloatLiteral(double x) {
  const float f = static_cast<float>(x);
  if (!std::isfinite(x) || !std::isfinite(f) || (x != 0.0 && !std::isnormal(f))) {
    throw InputError("cannot be written as a float: " + FormatDouble(x) +
                     " is outside the normal float range");
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, f);  // shortest digits that read back to f
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s + "f";
}

std::string UtcDateNow() {
  std::time_t now = std::time(nullptr);
  if (const char* epoch = std::getenv("SOURCE_DATE_EPOCH"); epoch != nullptr && *epoch != '\0') {
    char* end = nullptr;
    const long long v = std::strtoll(epoch, &end, 10);
    if (end != nullptr && *end == '\0' && v >= 0) now = static_cast<std::time_t>(v);
  }
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::vector<ExportedConstant> ExportedConstants(const ControllerSpec& spec, const PlantParams<double>* model,
                                                const ExportOptions& opt) {
  if (!(std::isfinite(opt.dt) && opt.dt > 0.0)) {
    throw InputError("dt: expected a sample period > 0 [s], got " + FormatDouble(opt.dt));
  }
  std::vector<ExportedConstant> out;
  const ControllerKind kind = spec.kind();
  auto add = [&](std::string_view key, double value, std::string comment) {
    std::string macro = opt.prefix + Upper(key);
    if (opt.float_literals) {
      try {
        CFloatLiteral(value);  // throws if there is no normal float
        value = static_cast<double>(static_cast<float>(value));
      } catch (const InputError& e) {
        throw InputError("float_literals: " + macro + ": " + e.what());
      }
    }
    out.push_back({std::move(macro), value, std::move(comment), false});
  };
  auto flag = [&](std::string_view key, bool on, std::string comment) {
    out.push_back({opt.prefix + Upper(key), on ? 1.0 : 0.0, std::move(comment), true});
  };
  // Compile-time switches first, so firmware can #if on them before the values.
  flag("single_precision", opt.float_literals,
       "1: the real constants below are float literals (f suffix, nearest float); 0: double [-]");
  flag("has_model", model != nullptr, "1: the model copy's constants (MODEL_*) are defined [-]");
  std::visit(
      [&](const auto& g) {
        using G = std::decay_t<decltype(g)>;
        if constexpr (!std::is_same_v<G, PdD2Gains>) {
          flag("anti_windup", g.anti_windup,
               std::is_same_v<G, PiDGains>
                   ? "1: model copy follows the clipped u and conditional integration; 0: the demand [-]"
                   : "1: model copy follows the clipped u (anti-windup); 0: follows the demand [-]");
          flag("filtered", g.T_LPF > 0.0,
               "1: filter Q of eq. (14) active (T_LPF > 0); 0: unfiltered factorization, w~ = w [-]");
        }
      },
      spec.gains);
  if (model != nullptr) {
    flag("model_valve_ideal", !(model->valve.T_air > 0.0),
         "1: ideal actuator in the model copy (T_air = 0: p = K_air*u_eff); 0: first-order valve [-]");
  }
  add("dt", opt.dt, "sample period the discrete filters and the model copy were built for [s]");
  std::visit(
      [&](const auto& g) {
        using G = std::decay_t<decltype(g)>;
        if constexpr (std::is_same_v<G, PpcSmcGains>) {
          const double values[] = {g.K,       g.g_s,     g.g_d,        g.T_LPF, g.p0, g.p_inf,      g.lambda,
                                   g.sigma_L, g.sigma_R, g.RddMaxSi(), g.f_s,   g.b0, g.HdRadPerS()};
          const char* keys[] = {"K",       "g_s",     "g_d",     "T_LPF", "p0", "p_inf", "lambda",
                                "sigma_L", "sigma_R", "rdd_max", "f_s",   "b0", "h_d"};
          for (std::size_t i = 0; i < 13; ++i) {
            std::string c = Comment(keys[i], kind);
            if (keys[i] == std::string_view("rdd_max") && g.accel_unit != "m/s^2") {
              c += "; file: " + FormatDouble(g.rdd_max) + " " + g.accel_unit;
            }
            if (keys[i] == std::string_view("h_d") && g.h_d_unit != "rad/s") {
              c += "; file: " + FormatDouble(g.h_d) + " " + g.h_d_unit;
            }
            add(keys[i], values[i], c);
          }
          add("reach", g.ReachSi(),
              "reaching term, the '+1' of eq. (40) [m/s^2] (1 in the file's unit " + g.accel_unit + ")");
          add("h_clamp_fraction", kPpcClampFraction,
              "h = e/p is clamped this fraction of (sigma_L + sigma_R) inside (-sigma_L, sigma_R) [-] "
              "(eq. 23)");
        } else if constexpr (std::is_same_v<G, PiDGains>) {
          const std::pair<const char*, double> f[] = {{"Kp", g.Kp},   {"Ki", g.Ki},   {"Kd", g.Kd},
                                                      {"g_d", g.g_d}, {"f_s", g.f_s}, {"T_LPF", g.T_LPF},
                                                      {"h_d", g.h_d}};
          for (const auto& [k, v] : f) add(k, v, Comment(k, kind));
        } else {
          const std::pair<const char*, double> f[] = {
              {"Kp", g.Kp}, {"Kd", g.Kd}, {"Kdd", g.Kdd}, {"h_d", g.h_d}};
          for (const auto& [k, v] : f) add(k, v, Comment(k, kind));
        }
      },
      spec.gains);
  if (model != nullptr) {
    for (std::size_t i = 0; i < kNumPlantParams; ++i) {
      const auto& n = kPlantParamNames[i];
      add("MODEL_" + Upper(n.key), PlantParamRef(*model, i),
          "model copy: " + std::string(kModelDocs[i].what) + " [" + std::string(kModelDocs[i].unit) +
              "] (paper eq. (13); file " + std::string(n.group) + "." + std::string(n.key) + ")");
    }
    add("MODEL_ABS_EPS", LuGreFilmFriction<double>::kAbsEpsFraction * model->friction.v_zero,
        "model copy: smoothing of |v| in the friction, |v| = sqrt(v^2 + eps^2), eps = " +
            FormatDouble(LuGreFilmFriction<double>::kAbsEpsFraction) + "*v_zero [m/s]");
  }
  return out;
}

std::string MakeGainsHeader(const ControllerSpec& spec, const ExportProvenance& prov,
                            const ExportOptions& opt, const PlantParams<double>* model) {
  if (!IsIdentifier(opt.prefix)) {
    throw InputError("prefix: expected the start of a C identifier (letters, digits, _), got \"" +
                     opt.prefix + "\"");
  }
  // A prefix "_" makes every macro "_" + an uppercase name: reserved like a prefix "_X".
  if (IsReserved(opt.prefix) || opt.prefix == "_") {
    throw InputError(
        "prefix: expected a prefix that does not start with '_' and an uppercase letter or "
        "'_' (C reserves such names; every macro is the prefix and an uppercase name), got \"" +
        opt.prefix + "\"");
  }
  const std::string guard = opt.guard.empty() ? opt.prefix + "GAINS_H" : opt.guard;
  if (!IsIdentifier(guard)) throw InputError("guard: expected a C identifier, got \"" + guard + "\"");
  if (IsReserved(guard)) {
    throw InputError(
        "guard: expected a C identifier that does not start with '_' and an uppercase letter "
        "or '_' (C reserves such names), got \"" +
        guard + "\"");
  }
  const std::string kind(spec.name());
  const std::vector<ExportedConstant> constants = ExportedConstants(spec, model, opt);
  std::string h;
  h += "/*\n";
  h += " * " + CommentSafe(kind) + " controller gains for the pneumatic stage DSP firmware (C99).\n";
  h += " * Generated by " + CommentSafe(prov.tool_version) + " export - do not edit; regenerate instead.\n";
  h += " *\n";
  h += " * Source gains file: " + CommentSafe(prov.source) + "\n";
  h += " *   SHA-256:         " + CommentSafe(prov.source_sha256) + "\n";
  if (model != nullptr) {
    h += " * Model plant file:  " + CommentSafe(prov.model) + "\n";
    h += " *   SHA-256:         " + CommentSafe(prov.model_sha256) + "\n";
  }
  h += " * Sample period:     " + FormatDouble(opt.dt) + " s";
  if (!prov.dt_source.empty()) h += " (" + CommentSafe(prov.dt_source) + ")";
  h += "\n";
  h += " * Date (UTC):        " + CommentSafe(prov.date_utc) + "\n";
  h += " * Tool version:      " + CommentSafe(prov.tool_version) + "\n";
  h += " *\n";
  h += " * Units: SI unless stated. Values are the ones the controller uses: h_d in rad/s,\n";
  h += " * rdd_max and the reaching term in m/s^2 whatever the gains file's unit reading.\n";
  if (model != nullptr) {
    h += " * MODEL_* are the constants of the inner loop's model copy of the plant (stage,\n";
    h += " * valve with the DAC limits, LuGre friction with lubricant film); with DT they are\n";
    h += " * all the copy needs to give the u the simulator computes.\n";
  } else {
    h += " * No model constants: export with --plant to add the inner loop's model copy.\n";
  }
  h += " * Switches are int 0/1 for #if; the other constants are ";
  h += opt.float_literals ? "float literals (the nearest float).\n" : "double literals.\n";
  h += " * Paper: Hoshina, Tanabata, Deng, Axioms 2025, 14(7), 534 (filtered right coprime\n";
  h += " * factorization + PPC-SMC); equation numbers refer to it.\n";
  h += " */\n";
  h += "#ifndef " + guard + "\n#define " + guard + "\n\n";
  h += "#define " + opt.prefix + "CONTROLLER \"" + kind + "\"\n";
  std::string kind_macro = Upper(kind);
  for (char& c : kind_macro) {
    if (c == '-') c = '_';
  }
  h += "#define " + opt.prefix + "CONTROLLER_" + kind_macro + " 1\n\n";
  bool in_flags = true;
  for (const auto& c : constants) {
    if (!std::isfinite(c.value)) throw InputError(c.macro + ": cannot export a non-finite value");
    if (in_flags && !c.flag) {
      h += "\n";
      in_flags = false;
    }
    h += "/* " + CommentSafe(c.comment) + " */\n";
    if (c.flag) {
      h += "#define " + c.macro + (c.value != 0.0 ? " 1\n" : " 0\n");
    } else {
      h += "#define " + c.macro + " (" +
           (opt.float_literals ? CFloatLiteral(c.value) : CDoubleLiteral(c.value)) + ")\n";
    }
  }
  h += "\n#endif /* " + guard + " */\n";
  return h;
}

}  // namespace pneutune
