// SPDX-License-Identifier: MIT
#pragma once
// The numeric gains of a ControllerSpec by key (the gains-file keys), so the tuner's
// decision space can read and write any controller's gains the same way. Non-numeric settings
// (accel_unit, h_d_unit, anti_windup) stay in the spec untouched.

#include "pneutune/control/gains.h"
#include "pneutune/tune/decision_vars.h"

namespace pneutune::tune {

/// Every numeric gain of the spec, keyed as in the gains file.
GainMap NumericGains(const ControllerSpec& spec);
/// `base` with the keys of `gains` overwritten. Throws InputError for a key the controller lacks.
ControllerSpec WithGains(ControllerSpec base, const GainMap& gains);
/// A spec of the named controller ("ppc-smc", "pi-d", "pdd2") with its default gains.
ControllerSpec DefaultSpec(const std::string& controller);

}  // namespace pneutune::tune
