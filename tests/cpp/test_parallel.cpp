// SPDX-License-Identifier: GPL-3.0-or-later
// The worker pool: every item once, any thread count; an exception in a
// chunk reaches the caller after all chunks finished, and the pool keeps
// working afterwards.
#include "skinkit/parallel.hpp"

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

}  // namespace
}  // namespace skinkit
