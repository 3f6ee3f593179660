// SPDX-License-Identifier: GPL-3.0-or-later
// A small persistent worker pool for data-parallel loops. parallel_for splits
// [0, n) into contiguous chunks, one per thread, and runs fn(begin, end) on
// each; it returns when all are done. After the pool has started, a call
// allocates nothing, so it can sit on the per-frame path.
//
// Determinism: the split depends only on n and the thread count, and chunks
// never share outputs, so results do not depend on scheduling.
#pragma once

#include <cstdint>
#include <functional>

namespace skinkit {

// Threads used by parallel_for: the SKINKIT_THREADS environment variable if
// set (>= 1), else std::thread::hardware_concurrency(), at least 1.
// The most threads SkinKit runs: the pool keeps every thread it starts, and
// a huge request (configure, SKINKIT_THREADS) must not exhaust the process.
constexpr int32_t kMaxThreads = 256;

int32_t default_thread_count();

// Runs fn(begin, end) over [0, n) in at most `threads` chunks (threads <= 0:
// default_thread_count()), each at least `min_chunk` items (a short loop runs
// on the calling thread alone). fn runs concurrently with itself on disjoint
// ranges; if a chunk throws, the first exception is rethrown on the calling
// thread after every chunk has finished. Not reentrant: fn must not call
// parallel_for.
void parallel_for(int64_t n, int64_t min_chunk, int32_t threads,
                  const std::function<void(int64_t, int64_t)>& fn);

// Runs fn over the fixed blocks [i * block, min(n, (i + 1) * block)) of
// [0, n), each exactly once, on at most `threads` threads (<= 0: the
// default), and on the calling thread alone when n < 2 * min_per_thread.
// Threads claim the next block as they finish one (the caller takes part),
// so a thread that starts late or is preempted delays the call by a block at
// most, not by a whole share. Which thread runs a block varies from call to
// call, the blocks themselves do not: a fn whose results depend only on the
// range is deterministic. Exceptions and reentrancy as for parallel_for.
void parallel_for_blocks(int64_t n, int64_t block, int64_t min_per_thread, int32_t threads,
                         const std::function<void(int64_t, int64_t)>& fn);

}  // namespace skinkit
