// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/influences.hpp"

#include <cmath>
#include <limits>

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

}  // namespace
}  // namespace skinkit
