// SPDX-License-Identifier: GPL-3.0-or-later
// The subdivision library (cpp/osd/skinkit_osd.h): skinkit_subdivider_create,
// _info, _faces, _apply, _destroy and skinkit_osd_last_error. A cage that is
// either a clean grid of quads or a random polygon soup (repeated, flipped
// and non-manifold faces, isolated vertices), creases, levels and boundary
// rules, well-formed or broken in one way (counts, face sizes, indices out
// of range, null pointers, levels and rules out of range). Properties: the
// status the contract predicts (OpenSubdiv may refuse a soup); on success
// the refined faces index refined vertices, and apply is affine: a constant
// cage stays constant and a translated cage comes out translated.
#include "fuzz_util.hpp"
#include "skinkit_osd.h"

namespace {

using fuzz::Block;
using fuzz::Expect;

int32_t status(int32_t rc) { return fuzz::status(rc, skinkit_osd_last_error); }

enum Breakage {
  kNoVertices,
  kNoFaces,
  kNullSizes,
  kNullIndices,
  kSmallFace,
  kIndexOutOfRange,
  kNegativeCreases,
  kNullCreases,
  kCreaseOutOfRange,
  kLevel,
  kBoundary,
  kNullOut,
  kBreakages
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  std::vector<int32_t> sizes, indices;
  int32_t nv;
  const bool grid = in.ConsumeBool();
  if (grid) {  // a manifold sheet of (w - 1) x (h - 1) quads
    const int32_t w = in.ConsumeIntegralInRange(2, 6), h = in.ConsumeIntegralInRange(2, 6);
    nv = w * h;
    for (int32_t y = 0; y + 1 < h; ++y)
      for (int32_t x = 0; x + 1 < w; ++x) {
        sizes.push_back(4);
        const int32_t v = y * w + x;
        indices.insert(indices.end(), {v, v + 1, v + w + 1, v + w});
      }
  } else {
    nv = in.ConsumeIntegralInRange(1, 24);
    const int32_t nf = in.ConsumeIntegralInRange(1, 12);
    for (int32_t f = 0; f < nf; ++f) {
      const int32_t n = in.ConsumeIntegralInRange(3, 6);
      sizes.push_back(n);
      for (int32_t k = 0; k < n; ++k) indices.push_back(in.ConsumeIntegralInRange(0, nv - 1));
    }
  }
  const int32_t nf = int32_t(sizes.size());
  int32_t nc = in.ConsumeIntegralInRange(0, 6);
  std::vector<int32_t> creases(2 * size_t(nc));
  std::vector<float> crease_weights(static_cast<size_t>(nc));
  for (int32_t c = 0; c < nc; ++c) {
    const size_t f = in.ConsumeIntegralInRange<size_t>(0, size_t(nf) - 1);
    size_t first = 0;
    for (size_t g = 0; g < f; ++g) first += size_t(sizes[g]);
    const int32_t k = in.ConsumeIntegralInRange(0, sizes[f] - 1);
    // Mostly an edge of a face; now and then any pair (not an edge: ignored).
    creases[2 * c] = indices[first + k];
    creases[2 * c + 1] = in.ConsumeIntegralInRange(0, 7) == 0
                             ? in.ConsumeIntegralInRange(0, nv - 1)
                             : indices[first + (k + 1) % sizes[f]];
    crease_weights[c] = in.ConsumeBool() ? in.ConsumeFloatingPointInRange<float>(0.0f, 1.0f)
                                         : (in.ConsumeBool() ? fuzz::wild<float>(in)
                                                             : fuzz::non_finite<float>(in));
  }
  // Refined size ~ faces 4^level: kept to a few thousand quads.
  int32_t level = in.ConsumeIntegralInRange(1, nf <= 2 ? 5 : nf <= 8 ? 3 : 2);
  int32_t boundary = in.ConsumeIntegralInRange(0, 1);

  int32_t call_nv = nv, call_nf = nf, call_nc = nc;
  bool null_sizes = false, null_indices = false, null_creases = false, null_out = false;
  // A soup may be refused as non-manifold; a grid must not be.
  Expect expect = grid ? Expect::kOk : Expect::kAny;
  const int breakage = in.ConsumeIntegralInRange(0, 2 * kBreakages);
  switch (breakage) {
    case kNoVertices:
      call_nv = fuzz::at_most(in, 0);
      expect = Expect::kInvalid;
      break;
    case kNoFaces:
      call_nf = fuzz::at_most(in, 0);
      expect = Expect::kInvalid;
      break;
    case kNullSizes: null_sizes = true; expect = Expect::kInvalid; break;
    case kNullIndices: null_indices = true; expect = Expect::kInvalid; break;
    case kSmallFace:
      // Refused before face_indices, which still holds the old sizes' sum.
      sizes[in.ConsumeIntegralInRange<size_t>(0, sizes.size() - 1)] =
          fuzz::at_most(in, 2);
      expect = Expect::kInvalid;
      break;
    case kIndexOutOfRange:
      indices[in.ConsumeIntegralInRange<size_t>(0, indices.size() - 1)] =
          in.ConsumeBool()
              ? fuzz::at_least(in, nv)
              : fuzz::at_most(in, -1);
      expect = Expect::kInvalid;
      break;
    case kNegativeCreases:
      call_nc = fuzz::at_most(in, -1);
      expect = Expect::kInvalid;
      break;
    case kNullCreases:
      null_creases = true;
      if (nc > 0) expect = Expect::kInvalid;
      break;
    case kCreaseOutOfRange:
      if (nc > 0) {
        creases[in.ConsumeIntegralInRange<size_t>(0, creases.size() - 1)] =
            in.ConsumeBool()
                ? fuzz::at_least(in, nv)
                : fuzz::at_most(in, -1);
        expect = Expect::kInvalid;
      }
      break;
    case kLevel:
      level = in.ConsumeBool() ? fuzz::at_most(in, 0)
                               : fuzz::at_least(in, 7);
      expect = Expect::kInvalid;
      break;
    case kBoundary:
      boundary = in.ConsumeBool() ? fuzz::at_least(in, 2)
                                  : fuzz::at_most(in, -1);
      expect = Expect::kInvalid;
      break;
    case kNullOut: null_out = true; expect = Expect::kInvalid; break;
    default: break;
  }

