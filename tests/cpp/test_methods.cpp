// SPDX-License-Identifier: GPL-3.0-or-later
// Every method and kernel variant against double-precision references
// written independently here, plus the instruction-set builds against the
// scalar baseline and one thread against two.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <string>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include "skinkit/bound_skin.hpp"
#include "skinkit/dual_quaternion.hpp"
#include "skinkit/error.hpp"
#include "test_util.hpp"

namespace skinkit {
namespace {

using test::rotation;
using test::row_major;

constexpr int kBones = 5;

// Random vertices in a box, 1..4 influences each with random weights, and a
// per-vertex blend factor and center; unit normals with tangents
// perpendicular to them.
struct Scene {
  int32_t nv = 0;
  std::vector<float> positions, normals, tangents, factors, centers;
  std::vector<int32_t> offsets, bones;
  std::vector<float> weights;
  std::vector<glm::dmat4> bind, pose;
};

Scene make_scene(int32_t nv, bool scaled, uint32_t seed = 3) {
  Scene s;
  s.nv = nv;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_int_distribution<int> count(1, 4);
  for (int32_t v = 0; v < nv; ++v) {
    glm::dvec3 p(u(rng), u(rng), 2.0 * u(rng));
    glm::dvec3 n = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)) + glm::dvec3(0, 0, 0.01));
    glm::dvec3 t = glm::normalize(glm::cross(n, glm::dvec3(0.3, 0.5, 0.8)));
    for (int c = 0; c < 3; ++c) {
      s.positions.push_back(float(p[c]));
      s.normals.push_back(float(n[c]));
      s.tangents.push_back(float(t[c]));
      s.centers.push_back(float(p[c] * 0.5));
    }
    s.factors.push_back(float(0.5 + 0.5 * u(rng)));
    s.offsets.push_back(int32_t(s.bones.size()));
    std::vector<int> bones = {0, 1, 2, 3, 4};
    std::shuffle(bones.begin(), bones.end(), rng);
    const int k = count(rng);
    for (int j = 0; j < k; ++j) {
      s.bones.push_back(bones[j]);
      s.weights.push_back(float(0.05 + (u(rng) + 1.0)));
    }
  }
  s.offsets.push_back(int32_t(s.bones.size()));
  for (int b = 0; b < kBones; ++b) {
    // Bones along +Y (Blender's length axis) at z = b - 2, rotated a little.
    const glm::dmat4 rest = glm::translate(glm::dmat4(1.0), glm::dvec3(0.1 * b, 0, b - 2.0)) *
                            glm::rotate(glm::dmat4(1.0), 0.3 * b, glm::dvec3(0, 0, 1));
    s.bind.push_back(rest);
    glm::dmat4 pose = glm::translate(glm::dmat4(1.0), glm::dvec3(0.05 * b, -0.1 * b, 0.02)) *
                      rotation(0.4 * b - 0.7, {1.0, 0.2 * b, 0.3}, {0, 0, b - 2.0}) * rest;
    if (scaled && b % 2 == 1) {
      // Scale in the bone's own frame, non-uniform, and a little shear.
      glm::dmat4 local(1.0);
      local[0][0] = 1.3;
      local[1][1] = 0.7 + 0.1 * b;
      local[2][2] = 1.1;
      local[1][0] = 0.1;
      pose = pose * local;
    }
    s.pose.push_back(pose);
  }
  return s;
}

BoundSkin bind_scene(const Scene& s) {
  const auto bind_rm = row_major(s.bind);
  BindDesc d;
  d.num_vertices = s.nv;
  d.rest_positions = s.positions.data();
  d.rest_normals = s.normals.data();
  d.num_bones = kBones;
  d.bind_matrices = bind_rm.data();
  d.influences = {s.nv, s.offsets.data(), s.bones.data(), s.weights.data()};
  BoundSkin skin(d);
  skin.set_blend_factors(s.factors.data());
  skin.set_centers(s.centers.data());
  return skin;
}

struct Out {
  std::vector<float> p, n, t;
};

