// SPDX-License-Identifier: MIT
#include "pneutune/tune/stop_signal.h"

#include <atomic>
#include <csignal>

namespace pneutune::tune {
namespace {
// Lock-free atomics are async-signal-safe.
std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

extern "C" void OnStopSignal(int sig) { g_stop_signal.store(sig, std::memory_order_relaxed); }

// The actions in place before InstallStopSignalHandlers (e.g. the removal of temporary files,
// atomic_file.h), restored by RemoveStopSignalHandlers.
struct sigaction g_previous_int {
}, g_previous_term{};
bool g_installed = false;
}  // namespace

void InstallStopSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, g_installed ? nullptr : &g_previous_int);
  sigaction(SIGTERM, &sa, g_installed ? nullptr : &g_previous_term);
  g_installed = true;
}

void RemoveStopSignalHandlers() {
  if (!g_installed) return;
  sigaction(SIGINT, &g_previous_int, nullptr);
  sigaction(SIGTERM, &g_previous_term, nullptr);
  g_installed = false;
}

bool StopRequested() { return g_stop_signal.load(std::memory_order_relaxed) != 0; }
int StopSignal() { return g_stop_signal.load(std::memory_order_relaxed); }
void RequestStop() { g_stop_signal.store(-1, std::memory_order_relaxed); }
void PropagateStop(int signal) {
  int none = 0;
  if (signal != 0) g_stop_signal.compare_exchange_strong(none, signal, std::memory_order_relaxed);
}
void ClearStop() { g_stop_signal.store(0, std::memory_order_relaxed); }

}  // namespace pneutune::tune
