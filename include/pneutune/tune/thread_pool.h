// SPDX-License-Identifier: MIT
#pragma once
// A fixed pool of worker threads for evaluating tuning scenarios in parallel. The result of a
// parallel loop never depends on the thread count: each index writes its own slot and the
// caller reduces the slots in index order.

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace pneutune::tune {

/// Threads the machine offers (std::thread::hardware_concurrency, at least 1).
std::size_t HardwareThreads();

class ThreadPool {
 public:
  /// A pool that runs loops on `threads` threads in total, the calling thread included
  /// (so `threads - 1` workers are started). 0 means HardwareThreads().
  explicit ThreadPool(std::size_t threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  std::size_t size() const { return workers_.size() + 1; }

  /// Runs fn(i) for every i in [0, n) and returns when all are done. Indices are handed out
  /// dynamically, so fn must only write state owned by index i. If any fn throws, the first
  /// exception (lowest index among those caught) is rethrown here after the loop finishes.
  /// Calls from several threads are serialized.
  void ParallelFor(std::size_t n, const std::function<void(std::size_t)>& fn);

 private:
  void WorkerLoop();
  void RunIndices();

  std::vector<std::thread> workers_;
  std::mutex call_mutex_;  // one ParallelFor at a time
  std::mutex mutex_;
  std::condition_variable work_cv_, done_cv_;
  const std::function<void(std::size_t)>* fn_ = nullptr;
  std::size_t n_ = 0, next_ = 0, finished_ = 0;
  std::size_t generation_ = 0;
  std::size_t active_ = 0;  // workers inside RunIndices for the current generation
  bool stop_ = false;
  std::exception_ptr error_;
  std::size_t error_index_ = 0;
};

}  // namespace pneutune::tune
