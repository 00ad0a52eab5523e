// SPDX-License-Identifier: MIT
#pragma once
// The start states of the multiple-shooting segments from the model itself, so that at the true
// parameters the first cost is the noise floor.
//
// Each log is walked segment by segment; a segment starts from the candidate state whose segment
// cost (data residuals plus the continuity residuals to the previous segment's simulated end) is
// least:
// - the previous segment's simulated end (continuity exact: where the model follows the log,
//   this chain is the free run of the model from the log's start);
// - the state of an observer, the model with the measured y fed back on y and v, which stays
//   near the data where the parameters are off and the free run has drifted away;
// - with keep_current, the state stored now (the optimum of the previous stage).
// The first segment starts from the data (RestState or SlidingState with y_0, v_0 from the
// samples and the valve settled on u_0, or cold), or as stored when that is better.

#include <limits>

#include "pneutune/identify/shooting_segments.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

/// Sets every segment's start state at p. Returns the total of the chosen segments' costs
/// (Σ r², data and continuity), the cost of the problem at p with these states up to the robust
/// loss and a factor ½. The walk stops once the total reaches `ceiling` and returns the partial
/// total (≥ ceiling; the later segments keep their states): the segment costs are ≥ 0, so the
/// full total could only be larger.
double InitializeSegmentStarts(ShootingSegments& segments, const PlantParams<double>& p, bool keep_current,
                               double ceiling = std::numeric_limits<double>::infinity());

}  // namespace pneutune