Out run(BoundSkin& skin, const Scene& s, Method m, DqsScale mode, const glm::dmat4& pre,
        int isa = -1, int threads = 0) {
  Out o;
  o.p.resize(3 * s.nv);
  o.n.resize(3 * s.nv);
  o.t.resize(3 * s.nv);
  const auto pose = row_major(s.pose);
  double pre16[16], post16[16];
  store_row_major(pre, pre16);
  store_row_major(glm::inverse(pre), post16);
  DeformDesc d;
  d.method = m;
  d.dqs_scale = mode;
  d.num_bones = kBones;
  d.pose_matrices = pose.data();
  d.object_to_armature = pre16;
  d.armature_to_object = post16;
  d.out_positions = o.p.data();
  d.out_normals = o.n.data();
  d.rest_tangents = s.tangents.data();
  d.out_tangents = o.t.data();
  d.isa = isa;
  d.threads = threads;
  skin.deform(d);
  return o;
}

// --- references, double precision ------------------------------------------

struct Infl {
  std::vector<std::pair<int, double>> bw;  // normalized, heaviest first
};

Infl influences_of(const Scene& s, int v) {
  Infl in;
  double total = 0;
  for (int j = s.offsets[v]; j < s.offsets[v + 1]; ++j) {
    in.bw.push_back({s.bones[j], s.weights[j]});
    total += s.weights[j];
  }
  for (auto& p : in.bw) p.second /= total;
  std::stable_sort(in.bw.begin(), in.bw.end(), [](auto& a, auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  return in;
}

glm::dvec3 pos(const Scene& s, int v) {
  return {s.positions[3 * v], s.positions[3 * v + 1], s.positions[3 * v + 2]};
}

glm::dvec3 apply(const glm::dmat4& m, glm::dvec3 p) { return glm::dvec3(m * glm::dvec4(p, 1.0)); }

// Blends rigid 4x4 maps as dual quaternions, signs against the first (the
// heaviest), and returns the rigid map of the normalized blend.
glm::dmat4 blend_rigid(const std::vector<std::pair<glm::dmat4, double>>& maps) {
  glm::dquat r0 = glm::quat_cast(glm::dmat3(maps[0].first));
  glm::dquat real(0, 0, 0, 0), dual(0, 0, 0, 0);
  for (const auto& [m, w] : maps) {
    glm::dquat q = glm::quat_cast(glm::dmat3(m));
    if (glm::dot(q, r0) < 0) q = -q;
    const glm::dvec3 t(m[3]);
    const glm::dquat d = 0.5 * (glm::dquat(0, t.x, t.y, t.z) * q);
    real += w * q;
    dual += w * d;
  }
  const double len = glm::length(real);
  real = real / len;
  dual = dual / len;
  const glm::dquat tq = 2.0 * dual * glm::conjugate(real);
  glm::dmat4 out = glm::dmat4(glm::mat3_cast(real));
  out[3] = glm::dvec4(tq.x, tq.y, tq.z, 1.0);
  return out;
}

// Blender 3.4's split of a bone's map for DQS (mat4_to_dquat): unless B =
// pose rest^-1 is a rotation, the pose matrix is orthogonalized keeping its
// Y axis (orthogonalize_m4(m, 1): Y normalized, X made orthogonal to it in
// the X-Y plane, Z = X x Y), with the pose's head; rigid = that frame rest^-1
// and scale = rest frame^-1 pose rest^-1, so B = rigid scale. Written here by
// Gram-Schmidt, independently of the library's split_rigid_scale. (On a
// rotation B the frame is the pose itself, so one formula serves both.)
struct Split {
  glm::dmat4 rigid, scale;
};

Split blender_split(const glm::dmat4& rest, const glm::dmat4& pose) {
  const glm::dvec3 y = glm::normalize(glm::dvec3(pose[1]));
  const glm::dvec3 x0(pose[0]);
  const glm::dvec3 x = glm::normalize(x0 - glm::dot(x0, y) * y);
  const glm::dvec3 z = glm::cross(x, y);
  glm::dmat4 frame(glm::dvec4(x, 0.0), glm::dvec4(y, 0.0), glm::dvec4(z, 0.0), pose[3]);
  return {frame * glm::inverse(rest), rest * glm::inverse(frame) * pose * glm::inverse(rest)};
}

glm::dvec3 reference(const Scene& s, int v, Method m, DqsScale mode, const glm::dmat4& pre) {
  const glm::dmat4 post = glm::inverse(pre);
  const Infl in = influences_of(s, v);
  const glm::dvec3 p = pos(s, v), a = apply(pre, p);
  auto B = [&](int b) { return s.pose[b] * glm::inverse(s.bind[b]); };
  glm::dvec3 lbs(0.0);
  for (auto [b, w] : in.bw) lbs += w * apply(post * B(b) * pre, p);
  auto dqs = [&]() {
    std::vector<std::pair<glm::dmat4, double>> maps;
    glm::dmat4 sc(0.0);
    for (auto [b, w] : in.bw) {
      const Split split = blender_split(s.bind[b], s.pose[b]);
      if (mode == DqsScale::kTwoPhase) {
        maps.push_back({split.rigid, w});
      } else {
        // Blender 4: the rigid map with the bone's rotation that takes a to B a.
        glm::dmat4 t = split.rigid;
        t[3] = glm::dvec4(apply(B(b), a) - glm::dvec3(glm::dmat3(split.rigid) * a), 1.0);
        maps.push_back({t, w});
      }
      sc += w * split.scale;
    }
    const glm::dmat4 rigid = blend_rigid(maps);
    return mode == DqsScale::kTwoPhase ? apply(post * rigid * sc * pre, p) : apply(post * rigid, a);
  };
  switch (m) {
    case Method::kLBS: return lbs;
    case Method::kDQS: return dqs();
    case Method::kBlend: {
      const double f = s.factors[v];
      return (1 - f) * lbs + f * dqs();
    }
    case Method::kCOR: {
      const glm::dvec3 c(s.centers[3 * v], s.centers[3 * v + 1], s.centers[3 * v + 2]);
      const glm::dvec3 ca = apply(pre, c);
      std::vector<std::pair<glm::dmat4, double>> maps;
      glm::dmat4 sc(0.0);
      glm::dvec3 moved(0.0);
      for (auto [b, w] : in.bw) {
        const Split split = blender_split(s.bind[b], s.pose[b]);
        maps.push_back({split.rigid, w});
        sc += w * split.scale;
        moved += w * apply(B(b), ca);
      }
      const glm::dmat3 r(blend_rigid(maps));
      return apply(post, r * (glm::dmat3(sc) * (a - ca)) + moved);
    }
  }
  return {};
}

double max_error(const Scene& s, const Out& o, Method m, DqsScale mode, const glm::dmat4& pre) {
  double worst = 0;
  for (int v = 0; v < s.nv; ++v) {
    const glm::dvec3 r = reference(s, v, m, mode, pre);
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(o.p[3 * v + c] - r[c]));
  }
  return worst;
}

const Method kMethods[] = {Method::kLBS, Method::kDQS, Method::kBlend, Method::kCOR};

std::vector<glm::dmat4> spaces() {
  // A rigid mesh-to-armature map (bones folded into object space) and one
  // with object scale (the general kernels).
  return {rotation(0.7, {0.2, 1, 0.1}, {0.3, 0, 0}),
          glm::scale(glm::translate(glm::dmat4(1.0), glm::dvec3(0.2, 0.1, 0)),
                     glm::dvec3(1.5, 0.8, 1.2))};
}

TEST(Methods, MatchTheDoublePrecisionReferences) {
  for (bool scaled : {false, true}) {
    const Scene s = make_scene(603, scaled);  // 8-vertex blocks and a remainder
    BoundSkin skin = bind_scene(s);
    for (const glm::dmat4& pre : spaces())
      for (Method m : kMethods)
        for (DqsScale mode : {DqsScale::kTwoPhase, DqsScale::kPivot}) {
          const Out o = run(skin, s, m, mode, pre);
          EXPECT_LT(max_error(s, o, m, mode, pre), 2e-5)
              << "method " << int(m) << " mode " << int(mode) << " scaled " << scaled;
          EXPECT_EQ(skin.last_frame_scaled(), scaled && m != Method::kLBS);
        }
  }
}

TEST(Methods, ScaledBoneSplitIsRigidTimesScaleAboutTheRestHead) {
  const Scene s = make_scene(1, true);
  for (int b = 0; b < kBones; ++b) {
    const RigidScale split = split_rigid_scale(s.bind[b], s.pose[b]);
    const glm::dmat4 B = s.pose[b] * glm::inverse(s.bind[b]);
    const glm::dmat4 product = split.rigid * split.scale;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(product[i][j], B[i][j], 1e-12);
    const glm::dmat3 r(split.rigid);
    const glm::dmat3 rtr = glm::transpose(r) * r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(rtr[i][j], i == j ? 1.0 : 0.0, 1e-12);
    EXPECT_EQ(split.scaled, b % 2 == 1);
    const Split rule = blender_split(s.bind[b], s.pose[b]);  // Blender's documented split
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(split.rigid[i][j], rule.rigid[i][j], 1e-12);
    // The scale fixes the bone's rest head.
    const glm::dvec3 head(s.bind[b][3]);
    const glm::dvec3 moved = apply(split.scale, head);
    EXPECT_NEAR(glm::length(moved - head), 0.0, 1e-12);
  }
}

TEST(Methods, OneScaledBoneDeformsExactlyLikeItsMatrixInEveryMethod) {
  // Every vertex on bone 1 only: DQS, COR and BLEND must reproduce B p, in
  // both scale modes (a single influence leaves nothing to blend).
  Scene s = make_scene(200, true);
  for (int32_t v = 0; v < s.nv; ++v) {
    s.bones[s.offsets[v]] = 1;
    for (int j = s.offsets[v] + 1; j < s.offsets[v + 1]; ++j) s.weights[j] = 0.0f;
  }
  BoundSkin skin = bind_scene(s);
  for (Method m : kMethods)
    for (DqsScale mode : {DqsScale::kTwoPhase, DqsScale::kPivot}) {
      const Out o = run(skin, s, m, mode, glm::dmat4(1.0));
      const glm::dmat4 B = s.pose[1] * glm::inverse(s.bind[1]);
      for (int v = 0; v < s.nv; ++v) {
        const glm::dvec3 r = apply(B, pos(s, v));
        for (int c = 0; c < 3; ++c)
          ASSERT_NEAR(o.p[3 * v + c], r[c], 2e-5) << "method " << int(m) << " mode " << int(mode);
      }
    }
}

TEST(Methods, BonesScaledToNothingStayExactAndFinite) {
  // Scaling a bone to zero hides what it carries: a common rigging trick.
  // The split has no rotation left to keep on such a bone, yet must stay
  // exact (rigid * scale = B) and orthonormal, every method must deform,
  // vertices on that bone alone collapse where B puts them, and all
  // outputs stay finite, normals included.
  const glm::dmat4 rot = rotation(0.7, {0.3, 1.0, 0.2});
  const std::vector<glm::dvec3> scales = {
      {0, 0, 0}, {1, 0, 1}, {0, 1, 1}, {0, 1, 0}, {1, 1, 0}, {1e-12, 2, 1e-12}};
  for (const glm::dvec3& scale : scales) {
    Scene s = make_scene(300, true);
    s.pose[1] = s.pose[1] * rot * glm::scale(glm::dmat4(1.0), scale);
    const RigidScale split = split_rigid_scale(s.bind[1], s.pose[1]);
    const glm::dmat4 B = s.pose[1] * glm::inverse(s.bind[1]);
    const glm::dmat4 product = split.rigid * split.scale;
    const glm::dmat3 r(split.rigid);
    const glm::dmat3 rtr = glm::transpose(r) * r;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) ASSERT_NEAR(product[i][j], B[i][j], 1e-9);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) ASSERT_NEAR(rtr[i][j], i == j ? 1.0 : 0.0, 1e-9);
    for (int32_t v = 0; v < 50; ++v) {  // the first 50 vertices on bone 1 alone
      s.bones[s.offsets[v]] = 1;
      for (int j = s.offsets[v] + 1; j < s.offsets[v + 1]; ++j) s.weights[j] = 0.0f;
    }
    BoundSkin skin = bind_scene(s);
    for (Method m : kMethods)
      for (DqsScale mode : {DqsScale::kTwoPhase, DqsScale::kPivot}) {
        Out o;
        ASSERT_NO_THROW(o = run(skin, s, m, mode, spaces()[1]))
            << "method " << int(m) << " scale " << scale.x << "," << scale.y << "," << scale.z;
        for (float x : o.p) ASSERT_TRUE(std::isfinite(x));
        for (float x : o.n) ASSERT_TRUE(std::isfinite(x));
        for (float x : o.t) ASSERT_TRUE(std::isfinite(x));
        const glm::dmat4 pre = spaces()[1];
        const glm::dmat4 map = glm::inverse(pre) * B * pre;
        for (int v = 0; v < 50; ++v) {
          const glm::dvec3 want = apply(map, pos(s, v));
          for (int c = 0; c < 3; ++c) ASSERT_NEAR(o.p[3 * v + c], want[c], 2e-5);
        }
      }
  }
}

