// SPDX-License-Identifier: GPL-3.0-or-later
// Properties of the LBS and DQS kernels, through BoundSkin (bind once,
// deform per frame), against plain double-precision references.
#include "skinkit/bound_skin.hpp"

#include <cmath>

#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include "skinkit/error.hpp"
#include "test_util.hpp"

namespace skinkit {
namespace {

using test::make_tube;
using test::rotation;
using test::row_major;

// Bones of the tube: bone 0 at the origin, bone 1 at z = 1, both along +Z.
std::vector<glm::dmat4> tube_bind() {
  const glm::dmat4 to_y_up = rotation(-M_PI / 2, {1, 0, 0});  // Blender bones point along +Y
  return {to_y_up, glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0, 1)) * to_y_up};
}

BoundSkin bind_tube(const test::Tube& t, const std::vector<glm::dmat4>& bind, int k = 0) {
  const auto bind_rm = row_major(bind);
  BindDesc d;
  d.num_vertices = t.num_vertices;
  d.rest_positions = t.positions.data();
  d.rest_normals = t.normals.data();
  d.num_bones = int32_t(bind.size());
  d.bind_matrices = bind_rm.data();
  d.influences = {t.num_vertices, t.offsets.data(), t.bones.data(), t.weights.data()};
  d.max_influences = k;
  return BoundSkin(d);
}

struct Frame {
  std::vector<float> positions, normals;
};

Frame deform(BoundSkin& skin, Method m, const std::vector<glm::dmat4>& pose,
             const glm::dmat4* pre = nullptr, const glm::dmat4* post = nullptr) {
  Frame f;
  f.positions.resize(3 * skin.num_vertices());
  f.normals.resize(3 * skin.num_vertices());
  const auto pose_rm = row_major(pose);
  double pre16[16], post16[16];
  if (pre) store_row_major(*pre, pre16);
  if (post) store_row_major(*post, post16);
  DeformDesc d;
  d.method = m;
  d.num_bones = int32_t(pose.size());
  d.pose_matrices = pose_rm.data();
  d.object_to_armature = pre ? pre16 : nullptr;
  d.armature_to_object = post ? post16 : nullptr;
  d.out_positions = f.positions.data();
  d.out_normals = skin.has_normals() ? f.normals.data() : nullptr;
  skin.deform(d);
  return f;
}

glm::dvec3 at(const std::vector<float>& a, int v) {
  return {a[3 * v], a[3 * v + 1], a[3 * v + 2]};
}

// Reference LBS, Blender's formula in double: co = pre p;
// co += sum_i w_i (S_i co - co) / W; p' = post co.
glm::dvec3 reference_lbs(const test::Tube& t, int v, const std::vector<glm::dmat4>& skin,
                         const glm::dmat4& pre, const glm::dmat4& post) {
  const glm::dvec3 co = glm::dvec3(pre * glm::dvec4(at(t.positions, v), 1.0));
  glm::dvec3 d(0.0);
  double total = 0;
  for (int j = t.offsets[v]; j < t.offsets[v + 1]; ++j) {
    const double w = t.weights[j];
    d += w * (glm::dvec3(skin[t.bones[j]] * glm::dvec4(co, 1.0)) - co);
    total += w;
  }
  return glm::dvec3(post * glm::dvec4(co + d / total, 1.0));
}

