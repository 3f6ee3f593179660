// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/parallel.hpp"

#include <algorithm>
#include <condition_variable>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace skinkit {
namespace {

// Workers wait for a generation number to change, run their chunk of the
// current job, and count down. The caller runs chunk 0 itself.
class Pool {
 public:
  static Pool& instance() {
    static Pool pool;
    return pool;
  }

  void run(int64_t n, int32_t chunks, const std::function<void(int64_t, int64_t)>& fn) {
    std::lock_guard<std::mutex> serial(run_mutex_);  // one job at a time
    ensure_workers(chunks - 1);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = &fn;
      n_ = n;
      chunks_ = chunks;
      pending_ = chunks - 1;
      ++generation_;
    }
    wake_.notify_all();
    run_chunk(0);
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

  void run_chunk(int32_t index) {
    const int64_t begin = n_ * index / chunks_;
    const int64_t end = n_ * (index + 1) / chunks_;
    if (begin >= end) return;
    try {
      (*fn_)(begin, end);
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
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
      run_chunk(index);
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
  return std::clamp(static_cast<int32_t>(std::thread::hardware_concurrency()), 1, kMaxThreads);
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
  Pool::instance().run(n, chunks, fn);
}

}  // namespace skinkit
