// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace skinkit {
namespace {

// Workers wait for a generation number to change, take part in the current
// job, and count down. A static job (parallel_for) gives participant i chunk
// i; a dynamic one (parallel_for_blocks) has every participant, the caller
// first, claim the next fixed-size block until none is left, so a thread the
// system runs late (other processes on the cores, a slow wake-up) costs only
// the blocks it did not take.
class Pool {
 public:
  static Pool& instance() {
    static Pool pool;
    return pool;
  }

  // participants: threads taking part, the caller included; grain > 0: the
  // dynamic block size, 0: one static chunk per participant.
  void run(int64_t n, int32_t participants, int64_t grain,
           const std::function<void(int64_t, int64_t)>& fn) {
    std::lock_guard<std::mutex> serial(run_mutex_);  // one job at a time
    ensure_workers(participants - 1);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = &fn;
      n_ = n;
      chunks_ = participants;
      grain_ = grain;
      next_.store(0, std::memory_order_relaxed);
      pending_ = participants - 1;
      ++generation_;
    }
    wake_.notify_all();
    take_part(0);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    fn_ = nullptr;
    // A chunk that threw (out of memory, say): rethrown here, on the
    // caller's thread, once every chunk has finished.
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }

  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      ++generation_;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }

 private:
  void ensure_workers(int32_t count) {
    while (static_cast<int32_t>(workers_.size()) < count) {
      const int32_t index = static_cast<int32_t>(workers_.size()) + 1;
      uint64_t seen;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        seen = generation_;
      }
      workers_.emplace_back([this, index, seen] { work(index, seen); });
    }
  }

  void run_range(int64_t begin, int64_t end) {
    if (begin >= end) return;
    try {
      (*fn_)(begin, end);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
  }

  void take_part(int32_t index) {
    if (grain_ <= 0) {
      run_range(n_ * index / chunks_, n_ * (index + 1) / chunks_);
      return;
    }
    for (;;) {
      const int64_t block = next_.fetch_add(1, std::memory_order_relaxed);
      const int64_t begin = block * grain_;
      if (begin >= n_) return;
      run_range(begin, std::min(n_, begin + grain_));
    }
  }

  void work(int32_t index, uint64_t seen) {
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return generation_ != seen; });
        seen = generation_;
        if (stop_) return;
        if (index >= chunks_) continue;  // this job needs fewer threads
      }
      take_part(index);
      std::lock_guard<std::mutex> lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::mutex run_mutex_;
  std::mutex error_mutex_;
  std::exception_ptr error_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;
  const std::function<void(int64_t, int64_t)>* fn_ = nullptr;
  int64_t n_ = 0;
  int32_t chunks_ = 1;
  int64_t grain_ = 0;
  // Next dynamic block; on its own cache line, away from what workers read.
  alignas(64) std::atomic<int64_t> next_{0};
  int32_t pending_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
};

}  // namespace

int32_t default_thread_count() {
  if (const char* env = std::getenv("SKINKIT_THREADS")) {
    const long v = std::strtol(env, nullptr, 10);
    if (v >= 1) return static_cast<int32_t>(std::min<long>(v, kMaxThreads));
  }
  // Once: glibc's hardware_concurrency() reads /sys on every call (an open,
  // a read and a close, several microseconds of a small mesh's frame).
  static const int32_t cores =
      std::clamp(static_cast<int32_t>(std::thread::hardware_concurrency()), 1, kMaxThreads);
  return cores;
}

void parallel_for(int64_t n, int64_t min_chunk, int32_t threads,
                  const std::function<void(int64_t, int64_t)>& fn) {
  if (n <= 0) return;
  threads = threads <= 0 ? default_thread_count() : std::min(threads, kMaxThreads);
  const int64_t by_size = std::max<int64_t>(1, n / std::max<int64_t>(1, min_chunk));
  const int32_t chunks = static_cast<int32_t>(std::min<int64_t>(threads, by_size));
  if (chunks <= 1) {
    fn(0, n);  // exceptions propagate to the caller as they are
    return;
  }
  Pool::instance().run(n, chunks, 0, fn);
}

void parallel_for_blocks(int64_t n, int64_t block, int64_t min_per_thread, int32_t threads,
                         const std::function<void(int64_t, int64_t)>& fn) {
  if (n <= 0) return;
  block = std::max<int64_t>(1, block);
  threads = threads <= 0 ? default_thread_count() : std::min(threads, kMaxThreads);
  const int64_t blocks = (n + block - 1) / block;
  const int64_t by_size = std::max<int64_t>(1, n / std::max<int64_t>(1, min_per_thread));
  const int32_t participants =
      static_cast<int32_t>(std::min<int64_t>({threads, by_size, blocks}));
  if (participants <= 1) {
    fn(0, n);
    return;
  }
  Pool::instance().run(n, participants, block, fn);
}

}  // namespace skinkit
