// SPDX-License-Identifier: MIT
// libFuzzer harness for plant parameter files: PlantFromJson(ParseJson(text, src), src), the
// path ReadPlantFile takes after reading the file. An accepted plant must hold finite values that
// pass ValidatePlant, survive PlantToJson -> PlantFromJson unchanged (bit for bit), and replay a
// short step without undefined behaviour or silent NaN.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_check.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/io/params_json.h"
#include "pneutune/sim/simulator.h"

namespace {

using pneutune::fuzz::Check;
using pneutune::fuzz::CheckFinite;

const std::string kSource = "fuzz.json";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  nlohmann::json j;
  if (!pneutune::fuzz::Accepted([&] { j = pneutune::ParseJson(text, kSource); })) return 0;
  pneutune::PlantParams<double> p;
  if (!pneutune::fuzz::Accepted([&] { p = pneutune::PlantFromJson(j, kSource); })) return 0;

  for (std::size_t i = 0; i < pneutune::kNumPlantParams; ++i) {
    const auto& name = pneutune::kPlantParamNames[i];
    CheckFinite(pneutune::PlantParamRef(p, i), std::string(name.group) + "." + std::string(name.key));
  }
  Check(pneutune::fuzz::Accepted([&] { pneutune::ValidatePlant(p, kSource); }),
        "ValidatePlant rejects a plant PlantFromJson accepted");
  // Round trip through the writer's JSON and its text form (what WritePlantFile does).
  pneutune::PlantParams<double> q;
  Check(pneutune::fuzz::Accepted([&] {
          q = pneutune::PlantFromJson(
              pneutune::ParseJson(pneutune::DumpJson(pneutune::PlantToJson(p)), kSource), kSource);
        }),
        "PlantFromJson rejects PlantToJson of an accepted plant");
  for (std::size_t i = 0; i < pneutune::kNumPlantParams; ++i) {
    const auto& name = pneutune::kPlantParamNames[i];
    Check(pneutune::PlantParamRef(p, i) == pneutune::PlantParamRef(q, i),
          "round trip changed " + std::string(name.group) + "." + std::string(name.key));
  }
  // An accepted plant must simulate without UB, and a replay that reports success must have
  // stayed finite (the simulator flags divergence instead of producing NaN). 10 ms at 1 kHz,
  // u = ±1 V: 100 exponential-midpoint steps of 0.1 ms.
  const pneutune::Simulator<double> sim{pneutune::Plant<double>(p)};
  std::array<double, 11> t{}, u{};
  for (std::size_t k = 0; k < t.size(); ++k) {
    t[k] = 1e-3 * static_cast<double>(k);
    u[k] = k < 5 ? 1.0 : -1.0;
  }
  bool finite = true;
  const pneutune::SimStatus status = sim.Replay(
      pneutune::PlantState<double>{}, t, u,
      [&](std::size_t, const pneutune::PlantState<double>& x) { finite = finite && sim.Healthy(x); });
  Check(!status.ok || finite, "replay reported success through a non-finite state");
  Check(status.ok || !status.message.empty(), "replay failed without a message");
  return 0;
}
