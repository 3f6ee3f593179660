// SPDX-License-Identifier: GPL-3.0-or-later
// skinkit_auto_weights: a random triangle soup (welded duplicates, degenerate
// and repeated triangles, pieces that see no bone, far from the origin or
// tiny) and random bones, well-formed or broken in one way (counts, NaN and
// infinity, triangle indices out of range, zero-length bones, null
// pointers, unknown flags, bone parents out of range or in a cycle); the
// bones with or without a hierarchy. Properties: OK for a well-formed call and
// INVALID_ARGUMENT for a broken one; on OK every vertex has max_influences
// bones in range, heaviest first, weights in [0, 1] summing to one, unused
// slots of weight 0 on the heaviest bone; the report's counts are in range.
#include "fuzz_util.hpp"

namespace {

enum Breakage {
  kNegativeVertices,
  kNegativeTriangles,
  kNoBones,
  kNegativeBones,
  kMaxInfluences,
  kSmoothing,
  kNonFinitePosition,
  kNonFiniteBone,
  kTriangleOutOfRange,
  kZeroLengthBone,
  kNullPositions,
  kNullTriangles,
  kNullHeads,
  kNullTails,
  kNullOutBones,
  kNullOutWeights,
  kUnknownFlags,
  kParentOutOfRange,
  kParentCycle,
  kBreakages
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using fuzz::Block;
  using fuzz::Expect;
  FuzzedDataProvider in(data, size);
  int32_t nv = in.ConsumeIntegralInRange<int32_t>(0, 96);
  int32_t nt = nv >= 3 ? in.ConsumeIntegralInRange<int32_t>(0, 160) : 0;
  int32_t nb = in.ConsumeIntegralInRange<int32_t>(1, 8);
  const int extent = in.ConsumeIntegralInRange(0, 3);
  std::vector<float> positions(3 * size_t(nv));
  // A grid of few values welds often and makes flat, repeated triangles.
  const bool grid = in.ConsumeBool();
  for (float& x : positions)
    x = grid ? float(in.ConsumeIntegralInRange(0, 3)) * (extent == 1 ? 1e-4f : 1.0f) +
                   (extent == 2 ? 5000.0f : 0.0f)
             : fuzz::coordinate(in, extent);
  std::vector<int32_t> triangles(3 * size_t(nt));
  for (int32_t& i : triangles) i = in.ConsumeIntegralInRange<int32_t>(0, nv - 1);
  std::vector<float> heads(3 * size_t(nb)), tails(3 * size_t(nb));
  for (int32_t b = 0; b < nb; ++b)
    for (int c = 0; c < 3; ++c) {
      heads[3 * b + c] = fuzz::coordinate(in, extent == 3 ? 3 : 0);
      // Not zero length (the well-formed case), maybe very short.
      float d = in.ConsumeFloatingPointInRange<float>(-10.0f, 10.0f);
      if (c == 1 && d == 0.0f) d = 1.0f;
      tails[3 * b + c] = heads[3 * b + c] + d;
      if (tails[3 * b + c] == heads[3 * b + c])
        tails[3 * b + c] = std::nextafter(heads[3 * b + c], 0.0f);
    }
  int32_t max_influences = in.ConsumeIntegralInRange<int32_t>(1, 6);
  int32_t smoothing = in.ConsumeIntegralInRange<int32_t>(0, 3);
  uint32_t flags = in.ConsumeBool() ? SKINKIT_AUTO_WEIGHTS_NO_VISIBILITY : 0u;
  // A forest: each bone's parent an earlier bone or none.
  bool with_parents = in.ConsumeBool();
  std::vector<int32_t> parents(size_t(nb), -1);
  for (int32_t b = 0; b < nb; ++b) parents[b] = in.ConsumeIntegralInRange<int32_t>(-1, b - 1);

