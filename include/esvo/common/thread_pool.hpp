#pragma once
// A small fork-join pool for the odometry's parallel loops (the two cameras' event maps, the
// per-feature searches, the RANSAC hypotheses). Owned by its user (no global instance); the calling
// thread works as one of the threads, so ThreadPool(1) starts no thread at all.
//
// Determinism is the callers' part: parallel_for(n, fn) calls fn(i, worker) once for every i in
// [0, n) in no defined order, on any worker; results go to per-index slots and are reduced in index
// order afterwards. `worker` (in [0, size())) selects per-thread scratch, never a result.
//
// An exception thrown by fn propagates to the caller of parallel_for once every started call has
// returned: the one of the lowest index that threw (indices are claimed in increasing order, so
// that is the exception a sequential loop would have thrown first). Calls not yet started are
// skipped then. parallel_for must not be called from inside fn.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace esvo {

// Threads to use for a requested count: 0 = the machine's cores (std::thread::hardware_concurrency,
// 1 if unknown), else the count itself.
[[nodiscard]] int resolve_thread_count(int requested) noexcept;

class ThreadPool {
 public:
  // `threads` in total, the caller included (values below 1 count as 1).
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  [[nodiscard]] int size() const noexcept { return static_cast<int>(workers_.size()) + 1; }

  template <class F>
  void parallel_for(std::size_t n, F&& fn) {
    if (n == 0) return;
    if (workers_.empty() || n == 1) {
      for (std::size_t i = 0; i < n; ++i) fn(i, 0);
      return;
    }
    using Fn = std::remove_reference_t<F>;
    run(
        n, [](void* ctx, std::size_t i, int worker) { (*static_cast<Fn*>(ctx))(i, worker); }, &fn);
  }

 private:
  using Body = void (*)(void* ctx, std::size_t i, int worker);
  void run(std::size_t n, Body body, void* ctx);
  void work(int worker);  // claims indices of the current job until none is left
  void loop(int worker);  // a pool thread: waits for jobs
  void fail(std::size_t i, std::exception_ptr e);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;  // a new job (or shutdown)
  std::condition_variable done_;  // a pool thread finished its part of the job
  std::uint64_t generation_ = 0;  // job counter, guarded by mutex_
  bool stop_ = false;
  int wanted_ = 0;  // pool threads the current job takes (min(n - 1, pool threads); closed to joined_ once
                    // the caller has run out of indices)
  int joined_ = 0;  // pool threads that took part in it so far
  int busy_ = 0;    // pool threads still inside the current job
  // The current job (written by run() under mutex_ before the threads are woken).
  Body body_ = nullptr;
  void* ctx_ = nullptr;
  std::size_t n_ = 0;
  std::atomic<std::size_t> next_{0};  // next unclaimed index
  std::atomic<bool> failed_{false};   // a call threw: claim no more
  std::size_t failed_index_ = 0;      // guarded by mutex_, as error_
  std::exception_ptr error_;
};

}  // namespace esvo
