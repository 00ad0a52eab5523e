// SPDX-License-Identifier: MIT
#pragma once
// Starting points of a fit besides the user's: a deterministic low-discrepancy design around
// the start, and the pole-swapped point.
//
// Why: the output-error cost has more than one basin. The known one is the pole swap (valve
// pole T_air and mechanical pole (m+T)/σ2 exchanged fit the linear part equally well); others
// appear when the start is tens of percent off in several parameters at once. A few dozen
// points cost one cheap evaluation each (segment states from the model, no Jacobian), and the
// best of them is raced against the user's start in the first stage. The design is a Halton
// sequence (bases 2, 3, 5, ...): deterministic, the same for any thread count, and spread
// evenly in the log-parameter box without the clumps of random draws.

#include <optional>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/identify/free_parameters.h"
#include "pneutune/identify/residual_model.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

/// Half-width of the design box in θ: log-parameters within ×/÷ kStartSpreadFactor of the start,
/// linear ones within ±kStartSpreadLinear scale units (u_bias: ±20 mV with its 10 mV scale).
inline constexpr double kStartSpreadFactor = 2.0;
inline constexpr double kStartSpreadLinear = 2.0;

/// Element `index` (≥ 1) of the Halton sequence in base `base` (a prime), in (0, 1).
double Halton(int index, int base);

/// `count` design points around `center` over the parameters of `set`, clipped to their bounds
/// (the others as in center).
std::vector<PlantParams<double>> DesignStarts(const PlantParams<double>& center,
                                              const std::vector<FreeParameter>& set, int count);

/// Scores `count` design starts around `start` by the cost of their start states
/// (ResidualModel::ResetStarts, no Jacobian) and returns the best one that beats `start`'s own,
/// if any. The model's stored start states are left as they were. Fills screened, start_cost
/// and best_cost (NaN: none beat the start) of `screen`.
std::optional<PlantParams<double>> ScreenDesignStarts(ResidualModel& model, const PlantParams<double>& start,
                                                      const std::vector<FreeParameter>& set, int count,
                                                      StartScreen& screen);

/// The point with valve pole and mechanical pole swapped: T_air' = (m+T)/σ2, σ2' = (m+T)/T_air,
/// and every free force parameter scaled by σ2'/σ2 so the steady velocity per volt and the
/// Coulomb velocity offset Fc/σ2 are kept. False if `set` does not free both poles or they
/// coincide (the swap is then the identity).
bool PoleSwapped(const PlantParams<double>& p, const std::vector<FreeParameter>& set,
                 PlantParams<double>& out);

}  // namespace pneutune