// Reference DQS in double with the heaviest-influence sign pivot.
glm::dvec3 reference_dqs(const test::Tube& t, int v, const std::vector<glm::dmat4>& skin,
                         const glm::dmat4& pre, const glm::dmat4& post) {
  int pivot = t.offsets[v];
  for (int j = t.offsets[v]; j < t.offsets[v + 1]; ++j)
    if (t.weights[j] > t.weights[pivot]) pivot = j;
  auto real_of = [&](int j) { return glm::normalize(glm::quat_cast(glm::dmat3(skin[t.bones[j]]))); };
  const glm::dquat qp = real_of(pivot);
  glm::dquat r(0, 0, 0, 0), d(0, 0, 0, 0);
  for (int j = t.offsets[v]; j < t.offsets[v + 1]; ++j) {
    glm::dquat q = real_of(j);
    const glm::dvec3 tr(skin[t.bones[j]][3]);
    const glm::dquat qd = 0.5 * (glm::dquat(0, tr.x, tr.y, tr.z) * q);
    const double w = glm::dot(q, qp) < 0 ? -t.weights[j] : t.weights[j];
    r = r + w * q;
    d = d + w * qd;
  }
  const double n = glm::length(r);
  r = r / n;
  d = d / n;
  const glm::dquat tq = 2.0 * (d * glm::conjugate(r));
  const glm::dvec3 co = glm::dvec3(pre * glm::dvec4(at(t.positions, v), 1.0));
  const glm::dvec3 moved = r * co + glm::dvec3(tq.x, tq.y, tq.z);
  return glm::dvec3(post * glm::dvec4(moved, 1.0));
}

// A bent, twisted pose of the two tube bones, and matching skinning matrices.
struct Pose {
  std::vector<glm::dmat4> pose, skin;
};

Pose bent_pose(const std::vector<glm::dmat4>& bind, double bend, double twist) {
  Pose p;
  const glm::dmat4 s0 = glm::translate(glm::dmat4(1.0), glm::dvec3(0.1, -0.2, 0.3)) *
                        rotation(0.3, {0, 1, 1});
  const glm::dmat4 s1 = s0 * rotation(bend, {1, 0, 0}, {0, 0, 1}) * rotation(twist, {0, 0, 1});
  p.skin = {s0, s1};
  p.pose = {s0 * bind[0], s1 * bind[1]};
  return p;
}

glm::dmat4 messy_space() {
  return glm::translate(glm::dmat4(1.0), glm::dvec3(3, -2, 1)) * rotation(0.4, {0.2, 1, -0.3}) *
         glm::scale(glm::dmat4(1.0), glm::dvec3(1.0, 1.7, 0.6));
}

TEST(Skinning, RestPoseGivesRestPositionsAndNormals) {
  const auto t = make_tube();
  const auto bind = tube_bind();
  auto skin = bind_tube(t, bind);
  const glm::dmat4 pre = messy_space(), post = glm::inverse(pre);
  for (Method m : {Method::kLBS, Method::kDQS}) {
    const Frame f = deform(skin, m, bind, &pre, &post);
    for (size_t i = 0; i < t.positions.size(); ++i) {
      EXPECT_NEAR(f.positions[i], t.positions[i], 1e-5f) << "method " << int(m);
      EXPECT_NEAR(f.normals[i], t.normals[i], 1e-5f) << "method " << int(m);
    }
  }
}

TEST(Skinning, OneBoneIsRigid) {
  const auto t = make_tube();
  const auto bind = tube_bind();
  std::vector<int32_t> offsets, bones;
  std::vector<float> weights;
  for (int v = 0; v <= t.num_vertices; ++v) offsets.push_back(v);
  bones.assign(t.num_vertices, 1);
  weights.assign(t.num_vertices, 1.0f);
  test::Tube rigid = t;
  rigid.offsets = offsets;
  rigid.bones = bones;
  rigid.weights = weights;
  auto skin = bind_tube(rigid, bind);
  const Pose p = bent_pose(bind, 1.1, 0.7);
  for (Method m : {Method::kLBS, Method::kDQS}) {
    const Frame f = deform(skin, m, p.pose);
    for (int v = 0; v < t.num_vertices; ++v) {
      const glm::dvec3 expected = glm::dvec3(p.skin[1] * glm::dvec4(at(t.positions, v), 1.0));
      const glm::dvec3 got = at(f.positions, v);
      EXPECT_LT(glm::length(got - expected), 2e-6) << "vertex " << v << " method " << int(m);
    }
    // Distances between all pairs of a ring and the next one are kept.
    for (int v = 1; v < t.num_vertices; ++v) {
      const double rest = glm::length(at(t.positions, v) - at(t.positions, v - 1));
      const double posed = glm::length(at(f.positions, v) - at(f.positions, v - 1));
      EXPECT_NEAR(posed, rest, 2e-6);
    }
  }
}

