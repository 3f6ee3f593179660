// SPDX-License-Identifier: GPL-3.0-or-later
// The calls on a bound skin: skinkit_skin_set_blend_factors,
// skinkit_skin_set_centers, skinkit_skin_compute_centers,
// skinkit_skin_deform (every method, every flag, the optional outputs, frame
// rest shapes, spaces), skinkit_skin_vertex_matrices, skinkit_skin_info and
// skinkit_skin_destroy (skinkit_configure picks the instruction set to
// compare). A well-formed skin, then a few calls, each well-formed or broken
// in one way the contract names. Properties:
//  - the status is OK for a well-formed call and INVALID_ARGUMENT for a
//    broken one (either, where the contract leaves it open);
//  - after a failed call the handle still deforms;
//  - with finite, moderate inputs, deform's outputs are finite, normals and
//    tangents unit length (or zero), the same on every instruction set (to
//    rounding) and thread count (bit for bit); the bind pose gives the rest
//    shape; OUTPUT_OFFSETS is the deformed shape minus the rest shape; and
//    each vertex's map from skinkit_skin_vertex_matrices takes its rest
//    position to where deform puts it.
// A rare "big" input binds ~33k vertices, so that deform runs on the pool.
#include <thread>

#include "fuzz_util.hpp"

namespace {

using fuzz::Block;
using fuzz::Expect;

// What the skin holds as far as this target knows: after a refused set the
// contract does not say, so then either status is accepted.
enum class Held { kNo, kYes, kUnknown };

struct Target {
  fuzz::Mesh m;
  fuzz::Packing packing;
  skinkit_skin* skin = nullptr;
  Held factors = Held::kNo, centers = Held::kNo;
  bool centers_moderate = true;
  bool big = false;
};

// One call in 32 passes a null handle.
bool null_handle(FuzzedDataProvider& in) { return in.ConsumeIntegralInRange(0, 31) == 0; }

struct Verdict {
  Expect e = Expect::kOk;
  void defect() { e = Expect::kInvalid; }
  void unsure() {
    if (e == Expect::kOk) e = Expect::kAny;
  }
};

// Arguments of one deform or vertex_matrices call.
struct Frame {
  int32_t method = SKINKIT_METHOD_LBS, num_bones = 0;
  uint32_t flags = 0;
  Block<double> pose{0};
  bool pose_null = false, bind_pose = false;
  Block<double> pre{16}, post{16};
  bool pre_null = true, post_null = true;
  bool inverse_spaces = true;  // null, or post = pre^-1
  bool rigid_spaces = true;    // null, or a rigid pair (folded into the bones)
  double amplification = 1.0;  // |pre| |post|: how far float rounding may grow
  Block<float> rest{0};
  bool rest_null = true;
  Block<float> tangents{0};
  bool tangents_null = true, out_normals = false, out_tangents = false, out_null = false;
  Verdict verdict;
  bool moderate = true;  // finite, bounded inputs: finite outputs promised
};

// The largest row sum of a row-major 4x4's top three rows, over its first
// `columns` columns (3: the linear part only).
double norm_inf(const double* m, int columns = 4) {
  double n = 0.0;
  for (int r = 0; r < 3; ++r) {
    double row = 0.0;
    for (int c = 0; c < columns; ++c) row += std::fabs(m[4 * r + c]);
    n = std::max(n, row);
  }
  return n;
}

Frame make_frame(FuzzedDataProvider& in, const Target& t, bool for_matrices) {
  const fuzz::Mesh& m = t.m;
  Frame f;
  Verdict& v = f.verdict;
  const int method = in.ConsumeIntegralInRange(0, 9);
  if (method < 8) {
    f.method = method % 4;
  } else {
    f.method = method == 8 ? (in.ConsumeBool() ? -1 : 4) : in.ConsumeIntegral<int32_t>();
    if (f.method < 0 || f.method > 3) v.defect();
  }
  f.flags = in.ConsumeIntegralInRange<uint32_t>(0, 3);
  if (in.ConsumeIntegralInRange(0, 15) == 0) {
    f.flags |= 1u << in.ConsumeIntegralInRange(2, 31);
    v.defect();
  }
  if (for_matrices && (f.flags & SKINKIT_DEFORM_OUTPUT_OFFSETS)) v.defect();  // not a matrices flag

  // Bone count: a wrong one is refused before pose_matrices is read.
  f.num_bones = m.nb;
  if (in.ConsumeIntegralInRange(0, 15) == 0) {
    switch (in.ConsumeIntegralInRange(0, 3)) {
      case 0: f.num_bones = m.nb + in.ConsumeIntegralInRange(1, 3); break;
      case 1: f.num_bones = m.nb > 0 ? m.nb - 1 : -1; break;
      case 2: f.num_bones = std::numeric_limits<int32_t>::max(); break;
      default: f.num_bones = std::numeric_limits<int32_t>::min(); break;
    }
    v.defect();
  }

  f.pose = Block<double>(16 * size_t(m.nb));
  const int pose = in.ConsumeIntegralInRange(0, 9);
  if (pose < 5) {
    for (int32_t b = 0; b < m.nb; ++b)
      fuzz::transform(in, in.ConsumeBool(), &f.pose[16 * size_t(b)]);
  } else if (pose < 7) {
    std::copy(m.bind.begin(), m.bind.end(), f.pose.get());
    f.bind_pose = true;
  } else if (pose == 7) {
    // Any finite matrices: LBS takes them; the other methods may find no
    // rotation in one (zero or parallel axes) and refuse it.
    for (size_t i = 0; i < f.pose.size(); ++i) f.pose[i] = fuzz::wild<double>(in);
    if (m.nb > 0) {
      f.moderate = false;
      if (f.method != SKINKIT_METHOD_LBS) v.unsure();
    }
  } else if (pose == 8) {
    for (int32_t b = 0; b < m.nb; ++b) fuzz::transform(in, false, &f.pose[16 * size_t(b)]);
    if (m.nb > 0) {
      f.pose[in.ConsumeIntegralInRange<size_t>(0, f.pose.size() - 1)] =
          fuzz::non_finite<double>(in);
      v.defect();
    }
  } else {
    f.pose_null = true;
    if (m.nb > 0) v.defect();
  }

  switch (in.ConsumeIntegralInRange(0, 9)) {
    case 0: case 1: case 2: case 3: break;  // identity
    case 4: case 5: case 6: {  // an inverse pair, rigid or scaled
      f.rigid_spaces = in.ConsumeBool();
      fuzz::transform(in, f.rigid_spaces, f.pre.get());
      FUZZ_CHECK(fuzz::invert4(f.pre.get(), f.post.get()));
      f.pre_null = f.post_null = false;
      f.amplification = norm_inf(f.pre.get()) * norm_inf(f.post.get());
      break;
    }
    case 7: {  // one side only
      const bool pre = in.ConsumeBool();
      fuzz::transform(in, in.ConsumeBool(), pre ? f.pre.get() : f.post.get());
      (pre ? f.pre_null : f.post_null) = false;
      f.inverse_spaces = f.rigid_spaces = false;
      break;
    }
    case 8: {  // a singular or non-finite one
      const bool pre = in.ConsumeBool();
      double* s = pre ? f.pre.get() : f.post.get();
      fuzz::transform(in, false, s);
      switch (in.ConsumeIntegralInRange(0, 2)) {
        case 0: s[0] = s[4] = s[8] = 0.0; break;  // no X axis: det exactly 0
        case 1: std::fill(s, s + 16, 0.0); break;
        default: s[in.ConsumeIntegralInRange(0, 15)] = fuzz::non_finite<double>(in); break;
      }
      (pre ? f.pre_null : f.post_null) = false;
      f.inverse_spaces = f.rigid_spaces = false;
      v.defect();
      break;
    }
    default:  // any finite values: invertible or not
      for (int i = 0; i < 16; ++i) f.pre[i] = fuzz::wild<double>(in);
      for (int i = 0; i < 16; ++i) f.post[i] = fuzz::wild<double>(in);
      f.pre_null = f.post_null = false;
      f.inverse_spaces = f.rigid_spaces = false;
      f.moderate = false;
      v.unsure();
  }

  if (!for_matrices) {
    const int rest = in.ConsumeIntegralInRange(0, 7);
    if (rest >= 5) {
      f.rest = Block<float>(3 * size_t(m.nv));
      f.rest_null = false;
      for (size_t i = 0; i < f.rest.size(); ++i)
        f.rest[i] = rest == 5 ? fuzz::coordinate(in, 0)
                    : rest == 6 ? fuzz::wild<float>(in)
                                : (in.ConsumeBool() ? fuzz::non_finite<float>(in) : 1.0f);
      // Non-finite values are the caller's to give: they propagate.
      if (rest > 5) f.moderate = false;
    }
    f.out_normals = in.ConsumeBool();
    if (f.out_normals && m.normals.empty()) v.defect();
    const int tangents = in.ConsumeIntegralInRange(0, 5);
    if (tangents >= 3 && tangents <= 4) {
      f.tangents = Block<float>(3 * size_t(m.nv));
      for (size_t i = 0; i < f.tangents.size(); ++i)
        f.tangents[i] = in.ConsumeFloatingPointInRange<float>(-1.0f, 1.0f);
      f.tangents_null = false;
    }
    f.out_tangents = tangents >= 4;
    if (tangents == 5) v.defect();  // out_tangents needs rest_tangents
  }
  if (in.ConsumeIntegralInRange(0, 31) == 0) {
    f.out_null = true;
    if (m.nv > 0) v.defect();
  }

  if (m.nv > 0 && f.method == SKINKIT_METHOD_BLEND) {
    if (t.factors == Held::kNo) v.defect();
    if (t.factors == Held::kUnknown) v.unsure();
  }
  if (m.nv > 0 && f.method == SKINKIT_METHOD_COR) {
    if (t.centers == Held::kNo) v.defect();
    if (t.centers == Held::kUnknown) v.unsure();
    if (!t.centers_moderate) f.moderate = false;
  }
  if (!m.moderate) f.moderate = false;
  return f;
}

struct Outputs {
  Block<float> positions, normals, tangents;
  explicit Outputs(size_t n3) : positions(n3), normals(n3), tangents(n3) {}
};

int32_t deform(skinkit_skin* skin, const Frame& f, uint32_t flags, const Outputs& out) {
  return fuzz::status(skinkit_skin_deform(
      skin, f.method, f.num_bones, f.pose_null ? nullptr : f.pose.get(),
      f.pre_null ? nullptr : f.pre.get(), f.post_null ? nullptr : f.post.get(),
      f.rest_null ? nullptr : f.rest.get(), flags, f.out_null ? nullptr : out.positions.get(),
      f.out_normals ? out.normals.get() : nullptr, f.tangents_null ? nullptr : f.tangents.get(),
      f.out_tangents ? out.tangents.get() : nullptr));
}

// skinkit_c.h: normals and tangents come out unit length, or zero where the
// input vector or the vertex's map is degenerate.
void check_unit_or_zero(const Block<float>& v) {
  for (size_t i = 0; i < v.size(); i += 3) {
    const double len = std::sqrt(double(v[i]) * v[i] + double(v[i + 1]) * v[i + 1] +
                                 double(v[i + 2]) * v[i + 2]);
    FUZZ_CHECK(len == 0.0 || std::fabs(len - 1.0) < 1e-4);
  }
}

double frame_scale(const Target& t, const Frame& f, const Block<float>& out) {
  const float* rest = f.rest_null ? t.m.positions.data() : f.rest.get();
  return 1.0 + std::max(fuzz::max_abs(rest, 3 * size_t(t.m.nv)),
                        fuzz::max_abs(out.get(), out.size()));
}

void op_deform(FuzzedDataProvider& in, Target& t, bool& failed) {
  const fuzz::Mesh& m = t.m;
  const size_t n3 = 3 * size_t(m.nv);
  Frame f = make_frame(in, t, /*for_matrices=*/false);
  skinkit_skin* skin = t.skin;
  if (null_handle(in)) {
    skin = nullptr;
    f.verdict.defect();
  }
  Outputs out(n3);
  const int32_t rc = deform(skin, f, f.flags, out);
  FUZZ_TRACE("deform: method %d flags %u bones %d -> %d (%s), expected %d\n", f.method, f.flags,
             f.num_bones, rc, skinkit_last_error(), int(f.verdict.e));
  FUZZ_TRACE("  pre %d post %d inverse %d rest %d normals %d tangents %d/%d moderate %d\n",
             int(!f.pre_null), int(!f.post_null), int(f.inverse_spaces), int(!f.rest_null),
             int(f.out_normals), int(!f.tangents_null), int(f.out_tangents), int(f.moderate));
  fuzz::expect(rc, f.verdict.e);
  if (rc != SKINKIT_OK) {
    failed = true;
    return;
  }
  if (!(f.moderate && f.verdict.e == Expect::kOk)) return;

  FUZZ_CHECK(fuzz::finite(out.positions.get(), n3));
  if (f.out_normals) {
    FUZZ_CHECK(fuzz::finite(out.normals.get(), n3));
    check_unit_or_zero(out.normals);
  }
  if (f.out_tangents) {
    FUZZ_CHECK(fuzz::finite(out.tangents.get(), n3));
    check_unit_or_zero(out.tangents);
  }
  const float* rest = f.rest_null ? m.positions.data() : f.rest.get();
  const bool offsets = (f.flags & SKINKIT_DEFORM_OUTPUT_OFFSETS) != 0;

  // The bind pose is the rest shape: for LBS always, for the others where
  // the bones carry no scale (a scaled bone's scale is blended apart from
  // its rotation, as Blender does).
  if (f.bind_pose && f.inverse_spaces && (f.method == SKINKIT_METHOD_LBS || m.rigid_bind)) {
    for (size_t i = 0; i < n3; i += 3) {
      const double tol = 2e-5 * f.amplification * (1.0 + 100.0 + fuzz::max_abs(&rest[i], 3));
      for (size_t c = 0; c < 3; ++c)
        FUZZ_CHECK(std::fabs(out.positions[i + c] - (offsets ? 0.0 : rest[i + c])) <= tol);
    }
  }

  const double scale = frame_scale(t, f, out.positions);
  // OUTPUT_OFFSETS: the deformed shape minus this frame's rest shape.
  if (offsets) {
    Outputs full(n3);
    FUZZ_CHECK(deform(t.skin, f, f.flags & ~uint32_t(SKINKIT_DEFORM_OUTPUT_OFFSETS), full) == SKINKIT_OK);
    const double tol = 1e-5 * (scale + fuzz::max_abs(full.positions.get(), n3));
    for (size_t i = 0; i < n3; ++i)
      FUZZ_CHECK(std::fabs(out.positions[i] - (double(full.positions[i]) - rest[i])) <= tol);
  }

  // Every instruction set this CPU has agrees to rounding (FMA or not).
  // Where the spaces scale, float rounding of their large intermediates
  // (translations of thousands) is not bounded by the outputs: not compared.
  if (!t.big && f.rigid_spaces && in.ConsumeBool()) {
    for (int32_t isa = 0; isa <= 2; ++isa) {
      if (fuzz::status(skinkit_configure(0, isa)) != SKINKIT_OK) continue;  // not on this CPU
      Outputs other(n3);
      FUZZ_CHECK(deform(t.skin, f, f.flags, other) == SKINKIT_OK);
      for (size_t i = 0; i < n3; ++i)
        FUZZ_CHECK(std::fabs(double(other.positions[i]) - out.positions[i]) <= 1e-4 * scale);
    }
    FUZZ_CHECK(fuzz::status(skinkit_configure(0, -1)) == SKINKIT_OK);
  }
  // Big skins run on the pool: one thread or two give the same bits.
  if (t.big) {
    Outputs one(n3), two(n3);
    FUZZ_CHECK(fuzz::status(skinkit_configure(1, -1)) == SKINKIT_OK);
    FUZZ_CHECK(deform(t.skin, f, f.flags, one) == SKINKIT_OK);
    FUZZ_CHECK(fuzz::status(skinkit_configure(2, -1)) == SKINKIT_OK);
    FUZZ_CHECK(deform(t.skin, f, f.flags, two) == SKINKIT_OK);
    FUZZ_CHECK(fuzz::status(skinkit_configure(0, -1)) == SKINKIT_OK);
    FUZZ_CHECK(std::memcmp(one.positions.get(), two.positions.get(), n3 * sizeof(float)) == 0);
    if (f.out_normals)
      FUZZ_CHECK(std::memcmp(one.normals.get(), two.normals.get(), n3 * sizeof(float)) == 0);
  }
}

void op_vertex_matrices(FuzzedDataProvider& in, Target& t, bool& failed) {
  const fuzz::Mesh& m = t.m;
  const size_t n3 = 3 * size_t(m.nv);
  Frame f = make_frame(in, t, /*for_matrices=*/true);
  skinkit_skin* skin = t.skin;
  if (null_handle(in)) {
    skin = nullptr;
    f.verdict.defect();
  }
  Block<float> matrices(12 * size_t(m.nv));
  const int32_t rc = fuzz::status(skinkit_skin_vertex_matrices(
      skin, f.method, f.num_bones, f.pose_null ? nullptr : f.pose.get(),
      f.pre_null ? nullptr : f.pre.get(), f.post_null ? nullptr : f.post.get(), f.flags,
      f.out_null ? nullptr : matrices.get()));
  FUZZ_TRACE("vertex_matrices: method %d flags %u -> %d (%s), expected %d\n", f.method, f.flags,
             rc, skinkit_last_error(), int(f.verdict.e));
  fuzz::expect(rc, f.verdict.e);
  if (rc != SKINKIT_OK) {
    failed = true;
    return;
  }
  if (!(f.moderate && f.verdict.e == Expect::kOk)) return;
  FUZZ_CHECK(fuzz::finite(matrices.get(), matrices.size()));
  // What deform applies to each rest position (skinkit_c.h).
  Outputs out(n3);
  FUZZ_CHECK(deform(t.skin, f, f.flags, out) == SKINKIT_OK);
  const double scale = frame_scale(t, f, out.positions);
  // Both the maps and deform go through armature space in float (as
  // Blender's modifier does): a rest position there is about |pre| (1 + |p|)
  // large, and its rounding comes back through post's linear part. A space
  // that moves a millimetre mesh a hundred units away and scales it by 20
  // makes that 1e-4 of the mesh (regressions/fuzz_skin_ops/
  // far-scaled-space-rounds-in-armature-space).
  const double post_linear = f.post_null ? 1.0 : norm_inf(f.post.get(), 3);
  const double pre_norm = f.pre_null ? 1.0 : norm_inf(f.pre.get());
  for (int32_t v = 0; v < m.nv; ++v) {
    const float* a = &matrices[12 * size_t(v)];
    const float* p = &m.positions[3 * size_t(v)];
    double size = 0.0;
    for (int i = 0; i < 12; ++i) size = std::max(size, std::fabs(double(a[i])));
    const double armature_rounding = 1e-6 * post_linear * pre_norm * (1.0 + fuzz::max_abs(p, 3));
    for (int r = 0; r < 3; ++r) {
      const double moved = double(a[4 * r]) * p[0] + double(a[4 * r + 1]) * p[1] +
                           double(a[4 * r + 2]) * p[2] + a[4 * r + 3];
      FUZZ_CHECK(std::fabs(moved - out.positions[3 * size_t(v) + r]) <=
                 1e-4 * (scale + size * scale) + armature_rounding);
    }
  }
}

void op_blend_factors(FuzzedDataProvider& in, Target& t, bool& failed) {
  const int32_t nv = t.m.nv;
  Block<float> factors{size_t(nv)};
  for (size_t i = 0; i < factors.size(); ++i)
    factors[i] = in.ConsumeBool() ? in.ConsumeFloatingPointInRange<float>(0.0f, 1.0f)
                                  : fuzz::wild<float>(in);  // clamped to [0, 1]
  Verdict v;
  int32_t count = nv;
  bool null = false;
  Held after = Held::kYes;
  skinkit_skin* skin = t.skin;
  switch (in.ConsumeIntegralInRange(0, 7)) {
    case 0:
      null = true;  // clears
      after = Held::kNo;
      break;
    case 1:
      if (nv > 0) {
        factors[in.ConsumeIntegralInRange<size_t>(0, factors.size() - 1)] =
            fuzz::non_finite<float>(in);
        v.defect();
      }
      break;
    case 2:  // refused before the buffer is read
      count = in.ConsumeBool() ? nv + in.ConsumeIntegralInRange(1, 1 << 30)
                               : fuzz::at_most(in, -1);
      v.defect();
      break;
    case 3:
      if (null_handle(in)) {
        skin = nullptr;
        v.defect();
      }
      break;
    default:
      break;
  }
  const int32_t rc = fuzz::status(
      skinkit_skin_set_blend_factors(skin, count, null ? nullptr : factors.get()));
  FUZZ_TRACE("set_blend_factors: count %d null %d -> %d (%s)\n", count, int(null), rc,
             skinkit_last_error());
  fuzz::expect(rc, v.e);
  if (rc == SKINKIT_OK) {
    t.factors = after;
  } else {
    failed = true;
    if (skin) t.factors = Held::kUnknown;
  }
}

void op_set_centers(FuzzedDataProvider& in, Target& t, bool& failed) {
  const int32_t nv = t.m.nv;
  Block<float> centers(3 * size_t(nv));
  const bool moderate = in.ConsumeBool();
  for (size_t i = 0; i < centers.size(); ++i)
    centers[i] = moderate ? fuzz::coordinate(in, 0) : fuzz::wild<float>(in);
  Verdict v;
  int32_t count = nv;
  bool null = false;
  Held after = Held::kYes;
  skinkit_skin* skin = t.skin;
  switch (in.ConsumeIntegralInRange(0, 7)) {
    case 0:
      null = true;
      after = Held::kNo;
      break;
    case 1:
      if (nv > 0) {
        centers[in.ConsumeIntegralInRange<size_t>(0, centers.size() - 1)] =
            fuzz::non_finite<float>(in);
        v.defect();
      }
      break;
    case 2:
      count = in.ConsumeBool() ? nv + in.ConsumeIntegralInRange(1, 1 << 30)
                               : fuzz::at_most(in, -1);
      v.defect();
      break;
    case 3:
      if (null_handle(in)) {
        skin = nullptr;
        v.defect();
      }
      break;
    default:
      break;
  }
  const int32_t rc =
      fuzz::status(skinkit_skin_set_centers(skin, count, null ? nullptr : centers.get()));
  FUZZ_TRACE("set_centers: count %d null %d -> %d (%s)\n", count, int(null), rc,
             skinkit_last_error());
  fuzz::expect(rc, v.e);
  if (rc == SKINKIT_OK) {
    t.centers = after;
    t.centers_moderate = moderate || after == Held::kNo;
  } else {
    failed = true;
    if (skin) {
      t.centers = Held::kUnknown;
      t.centers_moderate = false;
    }
  }
}

void op_compute_centers(FuzzedDataProvider& in, Target& t, bool& failed) {
  const int32_t nv = t.m.nv;
  int32_t nt = nv > 0 ? in.ConsumeIntegralInRange<int32_t>(0, t.big ? 4096 : 64) : 0;
  Block<int32_t> triangles(3 * size_t(nt));
  for (size_t i = 0; i < triangles.size(); ++i)
    triangles[i] = in.ConsumeIntegralInRange<int32_t>(0, nv - 1);
  Verdict v;
  bool null = false;
  skinkit_skin* skin = t.skin;
  switch (in.ConsumeIntegralInRange(0, 11)) {
    case 0:
      if (nt > 0) {
        triangles[in.ConsumeIntegralInRange<size_t>(0, triangles.size() - 1)] =
            in.ConsumeBool()
                ? fuzz::at_least(in, nv)
                : fuzz::at_most(in, -1);
        v.defect();
      }
      break;
    case 1:
      nt = fuzz::at_most(in, -1);
      v.defect();
      break;
    case 2:
      null = true;
      if (nt > 0) v.defect();
      break;
    case 3:
      if (null_handle(in)) {
        skin = nullptr;
        v.defect();
      }
      break;
    default:
      break;
  }
  float sigma = 0.0f;
  switch (in.ConsumeIntegralInRange(0, 7)) {
    case 0: sigma = 0.0f; break;  // the default
    case 1: sigma = -in.ConsumeFloatingPointInRange<float>(0.0f, 10.0f); break;
    case 2: sigma = std::numeric_limits<float>::quiet_NaN(); break;  // not > 0: the default
    case 3: sigma = std::numeric_limits<float>::denorm_min(); break;
    case 4: sigma = std::fabs(fuzz::wild<float>(in)); break;
    case 5:
      sigma = std::numeric_limits<float>::infinity();
      v.defect();
      break;
    case 6: sigma = -std::numeric_limits<float>::infinity(); break;
    default: sigma = in.ConsumeFloatingPointInRange<float>(1e-3f, 1.0f); break;
  }
  const bool want_centers = in.ConsumeBool(), want_fallback = in.ConsumeBool();
  Block<float> centers(3 * size_t(nv));
  int32_t fallback = -1;
  const int32_t rc = fuzz::status(skinkit_skin_compute_centers(
      skin, nt, null ? nullptr : triangles.get(), sigma, want_centers ? centers.get() : nullptr,
      want_fallback ? &fallback : nullptr));
  FUZZ_TRACE("compute_centers: %d triangles sigma %g -> %d (%s)\n", nt, double(sigma), rc,
             skinkit_last_error());
  fuzz::expect(rc, v.e);
  if (rc != SKINKIT_OK) {
    failed = true;
    if (skin) {
      t.centers = Held::kUnknown;
      t.centers_moderate = false;
    }
    return;
  }
  t.centers = Held::kYes;
  // Convex combinations of triangle centroids (or the vertex itself).
  t.centers_moderate = t.m.moderate;
  if (want_fallback) FUZZ_CHECK(fallback >= 0 && fallback <= nv);
  if (want_centers) FUZZ_CHECK(fuzz::finite(centers.get(), centers.size()));
}

void op_info(FuzzedDataProvider& in, Target& t, bool& failed) {
  const bool null = null_handle(in);
  const unsigned mask = in.ConsumeIntegral<uint8_t>();
  int32_t info[5] = {-1, -1, -1, -1, -1};
  const int32_t rc = fuzz::status(skinkit_skin_info(
      null ? nullptr : t.skin, mask & 1 ? &info[0] : nullptr, mask & 2 ? &info[1] : nullptr,
      mask & 4 ? &info[2] : nullptr, mask & 8 ? &info[3] : nullptr,
      mask & 16 ? &info[4] : nullptr));
  fuzz::expect(rc, null ? Expect::kInvalid : Expect::kOk);
  if (rc != SKINKIT_OK) {
    failed = true;
    return;
  }
  const int32_t want[5] = {t.m.nv, t.m.nb, t.packing.per_vertex, t.packing.pruned,
                           t.packing.rest};
  for (int i = 0; i < 5; ++i) {
    if (!(mask & (1u << i))) {
      FUZZ_CHECK(info[i] == -1);  // a null output is left alone
    } else if (i < 3 || t.packing.exact) {
      FUZZ_CHECK(info[i] == want[i]);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  Target t;
  // Big inputs are slow (~30 ms): about one in a thousand.
  t.big = fuzz::rare(data, size, 1024);
  if (t.big) {
    // Two chunks of the pool (16384 vertices each at least), from a seed.
    uint64_t seed = in.ConsumeIntegral<uint64_t>();
    std::vector<uint64_t> bytes(1 << 18);
    for (uint64_t& b : bytes) {
      seed += 0x9e3779b97f4a7c15ULL;  // splitmix64
      uint64_t z = seed;
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      b = z ^ (z >> 31);
    }
    FuzzedDataProvider bulk(reinterpret_cast<const uint8_t*>(bytes.data()), 8 * bytes.size());
    t.m = fuzz::make_mesh(bulk, 33000, 6, 32800);
  } else {
    t.m = fuzz::make_mesh(in, 48, 10);
  }
  FUZZ_TRACE("skin: %d vertices, %d bones, normals %d, rigid bind %d, moderate %d\n", t.m.nv,
             t.m.nb, int(!t.m.normals.empty()), int(t.m.rigid_bind), int(t.m.moderate));
  t.packing = fuzz::expected_packing(t.m);
  t.skin = fuzz::bind(t.m);
  if (!t.skin) return 0;

  const int ops = t.big ? 2 : 8;
  for (int i = 0; i < ops && in.remaining_bytes() > 0; ++i) {
    bool failed = false;
    switch (in.ConsumeIntegralInRange(0, 7)) {
      case 0: case 1: case 2: op_deform(in, t, failed); break;
      case 3: op_vertex_matrices(in, t, failed); break;
      case 4: op_blend_factors(in, t, failed); break;
      case 5: op_set_centers(in, t, failed); break;
      case 6: op_compute_centers(in, t, failed); break;
      default: op_info(in, t, failed); break;
    }
    // A refused call leaves the handle working.
    if (failed) fuzz::check_rest_pose(t.skin, t.m);
  }
  skinkit_skin_destroy(t.skin);
  skinkit_skin_destroy(nullptr);
  return 0;
}
