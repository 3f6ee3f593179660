// SPDX-License-Identifier: GPL-3.0-or-later
// The C ABI's contract: status codes and a thread-local message, never an
// exception; handles created and destroyed explicitly.
#include "skinkit_c.h"

#include <cmath>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "test_util.hpp"

namespace {

struct Fixture {
  skinkit::test::Tube tube = skinkit::test::make_tube();
  std::vector<double> bind = skinkit::test::row_major({glm::dmat4(1.0), glm::dmat4(1.0)});
  skinkit_skin* skin = nullptr;

  int32_t create(const int32_t* bones = nullptr) {
    return skinkit_skin_create(tube.num_vertices, tube.positions.data(), tube.normals.data(), 2,
                               bind.data(), tube.offsets.data(), bones ? bones : tube.bones.data(),
                               tube.weights.data(), 0, 0, &skin);
  }
  ~Fixture() { skinkit_skin_destroy(skin); }
};

TEST(CApi, VersionMatchesHeader) { EXPECT_EQ(skinkit_abi_version(), SKINKIT_ABI_VERSION); }

TEST(CApi, CreateInfoDeformAndSuccessClearsTheError) {
  Fixture f;
  ASSERT_EQ(skinkit_skin_info(nullptr, nullptr, nullptr, nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()), "");
  ASSERT_EQ(f.create(), SKINKIT_OK) << skinkit_last_error();
  EXPECT_STREQ(skinkit_last_error(), "");
  int32_t nv = 0, nb = 0, k = 0, pruned = -1, rest = -1;
  ASSERT_EQ(skinkit_skin_info(f.skin, &nv, &nb, &k, &pruned, &rest), SKINKIT_OK);
  EXPECT_EQ(nv, f.tube.num_vertices);
  EXPECT_EQ(nb, 2);
  EXPECT_EQ(k, 2);
  EXPECT_EQ(pruned, 0);
  EXPECT_EQ(rest, 0);
  std::vector<float> out(3 * nv), normals(3 * nv);
  for (int32_t method : {SKINKIT_METHOD_LBS, SKINKIT_METHOD_DQS}) {
    ASSERT_EQ(skinkit_skin_deform(f.skin, method, 2, f.bind.data(), nullptr, nullptr, nullptr, 0, out.data(),
                                  normals.data(), nullptr, nullptr),
              SKINKIT_OK);
    for (size_t i = 0; i < out.size(); ++i) EXPECT_NEAR(out[i], f.tube.positions[i], 1e-6f);
  }
}

TEST(CApi, BadIndicesAreAnInvalidArgumentNamingTheArgument) {
  Fixture f;
  std::vector<int32_t> bones = f.tube.bones;
  bones[3] = 7;
  EXPECT_EQ(f.create(bones.data()), SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(f.skin, nullptr);
  const std::string message = skinkit_last_error();
  EXPECT_NE(message.find("bone_indices"), std::string::npos) << message;
  EXPECT_NE(message.find("7"), std::string::npos) << message;
}

TEST(CApi, DeformErrorPaths) {
  Fixture f;
  ASSERT_EQ(f.create(), SKINKIT_OK);
  std::vector<float> out(3 * f.tube.num_vertices);
  // Wrong bone count.
  EXPECT_EQ(skinkit_skin_deform(f.skin, SKINKIT_METHOD_LBS, 1, f.bind.data(), nullptr, nullptr,
                                nullptr, 0, out.data(), nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()).find("pose_matrices"), std::string::npos);
  // Unknown method and flags.
  EXPECT_EQ(skinkit_skin_deform(f.skin, 42, 2, f.bind.data(), nullptr, nullptr, nullptr, 0, out.data(), nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skinkit_skin_deform(f.skin, 0, 2, f.bind.data(), nullptr, nullptr, nullptr, 8u, out.data(), nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  // NaN pose, singular object space, missing output.
  std::vector<double> nan_pose = f.bind;
  nan_pose[5] = std::nan("");
  EXPECT_EQ(skinkit_skin_deform(f.skin, 0, 2, nan_pose.data(), nullptr, nullptr, nullptr, 0, out.data(), nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  const double zero[16] = {0};
  EXPECT_EQ(skinkit_skin_deform(f.skin, 1, 2, f.bind.data(), zero, nullptr, nullptr, 0, out.data(), nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skinkit_skin_deform(f.skin, 0, 2, f.bind.data(), nullptr, nullptr, nullptr, 0, nullptr, nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skinkit_skin_deform(nullptr, 0, 2, f.bind.data(), nullptr, nullptr, nullptr, 0, out.data(), nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  // A failed call leaves the handle usable.
  EXPECT_EQ(skinkit_skin_deform(f.skin, 0, 2, f.bind.data(), nullptr, nullptr, nullptr, 0, out.data(), nullptr, nullptr, nullptr),
            SKINKIT_OK);
}

TEST(CApi, NullAndSingularBindInputs) {
  skinkit_skin* skin = nullptr;
  EXPECT_EQ(skinkit_skin_create(3, nullptr, nullptr, 0, nullptr, nullptr, nullptr, nullptr, 0, 0, &skin),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skin, nullptr);
  Fixture f;
  f.bind = skinkit::test::row_major({glm::dmat4(1.0), glm::dmat4(0.0)});
  EXPECT_EQ(f.create(), SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()).find("bind_matrices[1]"), std::string::npos);
  skinkit_skin_destroy(nullptr);  // must be a no-op
}

TEST(CApi, EmptyMeshBindsAndDeforms) {
  skinkit_skin* skin = nullptr;
  const int32_t offsets[1] = {0};
  const double bind[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  ASSERT_EQ(skinkit_skin_create(0, nullptr, nullptr, 1, bind, offsets, nullptr, nullptr, 0, 0, &skin),
            SKINKIT_OK);
  EXPECT_EQ(skinkit_skin_deform(skin, 1, 1, bind, nullptr, nullptr, nullptr, 0, nullptr, nullptr, nullptr, nullptr), SKINKIT_OK);
  skinkit_skin_destroy(skin);
}

// The one-shot functions' input comparison: ranges of several of its 1 MB
// blocks on two threads, a difference anywhere (first byte, a block
// boundary, the last byte of a ragged end) is found.
TEST(CApi, EqualBytesFindsADifferenceAnywhere) {
  ASSERT_EQ(skinkit_configure(2, -1), SKINKIT_OK);
  const int64_t n = (5 << 20) + 77;
  std::vector<unsigned char> a(n), b;
  for (int64_t i = 0; i < n; ++i) a[i] = static_cast<unsigned char>(i * 131 + 7);
  b = a;
  int32_t equal = -1;
  ASSERT_EQ(skinkit_equal_bytes(a.data(), b.data(), n, &equal), SKINKIT_OK);
  EXPECT_EQ(equal, 1);
  for (int64_t at : {int64_t(0), int64_t(1 << 20) - 1, int64_t(1 << 20), int64_t(3 << 20) + 5,
                     n - 1}) {
    b[at] ^= 0x80;
    equal = -1;
    ASSERT_EQ(skinkit_equal_bytes(a.data(), b.data(), n, &equal), SKINKIT_OK);
    EXPECT_EQ(equal, 0) << "a difference at byte " << at;
    b[at] ^= 0x80;
  }
  equal = -1;
  EXPECT_EQ(skinkit_equal_bytes(nullptr, nullptr, 0, &equal), SKINKIT_OK);
  EXPECT_EQ(equal, 1);
  EXPECT_EQ(skinkit_equal_bytes(a.data(), nullptr, 4, &equal), SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skinkit_equal_bytes(a.data(), b.data(), -1, &equal), SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skinkit_equal_bytes(a.data(), b.data(), 4, nullptr), SKINKIT_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(skinkit_configure(0, -1), SKINKIT_OK);
}

TEST(CApi, ErrorMessageIsThreadLocal) {
  Fixture f;
  EXPECT_EQ(skinkit_skin_info(nullptr, nullptr, nullptr, nullptr, nullptr, nullptr),
            SKINKIT_ERROR_INVALID_ARGUMENT);
  std::string other;
  std::thread([&] { other = skinkit_last_error(); }).join();
  EXPECT_EQ(other, "");
  EXPECT_NE(std::string(skinkit_last_error()), "");
}

TEST(CApi, LocalToModelAndSkinningMatrices) {
  const int32_t parents[2] = {-1, 0};
  const glm::dmat4 a = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 1, 0));
  const auto local = skinkit::test::row_major({a, a});
  std::vector<double> model(32), skin(32);
  ASSERT_EQ(skinkit_local_to_model(2, parents, local.data(), model.data()), SKINKIT_OK);
  EXPECT_DOUBLE_EQ(model[16 + 7], 2.0);  // bone 1 at y = 2 (row 1, column 3)
  ASSERT_EQ(skinkit_skinning_matrices(2, model.data(), model.data(), skin.data()), SKINKIT_OK);
  for (int i = 0; i < 32; ++i) EXPECT_NEAR(skin[i], (i % 16) % 5 == 0 ? 1.0 : 0.0, 1e-12);
  const int32_t bad[2] = {-1, 1};
  EXPECT_EQ(skinkit_local_to_model(2, bad, local.data(), model.data()), SKINKIT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skinkit_last_error()).find("parents"), std::string::npos);
}

}  // namespace
