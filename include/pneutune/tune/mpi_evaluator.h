// SPDX-License-Identifier: MIT
#pragma once
// One tuning evaluation spread over MPI ranks (`mpirun -np N pneutune-tune optimize ...`).
//
// Every rank builds the same scenario set and objective from the same inputs; rank 0 alone drives
// NLopt, writes outputs, checkpoints and progress. One evaluation is one round:
//   1. rank 0 broadcasts the candidate's numeric gains (in gains-key order) with a command word,
//      and every scenario's early stop (ITAE limit, envelope flag): the same limits reach the
//      rank that runs the scenario, so it stops at the same sample as a 1-rank run;
//   2. every rank runs its share of the scenarios, scenario i on rank i mod N (threads inside a
//      rank as without MPI), each metrics record into its own slot;
//   3. the records are gathered on rank 0 into their fixed scenario slots, byte for byte, together
//      with every rank's stop signal.
// Rank 0 then computes the cost in scenario order exactly as a 1-rank run does, so gains and cost
// are bit-identical for any number of ranks and threads. A stop signal on any rank (Ctrl-C, a
// scheduler's SIGTERM) reaches rank 0 with the round and stops the run after that evaluation, with
// the best-so-far written. Without MPI (or with one rank) Run() is the local loop.

#include <cstddef>
#include <vector>

#include "pneutune/control/gains.h"
#include "pneutune/metrics/metrics.h"
#include "pneutune/tune/closed_loop_objective.h"
#include "pneutune/tune/mpi_session.h"
#include "pneutune/tune/scenarios.h"
#include "pneutune/tune/thread_pool.h"

namespace pneutune::tune {

/// Wall time spent in rounds on this rank [s], for the run report and scaling estimates.
struct MpiRoundStats {
  std::size_t rounds = 0;
  double compute_s = 0.0;      ///< running this rank's scenarios
  double compute_cpu_s = 0.0;  ///< CPU time of the calling thread meanwhile (all of it with 1 thread)
  double communicate_s = 0.0;  ///< broadcast + gather, including waiting for slower ranks
};

class MpiScenarioDispatch {
 public:
  /// `base` holds the gain keys and the non-numeric settings every candidate shares; `pool` may be
  /// null (serial inside the rank). All references must outlive the dispatch.
  MpiScenarioDispatch(MpiWorld world, const ControllerSpec& base, const ScenarioSet& set,
                      ScenarioRunner runner, ThreadPool* pool);

  /// Rank 0: the metrics of `spec` on every scenario, in scenario order. Throws InputError on a
  /// rank other than 0, or for a spec whose gain keys differ from `base`'s.
  /// `stops` (one per scenario, or empty = none) as ScenarioDispatch.
  std::vector<Metrics> Run(const ControllerSpec& spec, const std::vector<EarlyStop>& stops = {});
  /// Rank 0: ends the workers' Serve() loops; later calls do nothing.
  void Finish();
  /// Ranks > 0: serves rounds until rank 0 calls Finish(). Returns at once on rank 0.
  void Serve();

  /// The scenario indices rank `rank` of `size` runs: rank, rank + size, ...
  static std::vector<std::size_t> ScenariosOf(std::size_t num_scenarios, int rank, int size);
  /// ceil(num_scenarios / size): the most scenarios any rank runs.
  static std::size_t MaxPerRank(std::size_t num_scenarios, int size);

  const MpiRoundStats& stats() const { return stats_; }
  MpiWorld world() const { return world_; }

 private:
  // Runs this rank's scenarios of `spec` into records_ (slot j = j-th local scenario).
  void RunLocal(const ControllerSpec& spec, const std::vector<EarlyStop>& stops);
  // One round on any rank: gains_ holds the broadcast command + gains.
  bool Round(std::vector<Metrics>* all);

  MpiWorld world_;
  ControllerSpec base_;
  const ScenarioSet& set_;
  ScenarioRunner runner_;
  ThreadPool* pool_;
  std::vector<std::size_t> local_;
  std::size_t num_gains_ = 0, max_per_rank_ = 0;
  std::vector<double> gains_;     // [command, gain values in key order, (limit, envelope) per scenario]
  std::vector<EarlyStop> stops_;  // per scenario, decoded from gains_
  std::vector<Metrics> records_;  // this rank's results, max_per_rank_ slots
  bool finished_ = false;
  MpiRoundStats stats_;
};

}  // namespace pneutune::tune