TEST(Methods, BlendIsLbsAtZeroAndDqsAtOne) {
  const Scene s = make_scene(500, true);
  BoundSkin skin = bind_scene(s);
  const glm::dmat4 pre = spaces()[1];
  const Out lbs = run(skin, s, Method::kLBS, DqsScale::kTwoPhase, pre);
  const Out dqs = run(skin, s, Method::kDQS, DqsScale::kTwoPhase, pre);
  for (float f : {0.0f, 1.0f, -3.0f, 7.0f}) {  // out of range clamps
    std::vector<float> factors(s.nv, f);
    skin.set_blend_factors(factors.data());
    const Out b = run(skin, s, Method::kBlend, DqsScale::kTwoPhase, pre);
    const Out& want = f <= 0.0f ? lbs : dqs;
    for (size_t i = 0; i < b.p.size(); ++i) {
      ASSERT_NEAR(b.p[i], want.p[i], 1e-5);
      ASSERT_NEAR(b.n[i], want.n[i], 1e-4);
    }
  }
  std::vector<float> bad(s.nv, 0.5f);
  bad[7] = std::nanf("");
  EXPECT_THROW(skin.set_blend_factors(bad.data()), InvalidArgument);
}

TEST(Methods, NormalsAndTangentsStayUnitAndPerpendicular) {
  for (bool scaled : {false, true}) {
    const Scene s = make_scene(400, scaled);
    BoundSkin skin = bind_scene(s);
    for (const glm::dmat4& pre : spaces())
      for (Method m : kMethods)
        for (DqsScale mode : {DqsScale::kTwoPhase, DqsScale::kPivot}) {
          const Out o = run(skin, s, m, mode, pre);
          for (int v = 0; v < s.nv; ++v) {
            const glm::dvec3 n(o.n[3 * v], o.n[3 * v + 1], o.n[3 * v + 2]);
            const glm::dvec3 t(o.t[3 * v], o.t[3 * v + 1], o.t[3 * v + 2]);
            ASSERT_NEAR(glm::length(n), 1.0, 1e-5);
            ASSERT_NEAR(glm::length(t), 1.0, 1e-5);
            ASSERT_NEAR(glm::dot(n, t), 0.0, 1e-4) << "method " << int(m) << " vertex " << v;
          }
        }
  }
}