TEST(Skinning, MatchesDoublePrecisionReferencesInBlenderSpaces) {
  const auto t = make_tube(16, 12);
  const auto bind = tube_bind();
  auto skin = bind_tube(t, bind);
  const glm::dmat4 pre = messy_space();
  const glm::dmat4 post = glm::inverse(pre) * rotation(0.2, {0, 0, 1});  // not pre^-1: objects moved
  const Pose p = bent_pose(bind, 1.3, 0.9);
  const Frame lbs = deform(skin, Method::kLBS, p.pose, &pre, &post);
  const Frame dqs = deform(skin, Method::kDQS, p.pose, &pre, &post);
  double max_lbs = 0, max_dqs = 0, max_diff = 0;
  for (int v = 0; v < t.num_vertices; ++v) {
    max_lbs = std::max(max_lbs, glm::length(at(lbs.positions, v) - reference_lbs(t, v, p.skin, pre, post)));
    max_dqs = std::max(max_dqs, glm::length(at(dqs.positions, v) - reference_dqs(t, v, p.skin, pre, post)));
    max_diff = std::max(max_diff, glm::length(at(lbs.positions, v) - at(dqs.positions, v)));
  }
  EXPECT_LT(max_lbs, 1e-5);
  EXPECT_LT(max_dqs, 1e-5);
  EXPECT_GT(max_diff, 1e-2) << "LBS and DQS should differ on a bent, twisted tube";
}

TEST(Skinning, DqsKeepsRadiusUnderTwistWhereLbsCollapses) {
  const auto t = make_tube(21, 16);
  const auto bind = tube_bind();
  auto skin = bind_tube(t, bind);
  // Pure rotation about the tube's axis (through the origin): every point's
  // distance to the axis is invariant under the DQS blend, not under LBS.
  std::vector<glm::dmat4> pose = {bind[0], rotation(2.8, {0, 0, 1}) * bind[1]};
  const Frame dqs = deform(skin, Method::kDQS, pose);
  const Frame lbs = deform(skin, Method::kLBS, pose);
  double min_lbs_radius = 1e9;
  for (int v = 0; v < t.num_vertices; ++v) {
    const glm::dvec3 r = at(t.positions, v), d = at(dqs.positions, v), l = at(lbs.positions, v);
    EXPECT_NEAR(glm::length(glm::dvec2(d)), glm::length(glm::dvec2(r)), 1e-6) << v;
    EXPECT_NEAR(d.z, r.z, 1e-6) << v;
    min_lbs_radius = std::min(min_lbs_radius, glm::length(glm::dvec2(l)));
  }
  EXPECT_LT(min_lbs_radius, 0.25 * 0.2) << "LBS should collapse (candy wrapper) at 160 degrees";
}

