// SPDX-License-Identifier: MIT
#pragma once
// A last stage of the output-error fit with stiffer continuity between the shooting segments.
//
// With the default continuity weight (1) the segments' start states keep some freedom: each
// may move by a fraction of the noise, and between them they soak up part of the information
// the logs carry about the parameters. Measured on three 3 s closed-loop logs of Table 2 (steps
// +5, −3, +8 mm, 1 µm noise): over 8 noise seeds the estimates of σ2, Fc, T_air, K_air spread
// 2.4× and those of ΔF 5× wider than a single-shooting fit of the same logs, and the standard
// errors say so. Tied 30× stiffer the segments act as one trajectory and the spread and the
// standard errors fall to the single-shooting ones (σ2: 2.3e-4 → 9.5e-5 relative). Started that
// stiff, the solver works along the near-constraint (41 dogleg iterations against 17 from +30 %;
// Levenberg–Marquardt crawled, 75 against 21); started from the converged fit it takes 2–3. So
// the stiff fit is run last, from the first fit's optimum: a continuation in the continuity
// weight.

#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/io/log_csv.h"

namespace pneutune {

/// Refits `first` (the result of Fit(logs, …)) with FitOptions::continuity_weight × `factor`,
/// from its estimate, all free parameters at once, no design starts or pole swap (those have
/// done their work). Returns the refit with the first fit's stages, iterations, time, design
/// starts and pole-swap record in front of its own; if the refit fails (not ok), returns
/// `first` with a warning saying so. `factor` <= 1 or a failed first fit: `first` unchanged.
/// Output error only (the inverse model has no segments): `first` unchanged, with a note.
FitResult TightenContinuity(const std::vector<LogData>& logs, const FitResult& first, double factor);

}  // namespace pneutune