// Rest normals need not be unit: every method writes unit normals from them
// (the rigid kernels only rotate the bound ones, made unit at bind time), the
// same as from the unit ones to rounding, and a zero normal stays zero.
TEST(Methods, NonUnitRestNormalsGiveUnitNormals) {
  for (bool scaled : {false, true}) {
    const Scene s = make_scene(403, scaled);
    Scene t = s;
    for (int v = 0; v < t.nv; ++v)
      for (int c = 0; c < 3; ++c) t.normals[3 * v + c] *= v == 7 ? 0.0f : 0.25f + 0.01f * (v % 300);
    BoundSkin unit = bind_scene(s), other = bind_scene(t);
    for (const glm::dmat4& pre : spaces())
      for (Method m : kMethods)
        for (DqsScale mode : {DqsScale::kTwoPhase, DqsScale::kPivot}) {
          const Out a = run(unit, s, m, mode, pre), b = run(other, t, m, mode, pre);
          for (int v = 0; v < s.nv; ++v) {
            const glm::dvec3 na(a.n[3 * v], a.n[3 * v + 1], a.n[3 * v + 2]);
            const glm::dvec3 nb(b.n[3 * v], b.n[3 * v + 1], b.n[3 * v + 2]);
            if (v == 7) {
              ASSERT_EQ(glm::length(nb), 0.0) << "method " << int(m);
              continue;
            }
            ASSERT_NEAR(glm::length(nb), 1.0, 1e-5) << "method " << int(m) << " vertex " << v;
            ASSERT_NEAR(glm::length(na - nb), 0.0, 1e-5) << "method " << int(m) << " vertex " << v;
          }
        }
  }
}

