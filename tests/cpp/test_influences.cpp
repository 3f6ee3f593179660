// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/influences.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "skinkit/error.hpp"

namespace skinkit {
namespace {

PackedInfluences pack(const std::vector<int32_t>& offsets, const std::vector<int32_t>& bones,
                      const std::vector<float>& weights, int32_t num_bones, int32_t k) {
  SparseInfluences in;
  in.num_vertices = int32_t(offsets.size()) - 1;
  in.offsets = offsets.data();
  in.bones = bones.data();
  in.weights = weights.data();
  return pack_influences(in, num_bones, k, num_bones);
}

TEST(Influences, NormalizesSortsAndPartitionsUnity) {
  // vertex 0: three influences unnormalized; vertex 1: one; vertex 2: duplicate bone.
  const auto p = pack({0, 3, 4, 6}, {0, 1, 2, 1, 2, 2}, {0.2f, 0.6f, 0.2f, 0.5f, 0.3f, 0.3f}, 3, 0);
  ASSERT_EQ(p.per_vertex, 3);
  for (int v = 0; v < 3; ++v) {
    float sum = 0;
    for (int j = 0; j < 3; ++j) sum += p.weights[3 * v + j];
    EXPECT_NEAR(sum, 1.0f, 1e-6f) << "vertex " << v;
    for (int j = 1; j < 3; ++j) EXPECT_GE(p.weights[3 * v + j - 1], p.weights[3 * v + j]);
  }
  EXPECT_EQ(p.bones[0], 1);  // heaviest first
  EXPECT_FLOAT_EQ(p.weights[0], 0.6f);
  EXPECT_EQ(p.bones[3], 1);
  EXPECT_FLOAT_EQ(p.weights[3], 1.0f);
  EXPECT_EQ(p.bones[6], 2);  // duplicates summed
  EXPECT_FLOAT_EQ(p.weights[6], 1.0f);
  EXPECT_EQ(p.pruned_vertices, 0);
}

TEST(Influences, PrunesToTheKLargest) {
  const auto p = pack({0, 4}, {0, 1, 2, 3}, {0.1f, 0.4f, 0.3f, 0.2f}, 4, 2);
  ASSERT_EQ(p.per_vertex, 2);
  EXPECT_EQ(p.bones[0], 1);
  EXPECT_EQ(p.bones[1], 2);
  EXPECT_NEAR(p.weights[0], 0.4f / 0.7f, 1e-6f);
  EXPECT_NEAR(p.weights[1], 0.3f / 0.7f, 1e-6f);
  EXPECT_EQ(p.pruned_vertices, 1);
}

TEST(Influences, VertexWithoutUsableWeightGoesToTheRestSlot) {
  const auto p = pack({0, 0, 1}, {0}, {0.00005f}, 2, 0);
  ASSERT_EQ(p.per_vertex, 1);
  EXPECT_EQ(p.bones[0], 2);
  EXPECT_EQ(p.weights[0], 1.0f);
  EXPECT_EQ(p.bones[1], 2);
  EXPECT_EQ(p.rest_vertices, 2);
}

TEST(Influences, OrderOfInputDoesNotMatter) {
  const auto a = pack({0, 3}, {0, 1, 2}, {0.25f, 0.5f, 0.25f}, 3, 0);
  const auto b = pack({0, 3}, {2, 0, 1}, {0.25f, 0.25f, 0.5f}, 3, 0);
  EXPECT_EQ(a.bones, b.bones);
  EXPECT_EQ(a.weights, b.weights);
}

TEST(Influences, RejectsBadInputWithTheArgumentName) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  try {
    pack({0, 1}, {5}, {1.0f}, 2, 0);
    FAIL() << "out-of-range bone accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("bone_indices"), std::string::npos) << e.what();
  }
  try {
    pack({0, 1}, {0}, {nan}, 2, 0);
    FAIL() << "NaN weight accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("bone_weights"), std::string::npos) << e.what();
  }
  EXPECT_THROW(pack({0, 1}, {0}, {-0.5f}, 2, 0), InvalidArgument);
  EXPECT_THROW(pack({0, 2, 1}, {0, 0}, {1.0f, 1.0f}, 2, 0), InvalidArgument);
}

// The dense fast path (every vertex with the same count of entries, up to 8)
// gives exactly what the general path gives: the same input with one more
// zero-weight entry on the last vertex is no longer dense, and must pack to
// the same bits. Repeated bones, zero weights, ties, all-zero vertices,
// pruning (hard and smooth), any thread count.
TEST(Influences, DenseFastPathEqualsTheGeneralPathBitForBit) {
  std::mt19937 rng(3);
  for (int32_t e : {1, 2, 3, 4, 5, 8}) {
    const int32_t nv = 40000, nb = 6;  // few bones: many repeats
    std::vector<int32_t> offsets, bones;
    std::vector<float> weights;
    std::uniform_int_distribution<int32_t> bone(0, nb - 1);
    std::uniform_int_distribution<int> kind(0, 9);
    for (int32_t v = 0; v < nv; ++v) {
      offsets.push_back(int32_t(bones.size()));
      const bool all_zero = kind(rng) == 0;
      for (int32_t j = 0; j < e; ++j) {
        bones.push_back(bone(rng));
        const int c = kind(rng);
        weights.push_back(all_zero || c == 0 ? (c & 1 ? -0.0f : 0.0f)
                          : c < 3            ? 0.25f  // ties
                                             : std::uniform_real_distribution<float>(0, 2)(rng));
      }
    }
    offsets.push_back(int32_t(bones.size()));
    std::vector<int32_t> offsets2 = offsets, bones2 = bones;
    std::vector<float> weights2 = weights;
    bones2.push_back(0);
    weights2.push_back(0.0f);
    offsets2.back() += 1;
    for (int32_t k : {0, 2, 3})
      for (bool smooth : {false, true})
        for (int32_t threads : {1, 2}) {
          SparseInfluences a{nv, offsets.data(), bones.data(), weights.data()};
          SparseInfluences b{nv, offsets2.data(), bones2.data(), weights2.data()};
          const PackedInfluences pa = pack_influences(a, nb, k, nb, smooth, threads);
          const PackedInfluences pb = pack_influences(b, nb, k, nb, smooth, 1);
          ASSERT_EQ(pa.per_vertex, pb.per_vertex) << e;
          ASSERT_EQ(pa.pruned_vertices, pb.pruned_vertices) << e;
          ASSERT_EQ(pa.rest_vertices, pb.rest_vertices) << e;
          ASSERT_GT(pa.rest_vertices, 0);
          ASSERT_TRUE(std::equal(pa.bones.begin(), pa.bones.end(), pb.bones.begin())) << e;
          for (size_t i = 0; i < pa.weights.size(); ++i)
            ASSERT_EQ(std::memcmp(&pa.weights[i], &pb.weights[i], 4), 0)
                << "entries " << e << " k " << k << " smooth " << smooth << " slot " << i;
        }
  }
}

TEST(Influences, DenseInputNamesTheFirstBadEntryOnAnyThreadCount) {
  const int32_t nv = 100000;
  std::vector<int32_t> offsets(nv + 1), bones(2 * size_t(nv), 1);
  for (int32_t v = 0; v <= nv; ++v) offsets[v] = 2 * v;
  std::vector<float> weights(2 * size_t(nv), 0.5f);
  weights[2 * 70001 + 1] = -1.0f;
  bones[2 * 90000] = 7;
  for (int32_t threads : {1, 2, 4}) {
    SparseInfluences in{nv, offsets.data(), bones.data(), weights.data()};
    try {
      pack_influences(in, 2, 0, 2, false, threads);
      FAIL() << "accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("vertex 70001"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace skinkit
