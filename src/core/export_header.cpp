#include "pneutune/io/export_header.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <string_view>
#include <type_traits>
#include <utility>

#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"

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

}  // namespace

std::string CDoubleLiteral(double x) {
  std::string s = FormatDouble(x);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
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
  std::vector<ExportedConstant> out;
  const ControllerKind kind = spec.kind();
  auto add = [&](std::string_view key, double value, std::string comment) {
    out.push_back({opt.prefix + Upper(key), value, std::move(comment)});
  };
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
          add("anti_windup", g.anti_windup ? 1.0 : 0.0,
              "1: model copy follows the clipped u (anti-windup), 0: follows the demand [-]");
        } else if constexpr (std::is_same_v<G, PiDGains>) {
          const std::pair<const char*, double> f[] = {{"Kp", g.Kp},   {"Ki", g.Ki},   {"Kd", g.Kd},
                                                      {"g_d", g.g_d}, {"f_s", g.f_s}, {"T_LPF", g.T_LPF},
                                                      {"h_d", g.h_d}};
          for (const auto& [k, v] : f) add(k, v, Comment(k, kind));
          add("anti_windup", g.anti_windup ? 1.0 : 0.0,
              "1: model copy follows the clipped u and conditional integration [-]");
        } else {
          const std::pair<const char*, double> f[] = {
              {"Kp", g.Kp}, {"Kd", g.Kd}, {"Kdd", g.Kdd}, {"h_d", g.h_d}};
          for (const auto& [k, v] : f) add(k, v, Comment(k, kind));
        }
      },
      spec.gains);
  if (model != nullptr) {
    static constexpr std::string_view kUnits[kNumPlantParams] = {
        "kg", "m^2", "N/m", "s", "Pa/V", "V",  "V", "V", "N/m", "N*s/m", "N*s/m",
        "N",  "N",   "m/s", "-", "m/s",  "kg", "s", "s", "s",   "m/s"};
    for (std::size_t i = 0; i < kNumPlantParams; ++i) {
      const auto& n = kPlantParamNames[i];
      out.push_back({opt.prefix + "MODEL_" + Upper(n.key), PlantParamRef(*model, i),
                     "model " + std::string(n.group) + "." + std::string(n.key) + " [" +
                         std::string(kUnits[i]) + "] (paper eq. (13), Table 2)"});
    }
  }
  return out;
}

std::string MakeGainsHeader(const ControllerSpec& spec, const ExportProvenance& prov,
                            const ExportOptions& opt, const PlantParams<double>* model) {
  if (!IsIdentifier(opt.prefix)) {
    throw InputError("--prefix: expected the start of a C identifier (letters, digits, _), got \"" +
                     opt.prefix + "\"");
  }
  const std::string guard = opt.guard.empty() ? opt.prefix + "GAINS_H" : opt.guard;
  if (!IsIdentifier(guard)) throw InputError("--guard: expected a C identifier, got \"" + guard + "\"");
  const std::string kind(spec.name());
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
  h += " * Date (UTC):        " + CommentSafe(prov.date_utc) + "\n";
  h += " * Tool version:      " + CommentSafe(prov.tool_version) + "\n";
  h += " *\n";
  h += " * Units: SI unless stated. Values are the ones the controller uses: h_d in rad/s,\n";
  h += " * rdd_max and the reaching term in m/s^2 whatever the gains file's unit reading.\n";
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
  for (const auto& c : ExportedConstants(spec, model, opt)) {
    if (!std::isfinite(c.value)) throw InputError(c.macro + ": cannot export a non-finite value");
    h += "/* " + CommentSafe(c.comment) + " */\n";
    h += "#define " + c.macro + " (" + CDoubleLiteral(c.value) + ")\n";
  }
  h += "\n#endif /* " + guard + " */\n";
  return h;
}

}  // namespace pneutune