// The instruction sets this CPU runs, read here from the kernel's CPU flags
// (/proc/cpuinfo), not from the library's own detection: a library that
// misses AVX2 and falls back to scalar on every machine must fail below.
std::set<Isa> isas_of_this_cpu() {
  std::set<Isa> out{Isa::kScalar};
#if defined(__x86_64__) || defined(__i386__)
  std::set<std::string> flags;
  std::ifstream cpuinfo("/proc/cpuinfo");
  for (std::string line; std::getline(cpuinfo, line);) {
    if (line.rfind("flags", 0) != 0) continue;
    std::istringstream words(line.substr(line.find(':') + 1));
    for (std::string w; words >> w;) flags.insert(w);
    break;
  }
  if (!cpuinfo.is_open()) {  // no /proc: the compiler's own CPUID reading
#define SKINKIT_TEST_FLAG(f) if (__builtin_cpu_supports(f)) flags.insert(f)
    SKINKIT_TEST_FLAG("avx2");
    SKINKIT_TEST_FLAG("fma");
    SKINKIT_TEST_FLAG("avx512f");
    SKINKIT_TEST_FLAG("avx512vl");
    SKINKIT_TEST_FLAG("avx512bw");
    SKINKIT_TEST_FLAG("avx512dq");
#undef SKINKIT_TEST_FLAG
  }
  const bool avx2 = flags.count("avx2") && flags.count("fma");
  if (avx2) out.insert(Isa::kAvx2);
  if (avx2 && flags.count("avx512f") && flags.count("avx512vl") && flags.count("avx512bw") &&
      flags.count("avx512dq"))
    out.insert(Isa::kAvx512);
#endif
  return out;
}

