// SPDX-License-Identifier: GPL-3.0-or-later
// skinkit_skin_create, and skinkit_skin_info / skinkit_skin_destroy on what
// it makes. A random mesh, well-formed or broken in one of the ways the
// contract names (counts, NaN and infinity, indices and CSR offsets out of
// range, null pointers, singular bind matrices, unknown flags): the status
// must be OK for the first and INVALID_ARGUMENT for the second, a refused
// call leaves *out_skin null, and a bound skin reports the packing that
// skinkit_c.h describes and deforms its rest pose to its rest shape.
#include "fuzz_util.hpp"

namespace {

enum Breakage {
  kNegativeVertices,
  kNegativeBones,
  kHugeBones,
  kNonFinitePosition,
  kNonFiniteNormal,
  kBadWeight,
  kBoneOutOfRange,
  kFirstOffset,
  kDecreasingOffset,
  kOffsetPastEnd,
  kNullPositions,
  kNullBind,
  kNullOffsets,
  kNullBones,
  kNullWeights,
  kSingularBind,
  kUnknownFlags,
  kNullOut,
  kBreakages
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using fuzz::Expect;
  FuzzedDataProvider in(data, size);
  fuzz::Mesh m = fuzz::make_mesh(in, 64, 12);
  int32_t nv = m.nv, nb = m.nb, flags = int32_t(m.flags);
  // Which pointers are passed as null.
  bool positions = true, normals = !m.normals.empty(), bind = true, offsets = true, bones = true,
       weights = true;
  skinkit_skin* skin = nullptr;
  skinkit_skin** out = &skin;
  const size_t nnz = m.bones.size();

  // About half of the inputs stay well-formed; a breakage that does not
  // apply to this mesh (a NaN weight without weights) leaves it well-formed.
  Expect expect = Expect::kInvalid;
  const int breakage = in.ConsumeIntegralInRange<int>(0, 2 * kBreakages);
  switch (breakage) {
    case kNegativeVertices:
      nv = fuzz::at_most(in, -1);
      break;
    case kNegativeBones:
      nb = fuzz::at_most(in, -1);
      break;
    case kHugeBones:
      // Refused before bind_matrices (#B by 16 doubles, not that long here)
      // is read.
      nb = fuzz::at_least(in, (1 << 24) + 1);
      break;
    case kNonFinitePosition:
      if (nv == 0) {
        expect = Expect::kOk;
        break;
      }
      m.positions[in.ConsumeIntegralInRange<size_t>(0, m.positions.size() - 1)] =
          fuzz::non_finite<float>(in);
      break;
    case kNonFiniteNormal:
      if (m.normals.empty() || nv == 0) {
        expect = Expect::kOk;
        break;
      }
      m.normals[in.ConsumeIntegralInRange<size_t>(0, m.normals.size() - 1)] =
          fuzz::non_finite<float>(in);
      break;
    case kBadWeight:
      if (nnz == 0) {
        expect = Expect::kOk;
        break;
      }
      m.weights[in.ConsumeIntegralInRange<size_t>(0, nnz - 1)] =
          in.ConsumeBool() ? fuzz::non_finite<float>(in)
                           : -std::max(std::fabs(fuzz::wild<float>(in)),
                                       std::numeric_limits<float>::denorm_min());
      break;
    case kBoneOutOfRange:
      if (nnz == 0) {
        expect = Expect::kOk;
        break;
      }
      m.bones[in.ConsumeIntegralInRange<size_t>(0, nnz - 1)] =
          in.ConsumeBool()
              ? fuzz::at_least(in, nb)
              : fuzz::at_most(in, -1);
      break;
    case kFirstOffset:
      if (nv == 0) {
        expect = Expect::kOk;
        break;
      }
      m.offsets[0] = in.ConsumeBool() ? in.ConsumeIntegralInRange<int32_t>(1, 1 << 20)
                                      : in.ConsumeIntegralInRange<int32_t>(-(1 << 20), -1);
      break;
    case kDecreasingOffset: {
      if (nv == 0) {
        expect = Expect::kOk;
        break;
      }
      const int32_t v = in.ConsumeIntegralInRange<int32_t>(1, nv);
      m.offsets[v] = m.offsets[v - 1] - in.ConsumeIntegralInRange<int32_t>(1, 1 << 20);
      break;
    }
    case kOffsetPastEnd: {
      // An inner offset beyond offsets[V], the length of bones and weights:
      // the offsets decrease after it, and nothing past the end may be read.
      if (nv < 2) {
        expect = Expect::kOk;
        break;
      }
      const int32_t v = in.ConsumeIntegralInRange<int32_t>(1, nv - 1);
      m.offsets[v] = m.offsets[nv] + in.ConsumeIntegralInRange<int32_t>(1, 64);
      break;
    }
    case kNullPositions:
      positions = false;
      if (nv == 0) expect = Expect::kOk;
      break;
    case kNullBind:
      bind = false;
      if (nb == 0) expect = Expect::kOk;
      break;
    case kNullOffsets:
      offsets = false;
      if (nv == 0) expect = Expect::kOk;
      break;
    case kNullBones:
    case kNullWeights:
      // Refused for #V > 0 even when offsets[V] is 0 (skinkit_c.h).
      (breakage == kNullBones ? bones : weights) = false;
      if (nv == 0) expect = Expect::kOk;
      break;
    case kSingularBind: {
      if (nb == 0) {
        expect = Expect::kOk;
        break;
      }
      double* b = &m.bind[16 * in.ConsumeIntegralInRange<size_t>(0, size_t(nb) - 1)];
      switch (in.ConsumeIntegralInRange(0, 3)) {
        case 0: b[1] = b[5] = b[9] = 0.0; break;  // zero-length bone: no Y axis
        case 1: std::fill(b, b + 16, 0.0); break;
        case 2: b[in.ConsumeIntegralInRange(0, 15)] = fuzz::non_finite<double>(in); break;
        default: b[0] = b[4] = b[8] = 0.0; break;  // zero-scale X axis
      }
      break;
    }
    case kUnknownFlags:
      flags |= int32_t(1u << in.ConsumeIntegralInRange(1, 31));
      break;
    case kNullOut:
      out = nullptr;
      break;
    default:
      expect = Expect::kOk;
  }

