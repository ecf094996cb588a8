#include "esvo/common/thread_pool.hpp"

#include <algorithm>

namespace esvo {

int resolve_thread_count(int requested) noexcept {
  if (requested > 0) return requested;
  const unsigned cores = std::thread::hardware_concurrency();
  return cores > 0 ? static_cast<int>(cores) : 1;
}

ThreadPool::ThreadPool(int threads) {
  const int extra = threads > 1 ? threads - 1 : 0;
  workers_.reserve(static_cast<std::size_t>(extra));
  for (int w = 1; w <= extra; ++w) workers_.emplace_back([this, w] { loop(w); });
}

ThreadPool::~ThreadPool() {
  {
    const std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void ThreadPool::fail(std::size_t i, std::exception_ptr e) {
  const std::lock_guard lock(mutex_);
  if (!error_ || i < failed_index_) {
    error_ = std::move(e);
    failed_index_ = i;
  }
  failed_.store(true, std::memory_order_relaxed);
}

void ThreadPool::work(int worker) {
  for (;;) {
    if (failed_.load(std::memory_order_relaxed)) return;
    const std::size_t i = next_.fetch_add(1, std::memory_order_relaxed);
    if (i >= n_) return;
    try {
      body_(ctx_, i, worker);
    } catch (...) {
      fail(i, std::current_exception());
    }
  }
}

void ThreadPool::loop(int worker) {
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      // A job wants at most as many pool threads as it has indices beyond the caller's.
      wake_.wait(lock, [&] { return stop_ || (generation_ != seen && joined_ < wanted_); });
      if (stop_) return;
      seen = generation_;
      ++joined_;
    }
    work(worker);
    {
      const std::lock_guard lock(mutex_);
      --busy_;
    }
    done_.notify_one();
  }
}

void ThreadPool::run(std::size_t n, Body body, void* ctx) {
  {
    const std::lock_guard lock(mutex_);
    body_ = body;
    ctx_ = ctx;
    n_ = n;
    next_.store(0, std::memory_order_relaxed);
    failed_.store(false, std::memory_order_relaxed);
    error_ = nullptr;
    wanted_ = static_cast<int>(std::min(n - 1, workers_.size()));
    joined_ = 0;
    busy_ = wanted_;
    ++generation_;
  }
  if (wanted_ == static_cast<int>(workers_.size())) {
    wake_.notify_all();
  } else {
    for (int k = 0; k < wanted_; ++k) wake_.notify_one();
  }
  work(0);
  std::exception_ptr error;
  {
    std::unique_lock lock(mutex_);
    // Every index is claimed: pool threads that have not joined yet (not woken or not scheduled)
    // have nothing left to do, so the job is closed to them; only those inside it are waited for.
    busy_ -= wanted_ - joined_;
    wanted_ = joined_;
    done_.wait(lock, [&] { return busy_ == 0; });
    error = std::move(error_);
    error_ = nullptr;
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace esvo