TEST(Methods, EveryInstructionSetMatchesTheScalarBaselineAndThreadsDoNotChangeBits) {
  const std::set<Isa> cpu = isas_of_this_cpu();
  for (Isa isa : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512})
    EXPECT_EQ(isa_supported(isa), cpu.count(isa) == 1)
        << isa_name(isa) << ": the library's detection disagrees with /proc/cpuinfo";
  std::map<Isa, int> compared;
  // Unscaled bones and a rigid space reach the rigid kernels (8 vertices per
  // step); scaled ones the general kernels. 40003 vertices: chunks of the
  // pool, 8-vertex blocks and a remainder.
  for (bool scaled : {false, true}) {
  const Scene s = make_scene(40003, scaled);
  BoundSkin skin = bind_scene(s);
  for (const glm::dmat4& pre : spaces())
    for (Method m : kMethods)
      for (DqsScale mode : {DqsScale::kTwoPhase, DqsScale::kPivot}) {
        const Out base = run(skin, s, m, mode, pre, int(Isa::kScalar), 1);
        for (Isa isa : cpu) {
          const Out one = run(skin, s, m, mode, pre, int(isa), 1);
          const Out two = run(skin, s, m, mode, pre, int(isa), 2);
          EXPECT_EQ(one.p, two.p) << isa_name(isa);
          EXPECT_EQ(one.n, two.n) << isa_name(isa);
          for (size_t i = 0; i < base.p.size(); ++i) {
            ASSERT_NEAR(one.p[i], base.p[i], 2e-5) << isa_name(isa) << " method " << int(m);
            ASSERT_NEAR(one.n[i], base.n[i], 2e-4) << isa_name(isa) << " method " << int(m);
            ASSERT_NEAR(one.t[i], base.t[i], 2e-4) << isa_name(isa) << " method " << int(m);
          }
          ++compared[isa];
        }
      }
  }
  // 2 scalings x spaces x methods x 2 DQS scale modes, on every ISA of this CPU.
  const int cases = 2 * int(spaces().size()) * int(std::size(kMethods)) * 2;
  for (Isa isa : cpu) EXPECT_EQ(compared[isa], cases) << isa_name(isa);
  EXPECT_EQ(compared.size(), cpu.size());
}

