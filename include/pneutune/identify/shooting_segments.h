// SPDX-License-Identifier: MIT
#pragma once
// The multiple-shooting segments of an output-error fit: each log cut into segments of about
// FitOptions::segment_length, each segment with a start block of its own (scaled: x_j = s_j·unit_j),
// and the residual layout of each segment (output_error_cost.h). The start states themselves
// are set by InitializeSegmentStarts (segment_starts.h) and moved by the solver.
//
// Continuity: w = continuity_weight·sqrt(residuals per segment) pulls each segment's end to the
// next one's start. Each state component's continuity unit is the defect that moves y by about
// one y_scale (y itself; v·τ; 4·S_d·p·T_air/σ2; z; h·Fs·L/σ2), so the weight means the same for
// every component (src/identify/output_error_model.cpp says why the default weight is 1).

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "pneutune/identify/fit.h"
#include "pneutune/identify/log_condition.h"
#include "pneutune/identify/output_error_cost.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/model/plant.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

struct Segment {
  std::size_t begin = 0, end = 0;  ///< samples; `end` is the next segment's first (or the last) sample
  std::size_t state = 0;           ///< index into the start-state storage
};

/// One log cut into segments.
struct ShootingLog {
  const LogData* log = nullptr;
  std::string name;
  std::vector<Segment> segs;
  std::size_t v_window = 2;                  ///< samples
  LogCondition condition;                    ///< noise floor and start, from the log alone
  SegmentStart first = SegmentStart::kRest;  ///< what the first segment's block holds
};

class ShootingSegments {
 public:
  /// `index[i]`: the position of logs[i] in the caller's list (names unnamed logs "log #k").
  ShootingSegments(const std::vector<const LogData*>& logs, const PlantParams<double>& init,
                   const FitOptions& opt, const std::vector<std::size_t>& index = {});

  const std::vector<ShootingLog>& logs() const { return logs_; }
  std::vector<std::array<double, kStateSize>>& states() { return states_; }
  const std::vector<std::array<double, kStateSize>>& states() const { return states_; }
  const OutputErrorConfig& config() const { return cfg_; }
  const FitOptions& options() const { return opt_; }
  bool ideal_valve() const { return ideal_valve_; }

  static SegmentStart StartOf(const ShootingLog& L, std::size_t s) {
    return s > 0 ? SegmentStart::kState : L.first;
  }

  /// Physical start state of segment s of log L as stored.
  PlantState<double> StoredState(const Plant<double>& plant, const ShootingLog& L, std::size_t s) const;

  void Store(const ShootingLog& L, std::size_t s, const PlantState<double>& x);

  /// Segment data with spans into the log and the residual layout. Data residuals are taken at
  /// every sample k with k % decimation == 0, and at the log's last sample.
  SegmentData MakeSegmentData(const ShootingLog& L, std::size_t s) const;

  /// Block entries held constant: p for an ideal valve (it is not a state then).
  std::vector<int> Held(const ShootingLog& L, std::size_t s) const;

  /// Fitted initial-state parameters per log (for the degrees of freedom).
  int InitialStateDof() const;

 private:
  const FitOptions& opt_;
  OutputErrorConfig cfg_;
  bool ideal_valve_ = false;
  std::array<double, kStateSize> unit_{}, base_cont_{};
  std::vector<ShootingLog> logs_;
  std::vector<std::array<double, kStateSize>> states_;
};

}  // namespace pneutune
