// SPDX-License-Identifier: GPL-3.0-or-later
// The worker pool: every item once, any thread count; an exception in a
// chunk reaches the caller after all chunks finished, and the pool keeps
// working afterwards.
#include "skinkit/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace skinkit {
namespace {

TEST(Parallel, EveryItemOnceForAnyThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    std::vector<std::atomic<int>> hits(100000);
    parallel_for(100000, 1000, threads, [&](int64_t b, int64_t e) {
      for (int64_t i = b; i < e; ++i) hits[i]++;
    });
    for (auto& h : hits) ASSERT_EQ(h.load(), 1) << threads;
  }
}

TEST(Parallel, AnExceptionInAChunkReachesTheCallerAndThePoolStillWorks) {
  for (int64_t thrower : {0, 99999}) {  // the caller's chunk, and a worker's
    std::atomic<int64_t> done{0};
    EXPECT_THROW(parallel_for(100000, 1000, 2,
                              [&](int64_t b, int64_t e) {
                                if (b <= thrower && thrower < e) throw std::runtime_error("no");
                                done += e - b;
                              }),
                 std::runtime_error);
    // Two threads, two chunks of 50000; the thrower's chunk throws before
    // adding, so the other chunk, run to its end, is exactly what is done.
    EXPECT_EQ(done.load(), 50000);
    std::atomic<int64_t> after{0};
    parallel_for(100000, 1000, 2, [&](int64_t b, int64_t e) { after += e - b; });
    EXPECT_EQ(after.load(), 100000);
  }
}

TEST(Parallel, BlocksAreFixedRangesEachRunOnceForAnyThreadCount) {
  const int64_t n = 100003, block = 640;
  for (int threads : {1, 2, 3, 8}) {
    std::vector<std::atomic<int>> hits(n);
    std::atomic<int> bad_ranges{0};
    parallel_for_blocks(n, block, 1000, threads, [&](int64_t b, int64_t e) {
      // Single-threaded runs may take [0, n) at once; otherwise exactly one block.
      if (!(b == 0 && e == n) && (b % block != 0 || e != std::min(n, b + block))) ++bad_ranges;
      for (int64_t i = b; i < e; ++i) hits[i]++;
    });
    EXPECT_EQ(bad_ranges.load(), 0) << threads;
    for (auto& h : hits) ASSERT_EQ(h.load(), 1) << threads;
  }
  // Below 2 * min_per_thread: the calling thread alone, one call.
  std::atomic<int> calls{0};
  parallel_for_blocks(1500, 64, 1000, 4, [&](int64_t b, int64_t e) {
    EXPECT_EQ(b, 0);
    EXPECT_EQ(e, 1500);
    ++calls;
  });
  EXPECT_EQ(calls.load(), 1);
}

TEST(Parallel, AnExceptionInABlockReachesTheCallerAfterTheOthers) {
  std::atomic<int64_t> done{0};
  EXPECT_THROW(parallel_for_blocks(100000, 1000, 1000, 2,
                                   [&](int64_t b, int64_t e) {
                                     if (b == 50000) throw std::runtime_error("no");
                                     done += e - b;
                                   }),
               std::runtime_error);
  EXPECT_EQ(done.load(), 99000);  // every other block still ran
  std::atomic<int64_t> after{0};
  parallel_for_blocks(100000, 1000, 1000, 2, [&](int64_t b, int64_t e) { after += e - b; });
  EXPECT_EQ(after.load(), 100000);
}

}  // namespace
}  // namespace skinkit