// The per-frame kernels read bone slots in 1 byte (palettes up to 256
// slots), 2 bytes (up to 65536) or 4, and take the DQ blend's signs from
// palette entries signed per pivot (up to 96 slots), a table of signs (up to
// 128) or a dot product per influence: the same skin bound with extra unused
// bones (identity rest and pose) takes the other paths and must give the
// same bits, for every method, mode, space and instruction set.
TEST(Methods, BoneSlotWidthDoesNotChangeBits) {
  static_assert(kBones + 1 <= BoundSkin::kMaxSignedPaletteSlots);
  static_assert(kBones + 101 > BoundSkin::kMaxSignedPaletteSlots &&
                kBones + 101 <= BoundSkin::kMaxSignTableSlots);
  for (bool scaled : {false, true}) {
    const Scene s = make_scene(4003, scaled);
    for (int32_t extra : {100, 300, 65536}) {
      const int32_t nb = kBones + extra;
      std::vector<glm::dmat4> bind = s.bind, pose = s.pose;
      bind.resize(nb, glm::dmat4(1.0));
      pose.resize(nb, glm::dmat4(1.0));
      const auto bind_rm = row_major(bind), pose_rm = row_major(pose);
      BindDesc d;
      d.num_vertices = s.nv;
      d.rest_positions = s.positions.data();
      d.rest_normals = s.normals.data();
      d.num_bones = nb;
      d.bind_matrices = bind_rm.data();
      d.influences = {s.nv, s.offsets.data(), s.bones.data(), s.weights.data()};
      BoundSkin wide(d);
      wide.set_blend_factors(s.factors.data());
      wide.set_centers(s.centers.data());
      BoundSkin narrow = bind_scene(s);
      for (const glm::dmat4& pre : spaces())
        for (Method m : kMethods)
          for (DqsScale mode : {DqsScale::kTwoPhase, DqsScale::kPivot})
            for (Isa isa : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512}) {
              if (!isa_supported(isa)) continue;
              const Out a = run(narrow, s, m, mode, pre, int(isa), 2);
              Out b;
              b.p.resize(3 * s.nv);
              b.n.resize(3 * s.nv);
              b.t.resize(3 * s.nv);
              double pre16[16], post16[16];
              store_row_major(pre, pre16);
              store_row_major(glm::inverse(pre), post16);
              DeformDesc dd;
              dd.method = m;
              dd.dqs_scale = mode;
              dd.num_bones = nb;
              dd.pose_matrices = pose_rm.data();
              dd.object_to_armature = pre16;
              dd.armature_to_object = post16;
              dd.out_positions = b.p.data();
              dd.out_normals = b.n.data();
              dd.rest_tangents = s.tangents.data();
              dd.out_tangents = b.t.data();
              dd.isa = int(isa);
              dd.threads = 2;
              wide.deform(dd);
              ASSERT_EQ(a.p, b.p) << extra << " " << isa_name(isa) << " method " << int(m);
              ASSERT_EQ(a.n, b.n) << extra << " " << isa_name(isa) << " method " << int(m);
              ASSERT_EQ(a.t, b.t) << extra << " " << isa_name(isa) << " method " << int(m);
            }
    }
  }
}

// Large frames of positions are written with streaming stores where the
// output is 16-byte aligned: the same bits as the plain stores an output one
// float off alignment gets, for every method, on every instruction set and
// thread count (a size with 8-vertex steps, 4-vertex steps and a
// remainder). With normals nothing streams (two streams of streaming stores
// ran at half speed, see BoundSkin::kStreamMinVertices), and an aligned and a
// misaligned output still get the same bits.
TEST(Methods, StreamingStoresGiveTheSameBitsAsPlainStores) {
  const Scene s = make_scene(BoundSkin::kStreamMinVertices + 13, false);
  BoundSkin skin = bind_scene(s);
  ASSERT_EQ(skin.influences_per_vertex(), 4);
  const auto pose = row_major(s.pose);
  const size_t n3 = 3 * static_cast<size_t>(s.nv);
  // One float more than needed: data() + 1 is 4 bytes off 16-byte alignment.
  std::vector<float> p_al(n3 + 1), n_al(n3 + 1), p_off(n3 + 1), n_off(n3 + 1);
  ASSERT_EQ(reinterpret_cast<uintptr_t>(p_al.data()) % 16, 0u);
  ASSERT_EQ(reinterpret_cast<uintptr_t>(n_al.data()) % 16, 0u);
  int compared = 0;
  for (Method m : kMethods)
    for (bool normals : {false, true})
      for (Isa isa : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512}) {
        if (!isa_supported(isa)) continue;
        for (int threads : {1, 2}) {
          DeformDesc d;
          d.method = m;
          d.num_bones = kBones;
          d.pose_matrices = pose.data();
          d.isa = int(isa);
          d.threads = threads;
          d.out_positions = p_al.data();
          d.out_normals = normals ? n_al.data() : nullptr;
          skin.deform(d);
          ASSERT_EQ(skin.last_frame_streamed(), !normals);
          d.out_positions = p_off.data() + 1;
          d.out_normals = normals ? n_off.data() + 1 : nullptr;
          skin.deform(d);
          ASSERT_FALSE(skin.last_frame_streamed());
          ASSERT_TRUE(std::equal(p_al.begin(), p_al.begin() + n3, p_off.begin() + 1))
              << isa_name(isa) << " method " << int(m) << " threads " << threads;
          if (normals)
            ASSERT_TRUE(std::equal(n_al.begin(), n_al.begin() + n3, n_off.begin() + 1))
                << isa_name(isa) << " method " << int(m) << " threads " << threads;
          ++compared;
        }
      }
  EXPECT_GE(compared, int(std::size(kMethods)) * 2 * 2);
  // A frame below the size streams nothing.
  const Scene small = make_scene(4003, false);
  BoundSkin small_skin = bind_scene(small);
  run(small_skin, small, Method::kLBS, DqsScale::kTwoPhase, glm::dmat4(1.0));
  EXPECT_FALSE(small_skin.last_frame_streamed());
  // Nor does a frame with bone scale (the kernels without 8-vertex steps).
  const Scene scaled = make_scene(BoundSkin::kStreamMinVertices + 13, true);
  BoundSkin scaled_skin = bind_scene(scaled);
  const auto scaled_pose = row_major(scaled.pose);
  DeformDesc d;
  d.method = Method::kDQS;
  d.num_bones = kBones;
  d.pose_matrices = scaled_pose.data();
  d.out_positions = p_al.data();
  scaled_skin.deform(d);
  EXPECT_TRUE(scaled_skin.last_frame_scaled());
  EXPECT_FALSE(scaled_skin.last_frame_streamed());
}

