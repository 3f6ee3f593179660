// SPDX-License-Identifier: GPL-3.0-or-later
// The threaded paths through the C ABI, for ThreadSanitizer (scripts/harden.sh
// runs these under it) as much as for their results: the persistent pool at
// 1, 2 and 4 threads, skinkit_configure changing the count between calls,
// and distinct handles used from several threads at once (skinkit_c.h: only
// concurrent calls on the same handle are not allowed). Each threaded result
// must be the single-threaded one, bit for bit.
#include "skinkit_c.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "test_util.hpp"

namespace {

using skinkit::test::Tube;

// Triangles of make_tube's ring grid.
std::vector<int32_t> tube_triangles(int rings, int segments) {
  std::vector<int32_t> t;
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int32_t a = r * segments + s, b = r * segments + (s + 1) % segments;
      const int32_t c = a + segments, d = b + segments;
      t.insert(t.end(), {a, b, d, a, d, c});
    }
  return t;
}

struct Scene {
  int rings, segments;
  Tube tube;
  std::vector<double> bind, pose;
  std::vector<float> tangents, factors, centers;

  Scene(int rings_, int segments_) : rings(rings_), segments(segments_) {
    tube = skinkit::test::make_tube(rings, segments);
    bind = skinkit::test::row_major({glm::dmat4(1.0), glm::dmat4(1.0)});
    const glm::dmat4 bend = skinkit::test::rotation(0.9, {1, 0.2, 0}, {0, 0, 1.0});
    const glm::dmat4 scaled = glm::scale(bend, glm::dvec3(1.0, 1.3, 1.0));
    pose = skinkit::test::row_major({glm::dmat4(1.0), scaled});
    const size_t n = size_t(tube.num_vertices);
    tangents.resize(3 * n);
    factors.resize(n);
    centers.resize(3 * n);
    for (size_t v = 0; v < n; ++v) {
      tangents[3 * v] = -tube.normals[3 * v + 1];
      tangents[3 * v + 1] = tube.normals[3 * v];
      factors[v] = float(v % 7) / 6.0f;
      centers[3 * v + 2] = tube.positions[3 * v + 2];  // on the axis
    }
  }

  skinkit_skin* bind_skin() const {
    skinkit_skin* skin = nullptr;
    EXPECT_EQ(skinkit_skin_create(tube.num_vertices, tube.positions.data(), tube.normals.data(), 2,
                                  bind.data(), tube.offsets.data(), tube.bones.data(),
                                  tube.weights.data(), 0, 0, &skin),
              SKINKIT_OK)
        << skinkit_last_error();
    EXPECT_EQ(skinkit_skin_set_blend_factors(skin, tube.num_vertices, factors.data()), SKINKIT_OK);
    EXPECT_EQ(skinkit_skin_set_centers(skin, tube.num_vertices, centers.data()), SKINKIT_OK);
    return skin;
  }
};

struct Frame {
  std::vector<float> p, n, t;
  bool operator==(const Frame& o) const { return p == o.p && n == o.n && t == o.t; }
};

Frame deform(skinkit_skin* skin, const Scene& s, int32_t method, uint32_t flags) {
  const size_t n3 = 3 * size_t(s.tube.num_vertices);
  Frame f{std::vector<float>(n3), std::vector<float>(n3), std::vector<float>(n3)};
  EXPECT_EQ(skinkit_skin_deform(skin, method, 2, s.pose.data(), nullptr, nullptr, nullptr, flags,
                                f.p.data(), f.n.data(), s.tangents.data(), f.t.data()),
            SKINKIT_OK)
      << skinkit_last_error();
  return f;
}

constexpr int32_t kMethods[] = {SKINKIT_METHOD_LBS, SKINKIT_METHOD_DQS, SKINKIT_METHOD_BLEND,
                                SKINKIT_METHOD_COR};

// Resets the process-wide settings whatever a test left.
struct Defaults {
  ~Defaults() { skinkit_configure(0, -1); }
};

TEST(Concurrency, DeformOnOneTwoAndFourThreadsGivesTheSameBits) {
  Defaults defaults;
  const Scene s(700, 100);  // 70000 vertices: 4 chunks of the pool (16384 each at least)
  skinkit_skin* skin = s.bind_skin();
  for (int32_t method : kMethods)
    for (uint32_t flags : {0u, uint32_t(SKINKIT_DEFORM_DQS_SCALE_PIVOT)}) {
      ASSERT_EQ(skinkit_configure(1, -1), SKINKIT_OK);
      const Frame one = deform(skin, s, method, flags);
      for (int32_t threads : {2, 4})
        for (int repeat = 0; repeat < 2; ++repeat) {
          ASSERT_EQ(skinkit_configure(threads, -1), SKINKIT_OK);
          EXPECT_TRUE(deform(skin, s, method, flags) == one)
              << "method " << method << " flags " << flags << " threads " << threads;
        }
    }
  skinkit_skin_destroy(skin);
}

