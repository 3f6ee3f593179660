// SPDX-License-Identifier: GPL-3.0-or-later
#include "skinkit/skeleton.hpp"

#include <gtest/gtest.h>

#include "skinkit/error.hpp"
#include "test_util.hpp"

namespace skinkit {
namespace {

TEST(Skeleton, LocalToModelComposesAlongTheChain) {
  const std::vector<int32_t> parents = {-1, 0, 1};
  const glm::dmat4 t = glm::translate(glm::dmat4(1.0), glm::dvec3(0, 1, 0));
  const glm::dmat4 r = test::rotation(M_PI / 2, {0, 0, 1});
  const glm::dmat4 local[3] = {r, t * r, t};
  glm::dmat4 model[3];
  local_to_model(parents, local, model);
  // The tip of the chain: r * (t r) * t applied to the origin.
  const glm::dvec4 tip = model[2] * glm::dvec4(0, 0, 0, 1);
  const glm::dvec4 expected = r * t * r * t * glm::dvec4(0, 0, 0, 1);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(tip[i], expected[i], 1e-12);
  // The root is its own local matrix.
  EXPECT_EQ(model[0], r);
}

TEST(Skeleton, SkinningMatrixOfRestPoseIsIdentity) {
  const glm::dmat4 rest = glm::translate(glm::dmat4(1.0), glm::dvec3(1, 2, 3)) *
                          test::rotation(0.7, {1, 1, 0});
  const glm::dmat4 inv = glm::inverse(rest);
  glm::dmat4 s;
  skinning_matrices(1, &rest, &inv, &s);
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(s[c][r], c == r ? 1.0 : 0.0, 1e-12);
}

TEST(Skeleton, RowMajorRoundTripAndLayout) {
  double m16[16];
  for (int i = 0; i < 16; ++i) m16[i] = i;
  const glm::dmat4 m = load_row_major(m16);
  EXPECT_EQ(m[3][0], 3.0);  // row 0, column 3: the x translation
  double back[16];
  store_row_major(m, back);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(back[i], m16[i]);
}

TEST(Skeleton, ValidateRejectsBadParentsAndSingularRest) {
  Skeleton s;
  s.parents = {-1, 2, 0};
  s.rest_armature.assign(3, glm::dmat4(1.0));
  EXPECT_THROW(s.validate(), InvalidArgument);
  s.parents = {-1, 0, 1};
  EXPECT_NO_THROW(s.validate());
  s.rest_armature[1] = glm::dmat4(0.0);
  EXPECT_THROW(s.validate(), InvalidArgument);
}

}  // namespace
}  // namespace skinkit