TEST(Skinning, DqsBlendsAlongTheShorterArc) {
  // Bones rotated +170 and -170 degrees about a Z axis through c: their
  // canonical quaternions have a negative dot product, so without the sign
  // rule the 50/50 blend would undo the rotation; along the shorter arc it is
  // 180 degrees about the same axis. The axis is off the origin so that the
  // dual parts (translations) count too. Bound with extra unused bones, the
  // same skin takes each of the kernels' three sign paths: entries signed per
  // pivot (small palettes, at least as many vertices as the palette has
  // pairs), a table of signs (at least as many influences as the table has
  // entries: 103^2 <= 5400 x 2), a dot product per influence. 5400 copies of
  // the vertex.
  constexpr int32_t nv = 5400;
  static_assert(103 * 103 <= 2 * nv);
  std::vector<float> p;
  std::vector<int32_t> offsets, bones;
  std::vector<float> weights;
  for (int32_t v = 0; v < nv; ++v) {
    p.insert(p.end(), {0.3f, 0.1f, 0.5f});
    offsets.push_back(2 * v);
    bones.insert(bones.end(), {0, 1});
    weights.insert(weights.end(), {0.5f, 0.5f});
  }
  offsets.push_back(2 * nv);
  const glm::dvec3 c(1.0, 2.0, 0.0);
  auto about_c = [&](double angle) {
    return glm::translate(glm::dmat4(1.0), c) * rotation(angle, {0, 0, 1}) *
           glm::translate(glm::dmat4(1.0), -c);
  };
  const double a = 170.0 * M_PI / 180.0;
  static_assert(2 + 1 <= BoundSkin::kMaxSignedPaletteSlots);
  static_assert(2 + 101 > BoundSkin::kMaxSignedPaletteSlots &&
                2 + 101 <= BoundSkin::kMaxSignTableSlots);
  static_assert(2 + 301 > BoundSkin::kMaxSignTableSlots);
  for (int32_t extra : {0, 100, 300}) {
    std::vector<glm::dmat4> rest(2 + extra, glm::dmat4(1.0)), pose = rest;
    pose[0] = about_c(a);
    pose[1] = about_c(-a);
    const auto bind = row_major(rest);
    BindDesc d;
    d.num_vertices = nv;
    d.rest_positions = p.data();
    d.num_bones = 2 + extra;
    d.bind_matrices = bind.data();
    d.influences = {nv, offsets.data(), bones.data(), weights.data()};
    BoundSkin skin(d);
    const Frame f = deform(skin, Method::kDQS, pose);
    for (int32_t v = 0; v < nv; ++v) {  // c + R(180) (p - c)
      EXPECT_NEAR(f.positions[3 * v], 1.7f, 1e-5f) << extra;
      EXPECT_NEAR(f.positions[3 * v + 1], 3.9f, 1e-5f) << extra;
      EXPECT_NEAR(f.positions[3 * v + 2], 0.5f, 1e-5f) << extra;
    }
  }
}

TEST(Skinning, NormalsStayOrthogonalToDeformedTangents) {
  const int rings = 14, segments = 10;
  const auto t = make_tube(rings, segments);
  const auto bind = tube_bind();
  auto skin = bind_tube(t, bind);
  const glm::dmat4 pre = messy_space(), post = glm::inverse(pre);
  const Pose p = bent_pose(bind, 1.2, 0.8);
  for (Method m : {Method::kLBS, Method::kDQS}) {
    const Frame f = deform(skin, m, p.pose, &pre, &post);
    for (int r = 0; r < rings; ++r)
      for (int s = 0; s < segments; ++s) {
        // The chord between a vertex's two ring neighbours is tangent at the
        // vertex, and all three share the same weights (weights vary along z).
        const int v = r * segments + s;
        const int prev = r * segments + (s + segments - 1) % segments;
        const int next = r * segments + (s + 1) % segments;
        const glm::dvec3 chord = glm::normalize(at(f.positions, next) - at(f.positions, prev));
        const glm::dvec3 n = at(f.normals, v);
        EXPECT_NEAR(glm::length(n), 1.0, 1e-5);
        EXPECT_NEAR(glm::dot(n, chord), 0.0, 1e-5) << "vertex " << v << " method " << int(m);
      }
  }
}

TEST(Skinning, OffsetsOutputIsDeformedMinusRest) {
  const auto t = make_tube();
  const auto bind = tube_bind();
  auto skin = bind_tube(t, bind);
  const Pose p = bent_pose(bind, 0.9, 0.4);
  const Frame full = deform(skin, Method::kDQS, p.pose);
  std::vector<float> offsets(t.positions.size());
  const auto pose_rm = row_major(p.pose);
  DeformDesc d;
  d.method = Method::kDQS;
  d.num_bones = 2;
  d.pose_matrices = pose_rm.data();
  d.output_offsets = true;
  d.out_positions = offsets.data();
  skin.deform(d);
  for (size_t i = 0; i < offsets.size(); ++i)
    EXPECT_NEAR(offsets[i], full.positions[i] - t.positions[i], 1e-6f);
}