TEST(Concurrency, ConfigureBetweenDeformsChangesTheThreadCount) {
  Defaults defaults;
  const Scene s(400, 100);  // 40000 vertices
  skinkit_skin* skin = s.bind_skin();
  ASSERT_EQ(skinkit_configure(1, -1), SKINKIT_OK);
  const Frame want = deform(skin, s, SKINKIT_METHOD_DQS, 0);
  for (int32_t threads : {4, 1, 2, 3, 0, 4, 2, 1, 4}) {
    ASSERT_EQ(skinkit_configure(threads, -1), SKINKIT_OK);
    int32_t got = -1;
    ASSERT_EQ(skinkit_runtime_info(nullptr, &got), SKINKIT_OK);
    if (threads > 0) EXPECT_EQ(got, threads);
    EXPECT_TRUE(deform(skin, s, SKINKIT_METHOD_DQS, 0) == want) << threads << " threads";
  }
  skinkit_skin_destroy(skin);
}

TEST(Concurrency, AHugeThreadCountIsCappedNotStarted) {
  // The pool keeps every thread it starts: a request for 100000 must not
  // try to start them (a failed start would be an internal error).
  Defaults defaults;
  const Scene s(400, 100);
  skinkit_skin* skin = s.bind_skin();
  ASSERT_EQ(skinkit_configure(1, -1), SKINKIT_OK);
  const Frame want = deform(skin, s, SKINKIT_METHOD_LBS, 0);
  ASSERT_EQ(skinkit_configure(100000, -1), SKINKIT_OK);
  int32_t got = -1;
  ASSERT_EQ(skinkit_runtime_info(nullptr, &got), SKINKIT_OK);
  EXPECT_EQ(got, 256);
  EXPECT_TRUE(deform(skin, s, SKINKIT_METHOD_LBS, 0) == want);
  skinkit_skin_destroy(skin);
}

