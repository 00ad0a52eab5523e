// SPDX-License-Identifier: MIT
#include "pneutune/tune/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <numeric>
#include <set>
#include <stdexcept>

namespace pneutune::tune {
namespace {

TEST(ThreadPoolTest, EveryIndexRunsExactlyOnce) {
  for (std::size_t threads : {1u, 2u, 4u}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (std::size_t n : {0u, 1u, 3u, 100u}) {
      std::vector<std::atomic<int>> hits(n);
      pool.ParallelFor(n, [&](std::size_t i) { hits[i]++; });
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 1) << threads << " threads, n = " << n;
    }
  }
}

TEST(ThreadPoolTest, ReductionInIndexOrderIsIdenticalForAnyThreadCount) {
  // Terms of wildly different magnitude: a sum in completion order would differ in the last bits.
  auto run = [](std::size_t threads) {
    ThreadPool pool(threads);
    std::vector<double> slot(257);
    pool.ParallelFor(slot.size(),
                     [&](std::size_t i) { slot[i] = std::pow(10.0, static_cast<double>(i % 17) - 8) / 3.0; });
    double sum = 0;
    for (double v : slot) sum += v;
    return sum;
  };
  const double one = run(1);
  EXPECT_EQ(one, run(2));
  EXPECT_EQ(one, run(3));
}

TEST(ThreadPoolTest, ManyConsecutiveLoopsDoNotDeadlock) {
  ThreadPool pool(2);
  std::atomic<long> total{0};
  for (int k = 0; k < 2000; ++k) pool.ParallelFor(4, [&](std::size_t i) { total += static_cast<long>(i); });
  EXPECT_EQ(total.load(), 2000L * 6);
}

TEST(ThreadPoolTest, UsesMoreThanOneThread) {
  ThreadPool pool(2);
  std::mutex m;
  std::set<std::thread::id> ids;
  std::atomic<int> arrived{0};
  pool.ParallelFor(2, [&](std::size_t) {
    // Both indices wait for each other: only possible if two threads run them concurrently.
    arrived++;
    const auto t0 = std::chrono::steady_clock::now();
    while (arrived.load() < 2 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
    }
    std::lock_guard<std::mutex> lock(m);
    ids.insert(std::this_thread::get_id());
  });
  EXPECT_EQ(ids.size(), 2u);
}

TEST(ThreadPoolTest, ExceptionOfLowestIndexIsRethrown) {
  ThreadPool pool(2);
  try {
    pool.ParallelFor(10, [](std::size_t i) {
      if (i == 3 || i == 7) throw std::runtime_error("index " + std::to_string(i));
    });
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "index 3");
  }
  // The pool still works afterwards.
  std::atomic<int> n{0};
  pool.ParallelFor(5, [&](std::size_t) { n++; });
  EXPECT_EQ(n.load(), 5);
}

}  // namespace
}  // namespace pneutune::tune