TEST(Skinning, FrameRestPositionsReplaceTheBoundShape) {
  // A shape-keyed frame: skinning the frame's own rest shape (as Blender's
  // modifier does after shape keys) and offsets relative to it.
  const auto t = make_tube();
  const auto bind = tube_bind();
  auto skin = bind_tube(t, bind);
  std::vector<float> keyed = t.positions;
  for (size_t i = 0; i < keyed.size(); i += 3) keyed[i] *= 1.3f;
  const Pose p = bent_pose(bind, 1.0, 0.5);
  const auto pose_rm = row_major(p.pose);
  std::vector<float> out(keyed.size());
  for (Method m : {Method::kLBS, Method::kDQS}) {
    DeformDesc d;
    d.method = m;
    d.num_bones = 2;
    d.pose_matrices = pose_rm.data();
    d.rest_positions = keyed.data();
    d.output_offsets = true;
    d.out_positions = out.data();
    skin.deform(d);
    // Rebinding on the keyed shape gives the same deformation.
    test::Tube keyed_tube = t;
    keyed_tube.positions = keyed;
    auto rebound = bind_tube(keyed_tube, bind);
    const Frame f = deform(rebound, m, p.pose);
    for (size_t i = 0; i < out.size(); ++i)
      EXPECT_NEAR(out[i] + keyed[i], f.positions[i], 1e-5f) << "method " << int(m);
  }
}

TEST(Skinning, PruningKeepsTheHeaviestInfluences) {
  auto t = make_tube();
  const auto bind = tube_bind();
  auto pruned = bind_tube(t, bind, 1);
  EXPECT_EQ(pruned.influences_per_vertex(), 1);
  EXPECT_GT(pruned.pruned_vertices(), 0);
  // With one influence, every vertex follows its heaviest bone rigidly.
  const Pose p = bent_pose(bind, 1.0, 0.0);
  const Frame f = deform(pruned, Method::kLBS, p.pose);
  for (int v = 0; v < t.num_vertices; ++v) {
    int heaviest = t.offsets[v];
    for (int j = t.offsets[v]; j < t.offsets[v + 1]; ++j)
      if (t.weights[j] > t.weights[heaviest]) heaviest = j;
    const glm::dvec3 expected =
        glm::dvec3(p.skin[t.bones[heaviest]] * glm::dvec4(at(t.positions, v), 1.0));
    EXPECT_LT(glm::length(at(f.positions, v) - expected), 2e-6);
  }
}

TEST(Skinning, DeformRejectsWrongBoneCountAndNonFiniteMatrices) {
  const auto t = make_tube();
  const auto bind = tube_bind();
  auto skin = bind_tube(t, bind);
  std::vector<glm::dmat4> one = {bind[0]};
  EXPECT_THROW(deform(skin, Method::kLBS, one), InvalidArgument);
  std::vector<glm::dmat4> bad = bind;
  bad[1][3][0] = std::nan("");
  EXPECT_THROW(deform(skin, Method::kDQS, bad), InvalidArgument);
  // A bone scaled to nothing is a valid pose (rigs hide parts that way, and
  // Blender's modifier deforms it): DQS takes it, finite, like LBS where a
  // vertex has that bone alone (Methods.BonesScaledToNothingStayExactAndFinite).
  std::vector<glm::dmat4> flat = bind;
  flat[0] = glm::dmat4(0.0);
  flat[0][3][3] = 1.0;
  const Frame dqs = deform(skin, Method::kDQS, flat);
  const Frame lbs = deform(skin, Method::kLBS, flat);
  for (float x : dqs.positions) ASSERT_TRUE(std::isfinite(x));
  int alone = 0;
  for (int v = 0; v < t.num_vertices; ++v)
    if (t.offsets[v + 1] - t.offsets[v] == 1 && t.bones[t.offsets[v]] == 0) {
      EXPECT_LT(glm::length(at(dqs.positions, v) - at(lbs.positions, v)), 1e-6);
      ++alone;
    }
  EXPECT_GT(alone, 0);
}

}  // namespace
}  // namespace skinkit