  FUZZ_TRACE("create: %d vertices, %d bones, %zu influences, breakage %d\n", nv, nb, nnz,
             breakage);
  const fuzz::Block<float> positions_b(m.positions), normals_b(m.normals), weights_b(m.weights);
  const fuzz::Block<double> bind_b(m.bind);
  const fuzz::Block<int32_t> offsets_b(m.offsets), bones_b(m.bones);
  const int32_t rc = fuzz::status(skinkit_skin_create(
      nv, positions ? positions_b.get() : nullptr, normals ? normals_b.get() : nullptr, nb,
      bind ? bind_b.get() : nullptr, offsets ? offsets_b.get() : nullptr,
      bones ? bones_b.get() : nullptr, weights ? weights_b.get() : nullptr, m.max_influences,
      uint32_t(flags), out));
  fuzz::expect(rc, expect);
  if (rc != SKINKIT_OK) {
    FUZZ_CHECK(skin == nullptr);  // skinkit_c.h: set to NULL on failure
    skinkit_skin_destroy(nullptr);
    return 0;
  }
  FUZZ_CHECK(skin != nullptr);

  // Sizes, through any subset of the output pointers.
  int32_t info[5] = {-1, -1, -1, -1, -1};
  const unsigned mask = in.ConsumeIntegral<uint8_t>() | 1u;  // always one, at least
  FUZZ_CHECK(fuzz::status(skinkit_skin_info(skin, mask & 1 ? &info[0] : nullptr,
                                            mask & 2 ? &info[1] : nullptr,
                                            mask & 4 ? &info[2] : nullptr,
                                            mask & 8 ? &info[3] : nullptr,
                                            mask & 16 ? &info[4] : nullptr)) == SKINKIT_OK);
  const fuzz::Packing p = fuzz::expected_packing(m);
  FUZZ_TRACE("info %d %d %d %d %d, expected K %d pruned %d rest %d (exact %d), max_influences %d\n",
             info[0], info[1], info[2], info[3], info[4], p.per_vertex, p.pruned, p.rest,
             int(p.exact), m.max_influences);
  FUZZ_CHECK(info[0] == m.nv);
  if (mask & 2) FUZZ_CHECK(info[1] == m.nb);
  if (mask & 4) FUZZ_CHECK(info[2] == p.per_vertex);
  if ((mask & 8) && p.exact) FUZZ_CHECK(info[3] == p.pruned);
  if ((mask & 16) && p.exact) FUZZ_CHECK(info[4] == p.rest);
  fuzz::check_rest_pose(skin, m);
  skinkit_skin_destroy(skin);
  return 0;
}
