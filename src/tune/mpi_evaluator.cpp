// SPDX-License-Identifier: MIT
#include "pneutune/tune/mpi_evaluator.h"

#include <chrono>
#include <cstring>
#include <ctime>
#include <type_traits>

#include "pneutune/io/error.h"
#include "pneutune/tune/gain_map.h"
#include "pneutune/tune/stop_signal.h"

#ifdef PNEUTUNE_HAVE_MPI
#include <mpi.h>
#endif

namespace pneutune::tune {
namespace {

// Metrics travel as raw bytes: every rank runs the same binary, so the layout is the same and the
// values arrive bit for bit (no formatting, no rounding); new fields travel without any change here.
static_assert(std::is_trivially_copyable_v<Metrics>, "Metrics must stay trivially copyable for MPI");

constexpr double kCommandEvaluate = 1.0;
constexpr double kCommandFinish = 0.0;

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// CPU time of the calling thread [s]: what a round costs when other jobs share the cores.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace

std::vector<std::size_t> MpiScenarioDispatch::ScenariosOf(std::size_t num_scenarios, int rank, int size) {
  std::vector<std::size_t> out;
  for (std::size_t i = static_cast<std::size_t>(rank); i < num_scenarios;
       i += static_cast<std::size_t>(size)) {
    out.push_back(i);
  }
  return out;
}

std::size_t MpiScenarioDispatch::MaxPerRank(std::size_t num_scenarios, int size) {
  const auto n = static_cast<std::size_t>(size);
  return (num_scenarios + n - 1) / n;
}

MpiScenarioDispatch::MpiScenarioDispatch(MpiWorld world, const ControllerSpec& base, const ScenarioSet& set,
                                         ScenarioRunner runner, ThreadPool* pool)
    : world_(world), base_(base), set_(set), runner_(std::move(runner)), pool_(pool) {
  if (world_.size < 1 || world_.rank < 0 || world_.rank >= world_.size) {
    throw InputError("MPI: rank " + std::to_string(world_.rank) + " of " + std::to_string(world_.size) +
                     ": expected 0 <= rank < size");
  }
  local_ = ScenariosOf(set_.scenarios.size(), world_.rank, world_.size);
  max_per_rank_ = MaxPerRank(set_.scenarios.size(), world_.size);
  num_gains_ = NumericGains(base_).size();
  gains_.assign(1 + num_gains_ + 2 * set_.scenarios.size(), 0.0);
  stops_.assign(set_.scenarios.size(), EarlyStop{});
  records_.assign(max_per_rank_, Metrics{});
}

void MpiScenarioDispatch::RunLocal(const ControllerSpec& spec, const std::vector<EarlyStop>& stops) {
  const auto t0 = Clock::now();
  const double c0 = ThreadCpuSeconds();
  auto run = [&](std::size_t j) {
    const std::size_t i = local_[j];
    records_[j] = runner_(spec, set_.scenarios[i], i < stops.size() ? stops[i] : EarlyStop{});
  };
  if (pool_) {
    pool_->ParallelFor(local_.size(), run);
  } else {
    for (std::size_t j = 0; j < local_.size(); ++j) run(j);
  }
  stats_.compute_s += Seconds(t0, Clock::now());
  stats_.compute_cpu_s += ThreadCpuSeconds() - c0;
}

bool MpiScenarioDispatch::Round(std::vector<Metrics>* all) {
#ifdef PNEUTUNE_HAVE_MPI
  auto t0 = Clock::now();
  MPI_Bcast(gains_.data(), static_cast<int>(gains_.size()), MPI_DOUBLE, 0, MPI_COMM_WORLD);
  stats_.communicate_s += Seconds(t0, Clock::now());
  if (gains_[0] == kCommandFinish) return false;

  GainMap gains = NumericGains(base_);
  std::size_t k = 1;
  for (auto& kv : gains) kv.second = gains_[k++];
  for (EarlyStop& st : stops_) {
    st = EarlyStop{};
    st.itae_limit_m_s2 = gains_[k++];
    st.on_envelope_violation = gains_[k++] != 0.0;
  }
  RunLocal(WithGains(base_, gains), stops_);

  // Send buffer: this rank's records, then its stop signal (0 = none).
  const std::size_t record_bytes = max_per_rank_ * sizeof(Metrics);
  const std::size_t chunk = record_bytes + sizeof(int);
  std::vector<unsigned char> send(chunk, 0);
  std::memcpy(send.data(), records_.data(), record_bytes);
  const int signal = StopSignal();
  std::memcpy(send.data() + record_bytes, &signal, sizeof(int));
  std::vector<unsigned char> recv(world_.root() ? chunk * static_cast<std::size_t>(world_.size) : 0);
  t0 = Clock::now();
  MPI_Gather(send.data(), static_cast<int>(chunk), MPI_BYTE, world_.root() ? recv.data() : nullptr,
             static_cast<int>(chunk), MPI_BYTE, 0, MPI_COMM_WORLD);
  stats_.communicate_s += Seconds(t0, Clock::now());
  ++stats_.rounds;

  if (world_.root() && all) {
    all->assign(set_.scenarios.size(), Metrics{});
    for (int r = 0; r < world_.size; ++r) {
      const unsigned char* base = recv.data() + chunk * static_cast<std::size_t>(r);
      const std::vector<std::size_t> idx = ScenariosOf(set_.scenarios.size(), r, world_.size);
      for (std::size_t j = 0; j < idx.size(); ++j) {
        std::memcpy(&(*all)[idx[j]], base + j * sizeof(Metrics), sizeof(Metrics));
      }
      int sig = 0;
      std::memcpy(&sig, base + record_bytes, sizeof(int));
      if (sig != 0) PropagateStop(sig);  // any rank's interrupt stops the whole run
    }
  }
  return true;
#else
  (void)all;
  return false;
#endif
}

std::vector<Metrics> MpiScenarioDispatch::Run(const ControllerSpec& spec,
                                              const std::vector<EarlyStop>& stops) {
  if (!world_.root()) throw InputError("MPI: only rank 0 drives the evaluations");
  const GainMap gains = NumericGains(spec);
  if (gains.size() != num_gains_) {
    throw InputError("MPI: candidate has " + std::to_string(gains.size()) + " gains, expected " +
                     std::to_string(num_gains_));
  }
  if (!stops.empty() && stops.size() != set_.scenarios.size()) {
    throw InputError("MPI: " + std::to_string(stops.size()) + " early stops for " +
                     std::to_string(set_.scenarios.size()) + " scenarios");
  }
  if (!world_.parallel()) {
    RunLocal(spec, stops);
    ++stats_.rounds;
    std::vector<Metrics> all(set_.scenarios.size());
    for (std::size_t j = 0; j < local_.size(); ++j) all[local_[j]] = records_[j];
    return all;
  }
  gains_[0] = kCommandEvaluate;
  std::size_t k = 1;
  for (const auto& kv : gains) gains_[k++] = kv.second;
  // The stops travel as doubles: the limit bit for bit (+inf when inactive), the flag as 0/1.
  for (std::size_t i = 0; i < set_.scenarios.size(); ++i) {
    const EarlyStop st = i < stops.size() ? stops[i] : EarlyStop{};
    gains_[k++] = st.itae_limit_m_s2;
    gains_[k++] = st.on_envelope_violation ? 1.0 : 0.0;
  }
  std::vector<Metrics> all;
  Round(&all);
  return all;
}

void MpiScenarioDispatch::Finish() {
  if (!world_.root() || finished_) return;
  finished_ = true;
  if (!world_.parallel()) return;
  gains_.assign(gains_.size(), 0.0);
  gains_[0] = kCommandFinish;
  Round(nullptr);
}

void MpiScenarioDispatch::Serve() {
  if (world_.root()) return;
  while (Round(nullptr)) {
  }
}

}  // namespace pneutune::tune
