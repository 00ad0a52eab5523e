// SPDX-License-Identifier: MIT
// libFuzzer harness for gains files: GainsFromJson(ParseJson(text, src), src), the path
// ReadGainsFile takes after reading the file. Accepted gains must be finite, pass ValidateGains
// and survive GainsToJson -> text -> GainsFromJson unchanged.

#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>

#include "fuzz_check.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/json_fields.h"

namespace {

using pneutune::fuzz::Check;
using pneutune::fuzz::CheckFinite;

const std::string kSource = "fuzz.json";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json j;
  if (!pneutune::fuzz::Accepted([&] { j = pneutune::ParseJson(text, kSource); })) return 0;
  pneutune::ControllerSpec spec;
  if (!pneutune::fuzz::Accepted([&] { spec = pneutune::GainsFromJson(j, kSource); })) return 0;

  for (const auto& [key, value] : pneutune::NumericGainList(spec)) CheckFinite(value, "gains." + key);
  // The values the controller uses after the unit reading (gains.h) must be finite too.
  if (const auto* g = std::get_if<pneutune::PpcSmcGains>(&spec.gains)) {
    CheckFinite(g->HdRadPerS(), "gains.h_d in rad/s (HdRadPerS)");
    CheckFinite(g->RddMaxSi(), "gains.rdd_max in m/s^2 (RddMaxSi)");
    CheckFinite(g->ReachSi(), "the reaching term in m/s^2 (ReachSi)");
  }
  Check(pneutune::CheckGains(spec).ok(), "CheckGains rejects gains GainsFromJson accepted");
  nlohmann::json written;
  pneutune::ControllerSpec back;
  Check(pneutune::fuzz::Accepted([&] {
          written = pneutune::GainsToJson(spec);
          back = pneutune::GainsFromJson(pneutune::ParseJson(pneutune::DumpJson(written), kSource), kSource);
        }),
        "GainsFromJson rejects GainsToJson of accepted gains");
  Check(back.kind() == spec.kind(), "round trip changed the controller");
  Check(pneutune::GainsToJson(back) == written, "round trip changed the gains");
  return 0;
}