TEST(Concurrency, DistinctHandlesDeformFromSeveralThreadsAtOnce) {
  Defaults defaults;
  ASSERT_EQ(skinkit_configure(2, -1), SKINKIT_OK);
  // One big skin (on the pool) and one small one (on the calling thread)
  // per thread, each thread deforming its own skins over and over.
  const Scene big(400, 100), small(12, 8);
  std::vector<Frame> want_big, want_small;
  {
    skinkit_skin* a = big.bind_skin();
    skinkit_skin* b = small.bind_skin();
    for (int32_t method : kMethods) {
      want_big.push_back(deform(a, big, method, 0));
      want_small.push_back(deform(b, small, method, SKINKIT_DEFORM_DQS_SCALE_PIVOT));
    }
    skinkit_skin_destroy(a);
    skinkit_skin_destroy(b);
  }
  constexpr int kThreads = 4, kRounds = 3;
  std::atomic<int> mismatches{0}, failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&] {
      skinkit_skin* a = big.bind_skin();
      skinkit_skin* b = small.bind_skin();
      const size_t n3 = 3 * size_t(big.tube.num_vertices), m3 = 3 * size_t(small.tube.num_vertices);
      std::vector<float> p(n3), n(n3), q(m3);
      for (int round = 0; round < kRounds; ++round)
        for (size_t i = 0; i < 4; ++i) {
          if (skinkit_skin_deform(a, kMethods[i], 2, big.pose.data(), nullptr, nullptr, nullptr, 0,
                                  p.data(), n.data(), nullptr, nullptr) != SKINKIT_OK ||
              skinkit_skin_deform(b, kMethods[i], 2, small.pose.data(), nullptr, nullptr, nullptr,
                                  SKINKIT_DEFORM_DQS_SCALE_PIVOT, q.data(), nullptr, nullptr,
                                  nullptr) != SKINKIT_OK)
            ++failures;
          if (p != want_big[i].p || n != want_big[i].n || q != want_small[i].p) ++mismatches;
        }
      skinkit_skin_destroy(a);
      skinkit_skin_destroy(b);
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(Concurrency, CorCentersAreTheSameBitsOnAnyThreadCountAndFromTwoThreads) {
  Defaults defaults;
  const Scene s(64, 40);  // 2560 vertices: chunks of 512
  const std::vector<int32_t> triangles = tube_triangles(s.rings, s.segments);
  const int32_t nt = int32_t(triangles.size() / 3);
  auto centers = [&](skinkit_skin* skin) {
    std::vector<float> c(3 * size_t(s.tube.num_vertices));
    int32_t fallback = -1;
    EXPECT_EQ(skinkit_skin_compute_centers(skin, nt, triangles.data(), 0.0f, c.data(), &fallback),
              SKINKIT_OK)
        << skinkit_last_error();
    return c;
  };
  skinkit_skin* skin = s.bind_skin();
  ASSERT_EQ(skinkit_configure(1, -1), SKINKIT_OK);
  const std::vector<float> want = centers(skin);
  for (int32_t threads : {2, 4}) {
    ASSERT_EQ(skinkit_configure(threads, -1), SKINKIT_OK);
    EXPECT_EQ(centers(skin), want) << threads << " threads";
  }
  // Two handles at once, each on the pool.
  skinkit_skin* other = s.bind_skin();
  std::vector<float> a, b;
  std::thread ta([&] { a = centers(skin); }), tb([&] { b = centers(other); });
  ta.join();
  tb.join();
  EXPECT_EQ(a, want);
  EXPECT_EQ(b, want);
  skinkit_skin_destroy(skin);
  skinkit_skin_destroy(other);
}

TEST(Concurrency, AutoWeightsSolveTheBonesInParallelWithTheSameBits) {
  Defaults defaults;
  const Scene s(64, 40);  // 2560 vertices: two chunks of the per-vertex loops
  const std::vector<int32_t> triangles = tube_triangles(s.rings, s.segments);
  const int32_t nv = s.tube.num_vertices, nt = int32_t(triangles.size() / 3), nb = 4, k = 3;
  std::vector<float> heads, tails;
  for (int b = 0; b < nb; ++b) {
    heads.insert(heads.end(), {0.0f, 0.0f, 0.5f * b});
    tails.insert(tails.end(), {0.0f, 0.0f, 0.5f * (b + 1)});
  }
  struct Weights {
    std::vector<int32_t> bones;
    std::vector<float> weights;
  };
  auto solve = [&] {
    Weights w{std::vector<int32_t>(size_t(nv) * k), std::vector<float>(size_t(nv) * k)};
    int32_t report[7];
    EXPECT_EQ(skinkit_auto_weights(nv, s.tube.positions.data(), nt, triangles.data(), nb,
                                   heads.data(), tails.data(), nullptr, k, 1, 0, w.bones.data(),
                                   w.weights.data(), report),
              SKINKIT_OK)
        << skinkit_last_error();
    return w;
  };
  ASSERT_EQ(skinkit_configure(1, -1), SKINKIT_OK);
  const Weights want = solve();
  for (int32_t threads : {2, 4}) {
    ASSERT_EQ(skinkit_configure(threads, -1), SKINKIT_OK);
    const Weights got = solve();
    EXPECT_EQ(got.bones, want.bones) << threads << " threads";
    EXPECT_EQ(got.weights, want.weights) << threads << " threads";
  }
  // Two solves at once, from two threads.
  Weights a, b;
  std::thread ta([&] { a = solve(); }), tb([&] { b = solve(); });
  ta.join();
  tb.join();
  EXPECT_EQ(a.weights, want.weights);
  EXPECT_EQ(b.weights, want.weights);
}

TEST(Concurrency, ApplyDeltasInParallelGivesTheSameBits) {
  Defaults defaults;
  const int32_t nv = 100000, count = 3;  // 300000 floats: 4 chunks of 65536
  std::vector<float> deltas(size_t(count) * 3 * nv), base(3 * size_t(nv));
  for (size_t i = 0; i < deltas.size(); ++i) deltas[i] = float(i % 101) * 0.01f;
  for (size_t i = 0; i < base.size(); ++i) base[i] = float(i % 37);
  const float weights[count] = {0.5f, 0.0f, -1.25f};
  auto apply = [&] {
    std::vector<float> out(base.size());
    EXPECT_EQ(skinkit_apply_deltas(count, nv, deltas.data(), weights, base.data(), out.data()),
              SKINKIT_OK);
    return out;
  };
  ASSERT_EQ(skinkit_configure(1, -1), SKINKIT_OK);
  const std::vector<float> want = apply();
  // The closed form, in double: out = base + sum_c weights[c] deltas[c].
  for (size_t i = 0; i < base.size(); ++i) {
    double ref = base[i];
    for (int32_t c = 0; c < count; ++c) ref += double(weights[c]) * deltas[c * base.size() + i];
    ASSERT_NEAR(want[i], ref, 1e-5 * (1.0 + std::abs(ref))) << "element " << i;
  }
  for (int32_t threads : {2, 4}) {
    ASSERT_EQ(skinkit_configure(threads, -1), SKINKIT_OK);
    EXPECT_EQ(apply(), want) << threads << " threads";
  }
}

}  // namespace