  bool null_positions = false, null_triangles = false, null_heads = false, null_tails = false,
       null_bones = false, null_weights = false;
  Expect expect = Expect::kInvalid;
  const int breakage = in.ConsumeIntegralInRange<int>(0, 2 * kBreakages);
  // Buffers keep the well-formed counts; a broken count is refused before
  // they are read.
  int32_t call_nv = nv, call_nt = nt, call_nb = nb;
  switch (breakage) {
    case kNegativeVertices:
      call_nv = fuzz::at_most(in, -1);
      break;
    case kNegativeTriangles:
      call_nt = fuzz::at_most(in, -1);
      break;
    case kNoBones:
      call_nb = 0;
      break;
    case kNegativeBones:
      call_nb = fuzz::at_most(in, -1);
      break;
    case kMaxInfluences:
      max_influences = fuzz::at_most(in, 0);
      break;
    case kSmoothing:
      smoothing = fuzz::at_most(in, -1);
      break;
    case kNonFinitePosition:
      if (nv == 0) {
        expect = Expect::kOk;
        break;
      }
      positions[in.ConsumeIntegralInRange<size_t>(0, positions.size() - 1)] =
          fuzz::non_finite<float>(in);
      break;
    case kNonFiniteBone:
      (in.ConsumeBool() ? heads : tails)[in.ConsumeIntegralInRange<size_t>(0, heads.size() - 1)] =
          fuzz::non_finite<float>(in);
      break;
    case kTriangleOutOfRange:
      if (nt == 0) {
        expect = Expect::kOk;
        break;
      }
      triangles[in.ConsumeIntegralInRange<size_t>(0, triangles.size() - 1)] =
          in.ConsumeBool()
              ? fuzz::at_least(in, nv)
              : fuzz::at_most(in, -1);
      break;
    case kZeroLengthBone: {
      const size_t b = in.ConsumeIntegralInRange<size_t>(0, size_t(nb) - 1);
      for (int c = 0; c < 3; ++c) tails[3 * b + c] = heads[3 * b + c];
      break;
    }
    case kNullPositions:
      null_positions = true;
      if (nv == 0) expect = Expect::kOk;
      break;
    case kNullTriangles:
      null_triangles = true;
      if (nt == 0) expect = Expect::kOk;
      break;
    case kNullHeads: null_heads = true; break;
    case kNullTails: null_tails = true; break;
    case kNullOutBones:
      null_bones = true;
      if (nv == 0) expect = Expect::kOk;
      break;
    case kNullOutWeights:
      null_weights = true;
      if (nv == 0) expect = Expect::kOk;
      break;
    case kUnknownFlags:
      flags |= 1u << in.ConsumeIntegralInRange(1, 31);
      break;
    case kParentOutOfRange:
      with_parents = true;
      parents[in.ConsumeIntegralInRange<size_t>(0, size_t(nb) - 1)] =
          in.ConsumeBool() ? fuzz::at_least(in, nb) : fuzz::at_most(in, -2);
      break;
    case kParentCycle: {
      // A bone made the child of itself or of one of its descendants.
      with_parents = true;
      const int32_t a = in.ConsumeIntegralInRange<int32_t>(0, nb - 1);
      std::vector<int32_t> below{a};
      for (int32_t b = a + 1; b < nb; ++b)
        for (int32_t x = parents[b]; x >= 0; x = parents[x])
          if (x == a) {
            below.push_back(b);
            break;
          }
      parents[a] = below[in.ConsumeIntegralInRange<size_t>(0, below.size() - 1)];
      break;
    }
    default:
      expect = Expect::kOk;
  }
  // Bones far from the mesh for its size (the tiny, far-off and wild
  // extents: 1e5 sizes and more) can leave a heat system too near singular
  // for double precision to factor: refused (skinkit_c.h), which is fine.
  // Scenes at one scale must succeed. Broken calls always fail, and so get
  // output buffers of no size: nothing may be written to them.
  if (expect == Expect::kOk && extent != 0) expect = Expect::kAny;