  const Block<int32_t> sizes_b(sizes), indices_b(indices), creases_b(creases);
  const Block<float> weights_b(crease_weights);
  skinkit_subdivider* s = nullptr;
  const int32_t rc = status(skinkit_subdivider_create(
      call_nv, call_nf, null_sizes ? nullptr : sizes_b.get(),
      null_indices ? nullptr : indices_b.get(), call_nc, null_creases ? nullptr : creases_b.get(),
      null_creases ? nullptr : weights_b.get(), level, boundary, null_out ? nullptr : &s));
  FUZZ_TRACE("subdivider_create: %d vertices, %d faces (grid %d), %d creases, level %d, boundary "
             "%d, breakage %d -> %d (%s)\n",
             call_nv, call_nf, int(grid), call_nc, level, boundary, breakage, rc,
             skinkit_osd_last_error());
  fuzz::expect(rc, expect, skinkit_osd_last_error);

  // The null handle, each entry point.
  int32_t refined_v = -1, refined_f = -1;
  FUZZ_CHECK(status(skinkit_subdivider_info(nullptr, &refined_v, &refined_f)) == 1);
  FUZZ_CHECK(refined_v == -1 && refined_f == -1);
  FUZZ_CHECK(status(skinkit_subdivider_faces(nullptr, &refined_v)) == 1);
  skinkit_subdivider_destroy(nullptr);
  if (rc != 0) {
    FUZZ_CHECK(s == nullptr);
    return 0;
  }
  FUZZ_CHECK(s != nullptr);

  FUZZ_CHECK(status(skinkit_subdivider_info(s, in.ConsumeBool() ? &refined_v : nullptr,
                                            &refined_f)) == 0);
  FUZZ_CHECK(status(skinkit_subdivider_info(s, &refined_v, nullptr)) == 0);
  FUZZ_CHECK(refined_v >= 1 && refined_f >= 1);
  if (grid) {
    // Catmull-Clark on quads: four per face and level.
    int64_t want = nf;
    for (int32_t l = 0; l < level; ++l) want *= 4;
    FUZZ_CHECK(refined_f == want);
  }
  Block<int32_t> faces(4 * size_t(refined_f));
  FUZZ_CHECK(status(skinkit_subdivider_faces(s, nullptr)) == 1);
  FUZZ_CHECK(status(skinkit_subdivider_faces(s, faces.get())) == 0);
  for (size_t i = 0; i < faces.size(); ++i) FUZZ_CHECK(faces[i] >= 0 && faces[i] < refined_v);

  // Affine: refined points are weighted sums of cage points, weights
  // summing to one.
  Block<float> cage(3 * size_t(nv)), shifted(3 * size_t(nv)), flat(3 * size_t(nv));
  Block<float> out(3 * size_t(refined_v)), out_shifted(3 * size_t(refined_v)),
      out_flat(3 * size_t(refined_v));
  const float shift[3] = {in.ConsumeFloatingPointInRange<float>(-100.0f, 100.0f),
                          in.ConsumeFloatingPointInRange<float>(-100.0f, 100.0f),
                          in.ConsumeFloatingPointInRange<float>(-100.0f, 100.0f)};
  for (size_t i = 0; i < cage.size(); ++i) {
    cage[i] = in.ConsumeFloatingPointInRange<float>(-10.0f, 10.0f);
    shifted[i] = cage[i] + shift[i % 3];
    flat[i] = shift[i % 3];
  }
  FUZZ_CHECK(status(skinkit_subdivider_apply(nullptr, cage.get(), out.get())) == 1);
  FUZZ_CHECK(status(skinkit_subdivider_apply(s, nullptr, out.get())) == 1);
  FUZZ_CHECK(status(skinkit_subdivider_apply(s, cage.get(), nullptr)) == 1);
  FUZZ_CHECK(status(skinkit_subdivider_apply(s, cage.get(), out.get())) == 0);
  FUZZ_CHECK(status(skinkit_subdivider_apply(s, shifted.get(), out_shifted.get())) == 0);
  FUZZ_CHECK(status(skinkit_subdivider_apply(s, flat.get(), out_flat.get())) == 0);
  for (size_t i = 0; i < out.size(); ++i) {
    FUZZ_CHECK(std::isfinite(out[i]));
    FUZZ_CHECK(std::fabs(out_flat[i] - shift[i % 3]) <= 1e-4f * (1.0f + std::fabs(shift[i % 3])));
    FUZZ_CHECK(std::fabs(out_shifted[i] - (out[i] + shift[i % 3])) <= 1e-3f);
  }
  skinkit_subdivider_destroy(s);
  return 0;
}
