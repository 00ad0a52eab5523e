#include "pneutune/tune/gain_map.h"

#include <utility>
#include <vector>

#include "pneutune/io/error.h"

namespace pneutune::tune {
namespace {

template <typename G>
using Fields = std::vector<std::pair<const char*, double G::*>>;

const Fields<PpcSmcGains>& FieldsOf(const PpcSmcGains*) {
  static const Fields<PpcSmcGains> f = {{"K", &PpcSmcGains::K},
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
                                        {"h_d", &PpcSmcGains::h_d}};
  return f;
}
const Fields<PiDGains>& FieldsOf(const PiDGains*) {
  static const Fields<PiDGains> f = {
      {"Kp", &PiDGains::Kp},   {"Ki", &PiDGains::Ki},       {"Kd", &PiDGains::Kd},  {"g_d", &PiDGains::g_d},
      {"f_s", &PiDGains::f_s}, {"T_LPF", &PiDGains::T_LPF}, {"h_d", &PiDGains::h_d}};
  return f;
}
const Fields<PdD2Gains>& FieldsOf(const PdD2Gains*) {
  static const Fields<PdD2Gains> f = {
      {"Kp", &PdD2Gains::Kp}, {"Kd", &PdD2Gains::Kd}, {"Kdd", &PdD2Gains::Kdd}, {"h_d", &PdD2Gains::h_d}};
  return f;
}

}  // namespace

GainMap NumericGains(const ControllerSpec& spec) {
  GainMap m;
  std::visit(
      [&](const auto& g) {
        for (const auto& [key, field] : FieldsOf(&g)) m[key] = g.*field;
      },
      spec.gains);
  return m;
}

ControllerSpec WithGains(ControllerSpec base, const GainMap& gains) {
  std::visit(
      [&](auto& g) {
        const auto& fields = FieldsOf(&g);
        for (const auto& [key, value] : gains) {
          bool found = false;
          for (const auto& [name, field] : fields) {
            if (key == name) {
              g.*field = value;
              found = true;
              break;
            }
          }
          if (!found) {
            throw InputError("gains: " + std::string(base.name()) + " has no gain '" + key + "'");
          }
        }
      },
      base.gains);
  return base;
}

ControllerSpec DefaultSpec(const std::string& controller) {
  ControllerSpec s;
  if (controller == "ppc-smc") {
    s.gains = PpcSmcGains{};
  } else if (controller == "pi-d") {
    s.gains = PiDGains{};
  } else if (controller == "pdd2") {
    s.gains = PdD2Gains{};
  } else {
    throw InputError("--controller: expected ppc-smc, pi-d or pdd2, got '" + controller + "'");
  }
  return s;
}

}  // namespace pneutune::tune