  const Block<float> positions_b(positions), heads_b(heads), tails_b(tails);
  const Block<int32_t> triangles_b(triangles), parents_b(parents);
  const size_t slots = expect != Expect::kInvalid ? size_t(nv) * size_t(max_influences) : 0;
  Block<int32_t> out_bones(slots);
  Block<float> out_weights(slots);
  const bool want_report = in.ConsumeBool();
  int32_t report[7] = {-1, -1, -1, -1, -1, -1, -1};
  FUZZ_TRACE("auto_weights: %d vertices, %d triangles, %d bones, K %d, smoothing %d, flags %u, "
             "breakage %d\n",
             call_nv, call_nt, call_nb, max_influences, smoothing, flags, breakage);
  if (fuzz::tracing()) {
    for (int32_t v = 0; v < nv; ++v)
      FUZZ_TRACE("  vertex %d: %.9g %.9g %.9g\n", v, positions[3 * v], positions[3 * v + 1],
                 positions[3 * v + 2]);
    for (int32_t t = 0; t < nt; ++t)
      FUZZ_TRACE("  triangle %d: %d %d %d\n", t, triangles[3 * t], triangles[3 * t + 1],
                 triangles[3 * t + 2]);
    for (int32_t b = 0; b < nb; ++b)
      FUZZ_TRACE("  bone %d: %.9g %.9g %.9g -> %.9g %.9g %.9g\n", b, heads[3 * b],
                 heads[3 * b + 1], heads[3 * b + 2], tails[3 * b], tails[3 * b + 1],
                 tails[3 * b + 2]);
  }
  const int32_t rc = fuzz::status(skinkit_auto_weights(
      call_nv, null_positions ? nullptr : positions_b.get(), call_nt,
      null_triangles ? nullptr : triangles_b.get(), call_nb, null_heads ? nullptr : heads_b.get(),
      null_tails ? nullptr : tails_b.get(), with_parents ? parents_b.get() : nullptr,
      max_influences, smoothing, flags,
      null_bones ? nullptr : out_bones.get(), null_weights ? nullptr : out_weights.get(),
      want_report ? report : nullptr));
  FUZZ_TRACE("  -> %d (%s)\n", rc, skinkit_last_error());
  fuzz::expect(rc, expect);
  if (rc != SKINKIT_OK) return 0;

  const int32_t k = max_influences;
  for (int32_t v = 0; v < nv; ++v) {
    const int32_t* bones = &out_bones[size_t(v) * k];
    const float* weights = &out_weights[size_t(v) * k];
    double sum = 0.0;
    for (int32_t j = 0; j < k; ++j) {
      FUZZ_CHECK(bones[j] >= 0 && bones[j] < nb);
      FUZZ_CHECK(weights[j] >= 0.0f && weights[j] <= 1.0f);  // also: not NaN
      if (j > 0) FUZZ_CHECK(weights[j] <= weights[j - 1]);
      if (weights[j] == 0.0f) FUZZ_CHECK(bones[j] == bones[0]);
      sum += weights[j];
    }
    FUZZ_CHECK(std::fabs(sum - 1.0) <= 1e-5 * k);
  }
  if (want_report) {
    for (int i = 0; i < 6; ++i) FUZZ_CHECK(report[i] >= 0);
    FUZZ_CHECK(report[0] <= nv);                                 // welded
    FUZZ_CHECK(report[1] <= nt);                                 // dropped triangles
    FUZZ_CHECK(report[2] <= nv - report[0]);                     // components
    FUZZ_CHECK(nv == 0 || report[2] >= 1);
    FUZZ_CHECK(report[3] <= report[2]);                          // hidden components
    FUZZ_CHECK(report[4] <= nv && report[5] <= nv);              // copied, unseen
    FUZZ_CHECK(report[6] == 0 || report[6] == 1);                // visibility ignored
    if (flags & SKINKIT_AUTO_WEIGHTS_NO_VISIBILITY) FUZZ_CHECK(report[6] == 0);
  }
  return 0;
}