TEST(Methods, MissingPerVertexDataAndUnsupportedIsaAreClearErrors) {
  const Scene s = make_scene(50, false);
  const auto bind_rm = row_major(s.bind);
  BindDesc d;
  d.num_vertices = s.nv;
  d.rest_positions = s.positions.data();
  d.num_bones = kBones;
  d.bind_matrices = bind_rm.data();
  d.influences = {s.nv, s.offsets.data(), s.bones.data(), s.weights.data()};
  BoundSkin skin(d);
  std::vector<float> out(3 * s.nv);
  const auto pose = row_major(s.pose);
  DeformDesc dd;
  dd.num_bones = kBones;
  dd.pose_matrices = pose.data();
  dd.out_positions = out.data();
  for (Method m : {Method::kBlend, Method::kCOR}) {
    dd.method = m;
    try {
      skin.deform(dd);
      FAIL() << "expected an error for method " << int(m);
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(m == Method::kBlend ? "blend" : "centers"),
                std::string::npos)
          << e.what();
    }
  }
  dd.method = Method::kLBS;
  dd.isa = 9;
  EXPECT_THROW(skin.deform(dd), InvalidArgument);
  dd.isa = -1;
  dd.out_tangents = out.data();  // without rest tangents
  EXPECT_THROW(skin.deform(dd), InvalidArgument);
}

TEST(Methods, SmoothPruningFadesAWeightOutWhereItLeavesTheTopK) {
  // Three bones, K = 2; the third-heaviest weight sweeps past the second.
  // Hard pruning jumps where they swap; continuous pruning does not.
  auto pruned = [](float w1, float w2, bool smooth) {
    const int32_t offsets[2] = {0, 3};
    const int32_t bones[3] = {0, 1, 2};
    const float weights[3] = {0.5f, w1, w2};
    const PackedInfluences p = pack_influences({1, offsets, bones, weights}, 3, 2, 3, smooth);
    float out[3] = {0, 0, 0};
    for (int j = 0; j < 2; ++j) out[p.bones[j]] += p.weights[j];
    return std::vector<float>(out, out + 3);
  };
  const float e = 1e-4f;
  for (bool smooth : {false, true}) {
    const auto before = pruned(0.25f + e, 0.25f - e, smooth);
    const auto after = pruned(0.25f - e, 0.25f + e, smooth);
    double jump = 0;
    for (int b = 0; b < 3; ++b) jump = std::max(jump, double(std::abs(before[b] - after[b])));
    if (smooth)
      EXPECT_LT(jump, 1e-3);
    else
      EXPECT_GT(jump, 0.2);
  }
  // Continuous pruning: weights minus the dropped one, renormalized.
  const auto w = pruned(0.3f, 0.2f, true);
  EXPECT_NEAR(w[0], (0.5 - 0.2) / (0.5 - 0.2 + 0.3 - 0.2), 1e-6);
  EXPECT_NEAR(w[1], (0.3 - 0.2) / (0.5 - 0.2 + 0.3 - 0.2), 1e-6);
  EXPECT_EQ(w[2], 0.0f);
}

}  // namespace
}  // namespace skinkit
