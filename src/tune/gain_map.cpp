// SPDX-License-Identifier: MIT
#include "pneutune/tune/gain_map.h"

#include <utility>
#include <vector>

#include "pneutune/io/error.h"

namespace pneutune::tune {

GainMap NumericGains(const ControllerSpec& spec) {
  GainMap m;
  std::visit(
      [&](const auto& g) {
        for (const auto& [key, field] : GainFields(g)) m[key] = g.*field;
      },
      spec.gains);
  return m;
}

ControllerSpec WithGains(ControllerSpec base, const GainMap& gains) {
  std::visit(
      [&](auto& g) {
        const auto& fields = GainFields(g);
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
    throw InputError("controller '" + controller + "': expected ppc-smc, pi-d or pdd2");
  }
  return s;
}

}  // namespace pneutune::tune
