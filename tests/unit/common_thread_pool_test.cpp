// ThreadPool: every index exactly once, per-thread worker ids, the lowest failing index's exception,
// reuse across many jobs, and no thread at all for one thread.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "esvo/common/thread_pool.hpp"

namespace esvo {
namespace {

TEST(ThreadPool, CallsEveryIndexOnceWithWorkerIdsInRange) {
  for (const int threads : {1, 2, 3, 8}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{1000}}) {
      std::vector<std::atomic<int>> calls(n);
      std::atomic<bool> worker_ok{true};
      pool.parallel_for(n, [&](std::size_t i, int worker) {
        calls[i].fetch_add(1);
        if (worker < 0 || worker >= threads) worker_ok = false;
      });
      for (std::size_t i = 0; i < n; ++i)
        EXPECT_EQ(calls[i].load(), 1) << threads << " threads, n " << n << ", i " << i;
      EXPECT_TRUE(worker_ok);
    }
  }
}

TEST(ThreadPool, OneThreadRunsInTheCaller) {
  ThreadPool pool(1);
  const std::thread::id caller = std::this_thread::get_id();
  bool same = true;
  pool.parallel_for(
      5, [&](std::size_t, int worker) { same = same && worker == 0 && std::this_thread::get_id() == caller; });
  EXPECT_TRUE(same);
  EXPECT_EQ(ThreadPool(0).size(), 1);
}

TEST(ThreadPool, RethrowsTheLowestFailingIndex) {
  ThreadPool pool(4);
  for (int round = 0; round < 20; ++round) {
    try {
      pool.parallel_for(64, [](std::size_t i, int) {
        if (i == 9 || i == 10 || i == 40) throw std::runtime_error("index " + std::to_string(i));
      });
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), "index 9");
    }
  }
  // The pool still works after a failed job.
  std::atomic<int> sum{0};
  pool.parallel_for(10, [&](std::size_t i, int) { sum += static_cast<int>(i); });
  EXPECT_EQ(sum.load(), 45);
}

TEST(ThreadPool, ManySmallJobsInARow) {
  ThreadPool pool(3);
  std::vector<int> slots(3);
  long total = 0;
  for (int job = 0; job < 2000; ++job) {
    pool.parallel_for(slots.size(), [&](std::size_t i, int) { slots[i] = job + static_cast<int>(i); });
    for (const int v : slots) total += v;
  }
  EXPECT_EQ(total, 3L * (1999L * 2000L / 2) + 2000L * 3);
}

TEST(ThreadPool, ResolvesZeroToTheMachinesCores) {
  EXPECT_GE(resolve_thread_count(0), 1);
  EXPECT_EQ(resolve_thread_count(3), 3);
}

}  // namespace
}  // namespace esvo
