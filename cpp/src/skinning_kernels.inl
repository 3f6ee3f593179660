// SPDX-License-Identifier: GPL-3.0-or-later
// The skinning loops, compiled once per instruction set: each of
// skinning.cpp (baseline), skinning_avx2.cpp and skinning_avx512.cpp defines
// SKINKIT_ISA_NS and includes this file. Everything here has internal linkage
// or lives in that namespace, and nothing calls out to inline functions of
// other headers (only compiler builtins), so no code compiled for one
// instruction set can be picked by the linker for another (the
// one-definition-rule trap of per-file -m flags).
//
// Per vertex: build the vertex's affine map M (by columns, object space),
// then write M p, cof(M) n and A t. The arithmetic is written with GCC/Clang
// vector extensions: a palette entry is one 16-float vector, so the blend is
// K fused multiply-adds of 16 lanes (one AVX-512 register, two AVX2 ones,
// four SSE ones), and the rest works on 4-lane columns. The method's variant
// and the optional outputs are template parameters: no per-vertex branches.

#ifndef SKINKIT_ISA_NS
#error "define SKINKIT_ISA_NS before including skinning_kernels.inl"
#endif

#include <cstddef>

#include "skinkit/skinning.hpp"

namespace skinkit {
namespace SKINKIT_ISA_NS {
namespace {

typedef float v4 __attribute__((vector_size(16)));
typedef float v8 __attribute__((vector_size(32)));
typedef float v16 __attribute__((vector_size(64)));

#define SK_INLINE inline __attribute__((always_inline))

template <class Idx>
SK_INLINE const Idx* bones_of(const SkinningJob& job);
template <>
SK_INLINE const uint8_t* bones_of<uint8_t>(const SkinningJob& job) {
  return job.bones_u8;
}
template <>
SK_INLINE const uint16_t* bones_of<uint16_t>(const SkinningJob& job) {
  return job.bones_u16;
}
template <>
SK_INLINE const int32_t* bones_of<int32_t>(const SkinningJob& job) {
  return job.bones;
}

// An affine map by columns: p' = c0 x + c1 y + c2 z + c3 (lane 3 unused).
struct Mat {
  v4 c0, c1, c2, c3;
};

SK_INLINE v16 load16(const ColumnAffine& a) {
  v16 r;
  __builtin_memcpy(&r, a.c, sizeof r);
  return r;
}

SK_INLINE Mat to_mat(const ColumnAffine& a) {
  Mat m;
  __builtin_memcpy(&m, a.c, sizeof m);
  return m;
}

// From three scalar loads: a 12-byte memcpy into a 16-byte vector would
// make the CPU forward a partial store, a stall per vertex.
SK_INLINE v4 load3(const float* p) { return v4{p[0], p[1], p[2], 0.0f}; }

// Two lanes and one (no round trip through the stack, as a 12-byte memcpy
// of a vector compiles to).
typedef float v2 __attribute__((vector_size(8)));
SK_INLINE void store3(float* p, v4 v) {
  const v2 xy = __builtin_shufflevector(v, v, 0, 1);
  __builtin_memcpy(p, &xy, sizeof xy);
  p[2] = v[2];
}

// Streaming (non-temporal) stores of whole 16-byte pieces, for outputs far
// larger than the caches (SkinningJob::stream_outputs; 16-byte aligned).
// They skip reading each output line before writing it (for positions 12 of
// the 56 bytes a vertex moves) and do not evict the inputs from the caches.
// The same bits as plain stores. stream_fence() ends a block's streaming.
SK_INLINE void stream4(float* p, v4 v) {
#if defined(__clang__)
  __builtin_nontemporal_store(v, reinterpret_cast<v4*>(p));
#elif defined(__SSE__)
  __builtin_ia32_movntps(p, v);
#else
  __builtin_memcpy(p, &v, sizeof v);
#endif
}

SK_INLINE void stream_fence() {
#if defined(__SSE__)
  __builtin_ia32_sfence();
#endif
}

// Four vertices' (x, y, z, -) as 12 packed floats, three 16-byte stores.
SK_INLINE void stream3x4(float* p, v4 a, v4 b, v4 c, v4 d) {
  stream4(p, __builtin_shufflevector(a, b, 0, 1, 2, 4));
  stream4(p + 4, __builtin_shufflevector(b, c, 1, 2, 4, 5));
  stream4(p + 8, __builtin_shufflevector(c, d, 2, 4, 5, 6));
}

// Outputs are written once and not read: ask for their cache lines early
// (the write of a missing line otherwise waits for it to be read from
// memory, and the stores back up). About 6 KB ahead, once per 16 vertices
// (192 bytes, three lines) of each output.
constexpr int64_t kPrefetchVertices = 512;
SK_INLINE void prefetch_out(float* out, int64_t v, int64_t end) {
  if ((v & 15) != 0 || v + kPrefetchVertices >= end) return;
  const char* p = reinterpret_cast<const char*>(out + 3 * (v + kPrefetchVertices));
  __builtin_prefetch(p, 1, 3);
  __builtin_prefetch(p + 64, 1, 3);
  __builtin_prefetch(p + 128, 1, 3);
}

SK_INLINE v4 splat(float x) { return v4{x, x, x, x}; }

SK_INLINE v4 point(const Mat& m, const float* p) {
  return m.c0 * p[0] + m.c1 * p[1] + m.c2 * p[2] + m.c3;
}

SK_INLINE v4 point(const Mat& m, v4 p) { return m.c0 * p[0] + m.c1 * p[1] + m.c2 * p[2] + m.c3; }

SK_INLINE v4 linear(const Mat& m, v4 p) { return m.c0 * p[0] + m.c1 * p[1] + m.c2 * p[2]; }

// a * b (b first).
SK_INLINE Mat compose(const Mat& a, const Mat& b) {
  return {linear(a, b.c0), linear(a, b.c1), linear(a, b.c2), point(a, b.c3)};
}

SK_INLINE v4 cross(v4 a, v4 b) {
  const v4 a1 = __builtin_shufflevector(a, a, 1, 2, 0, 3);
  const v4 b1 = __builtin_shufflevector(b, b, 1, 2, 0, 3);
  const v4 c = a * b1 - a1 * b;  // (a x b) rotated by one lane
  return __builtin_shufflevector(c, c, 1, 2, 0, 3);
}

// cof(A) n: the columns of cof(A) are a1 x a2, a2 x a0, a0 x a1.
SK_INLINE v4 cofactor(const Mat& m, const float* n) {
  return cross(m.c1, m.c2) * n[0] + cross(m.c2, m.c0) * n[1] + cross(m.c0, m.c1) * n[2];
}

SK_INLINE void store_unit(float* out, v4 n) {
  const float len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
  // A degenerate vector stays zero rather than becoming NaN.
  const float inv = len2 > 0.0f ? 1.0f / __builtin_sqrtf(len2) : 0.0f;
  store3(out, n * inv);
}

// The affine map of two 8-lane halves (columns 0-1, columns 2-3).
SK_INLINE Mat mat_of_halves(v8 lo, v8 hi) {
  return {__builtin_shufflevector(lo, lo, 0, 1, 2, 3), __builtin_shufflevector(lo, lo, 4, 5, 6, 7),
          __builtin_shufflevector(hi, hi, 0, 1, 2, 3), __builtin_shufflevector(hi, hi, 4, 5, 6, 7)};
}

// blend_rows: the blended map as two 8-lane halves (columns 0-1, columns
// 2-3), what the 8-vertex steps transpose; blend(): the same as columns.
// The same operations in the same order either way.
#if defined(__AVX512F__) || defined(__AVX__)
#if defined(__AVX__) && !defined(__AVX512F__)
// Two 8-lane halves, one AVX2 register each (a 16-lane vector would be split
// through memory here).
SK_INLINE void load8x2(const ColumnAffine& a, v8& lo, v8& hi) {
  __builtin_memcpy(&lo, a.c, sizeof lo);
  __builtin_memcpy(&hi, a.c + 8, sizeof hi);
}
#endif

template <class Idx>
SK_INLINE void blend_rows(const ColumnAffine* palette, const Idx* bones, const float* weights,
                          int32_t k, v8& lo, v8& hi) {
#if defined(__AVX512F__)
  // One 16-lane register per palette entry.
  v16 acc = load16(palette[bones[0]]) * weights[0];
  for (int32_t j = 1; j < k; ++j) acc += load16(palette[bones[j]]) * weights[j];
  lo = __builtin_shufflevector(acc, acc, 0, 1, 2, 3, 4, 5, 6, 7);
  hi = __builtin_shufflevector(acc, acc, 8, 9, 10, 11, 12, 13, 14, 15);
#else
  // Accumulated in locals (through the references, GCC copies the first
  // entry to the destination and reads it back). Stored whole by the
  // 8-vertex steps, the transpose's loads are forwarded from the stores (two
  // 16-byte stores read back by one 32-byte load are not).
  v8 l, h;
  load8x2(palette[bones[0]], l, h);
  l *= weights[0];
  h *= weights[0];
  for (int32_t j = 1; j < k; ++j) {
    v8 a, b;
    load8x2(palette[bones[j]], a, b);
    l += a * weights[j];
    h += b * weights[j];
  }
  lo = l;
  hi = h;
#endif
}

template <class Idx>
SK_INLINE Mat blend(const ColumnAffine* palette, const Idx* bones, const float* weights,
                    int32_t k) {
  v8 lo, hi;
  blend_rows(palette, bones, weights, k, lo, hi);
  return mat_of_halves(lo, hi);
}
#else
// Baseline SSE2: four 4-lane columns.
template <class Idx>
SK_INLINE Mat blend(const ColumnAffine* palette, const Idx* bones, const float* weights,
                    int32_t k) {
  Mat acc = to_mat(palette[bones[0]]);
  const float w0 = weights[0];
  acc.c0 *= w0;
  acc.c1 *= w0;
  acc.c2 *= w0;
  acc.c3 *= w0;
  for (int32_t j = 1; j < k; ++j) {
    const Mat m = to_mat(palette[bones[j]]);
    const float w = weights[j];
    acc.c0 += m.c0 * w;
    acc.c1 += m.c1 * w;
    acc.c2 += m.c2 * w;
    acc.c3 += m.c3 * w;
  }
  return acc;
}

template <class Idx>
SK_INLINE void blend_rows(const ColumnAffine* palette, const Idx* bones, const float* weights,
                          int32_t k, v8& lo, v8& hi) {
  const Mat m = blend(palette, bones, weights, k);
  lo = __builtin_shufflevector(m.c0, m.c1, 0, 1, 2, 3, 4, 5, 6, 7);
  hi = __builtin_shufflevector(m.c2, m.c3, 0, 1, 2, 3, 4, 5, 6, 7);
}
#endif

SK_INLINE v8 load8(const DualQuatf& q) {
  v8 r;
  __builtin_memcpy(&r, &q, sizeof r);
  return r;
}

SK_INLINE v4 lo4(v8 a) { return __builtin_shufflevector(a, a, 0, 1, 2, 3); }
SK_INLINE v4 hi4(v8 a) { return __builtin_shufflevector(a, a, 4, 5, 6, 7); }

// blend_dq from the entries signed per pivot (bones[0]) at the frame's start.
template <class Idx>
SK_INLINE v8 blend_signed_dq(const SkinningJob& job, const Idx* bones, const float* weights,
                             int32_t k) {
  const DualQuatf* row = job.signed_dq + static_cast<size_t>(bones[0]) * job.palette_size;
  v8 acc = load8(row[bones[0]]) * weights[0];
  for (int32_t j = 1; j < k; ++j) acc += load8(row[bones[j]]) * weights[j];
  return acc;
}

// COR and BLEND with signed entries: blend_signed_dq and blend_rows(). On
// AVX2 in one pass over the influences, one byte offset per bone for both
// palettes (a DQ entry is 32 bytes, an affine one 64: the same offset scaled
// by 2); the same operations in the same order as the two separate blends.
template <class Idx>
SK_INLINE void blend_signed_dq_and_lbs(const SkinningJob& job, const Idx* bones,
                                       const float* weights, int32_t k, v8& q, v8& lo, v8& hi) {
#if defined(__AVX__) && !defined(__AVX512F__)
  static_assert(sizeof(DualQuatf) == 32 && sizeof(ColumnAffine) == 64);
  const char* row = reinterpret_cast<const char*>(job.signed_dq +
                                                  static_cast<size_t>(bones[0]) * job.palette_size);
  const char* lbs = reinterpret_cast<const char*>(job.lbs_palette);
  auto at = [](const char* p) {
    v8 r;
    __builtin_memcpy(&r, p, sizeof r);
    return r;
  };
  size_t off = static_cast<size_t>(bones[0]) * 32;
  const float w0 = weights[0];
  v8 acc = at(row + off) * w0;
  v8 l = at(lbs + 2 * off) * w0, h = at(lbs + 2 * off + 32) * w0;
  for (int32_t j = 1; j < k; ++j) {
    off = static_cast<size_t>(bones[j]) * 32;
    const float w = weights[j];
    acc += at(row + off) * w;
    l += at(lbs + 2 * off) * w;
    h += at(lbs + 2 * off + 32) * w;
  }
  q = acc;
  lo = l;
  hi = h;
#else
  q = blend_signed_dq(job, bones, weights, k);
  blend_rows(job.lbs_palette, bones, weights, k, lo, hi);
#endif
}

// Blended dual quaternion (real in lanes 0-3, dual in 4-7), each bone's sign
// aligned with the vertex's heaviest influence. Not normalized.
// kMaySign = false: the caller knows job.signed_dq is null.
template <bool kMaySign = true, class Idx>
SK_INLINE v8 blend_dq(const SkinningJob& job, const Idx* bones, const float* weights,
                      int32_t k) {
  if (kMaySign && job.signed_dq) return blend_signed_dq(job, bones, weights, k);
  const DualQuatf* palette = job.dq_palette;
  const v8 pivot = load8(palette[bones[0]]);
  v8 acc = pivot * weights[0];
  if (job.sign_table) {
    const float* signs = job.sign_table + static_cast<size_t>(bones[0]) * job.palette_size;
    for (int32_t j = 1; j < k; ++j) acc += load8(palette[bones[j]]) * (weights[j] * signs[bones[j]]);
    return acc;
  }
  for (int32_t j = 1; j < k; ++j) {
    const v8 q = load8(palette[bones[j]]);
    const v4 prod = lo4(q) * lo4(pivot);
    const float dot = (prod[0] + prod[1]) + (prod[2] + prod[3]);
    acc += q * __builtin_copysignf(weights[j], dot);
  }
  return acc;
}

// Rotation columns of the non-unit quaternion (w, x, y, z), normalized.
// Returns 1/|q|^2.
SK_INLINE float rotation_of(v8 q, Mat& m) {
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  const float len2 = w * w + x * x + y * y + z * z;
  const float inv = 1.0f / len2;  // len2 >= (heaviest weight)^2 > 0
  m.c0 = v4{w * w + x * x - y * y - z * z, 2 * (x * y + w * z), 2 * (x * z - w * y), 0} * inv;
  m.c1 = v4{2 * (x * y - w * z), w * w - x * x + y * y - z * z, 2 * (y * z + w * x), 0} * inv;
  m.c2 = v4{2 * (x * z + w * y), 2 * (y * z - w * x), w * w - x * x - y * y + z * z, 0} * inv;
  return inv;
}

// The rigid map of a blended dual quaternion (DLB normalization): rotation
// of the real part, translation 2 vec(d conj(r)) / |r|^2.
SK_INLINE Mat dq_affine(v8 q) {
  Mat m;
  const float inv = rotation_of(q, m);
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  const float d0 = q[4], d1 = q[5], d2 = q[6], d3 = q[7];
  m.c3 = v4{-d0 * x + w * d1 - d2 * z + y * d3, -d0 * y + d1 * z - x * d3 + w * d2,
            -d0 * z + x * d2 + w * d3 - d1 * y, 0} *
         (2 * inv);
  return m;
}

// Quaternion form of a rigid blend, for the fast kernels: r = (w, x, y, z)
// non-unit, u = its vector part in lanes 0-2, s = 1/|r|^2.
struct QuatForm {
  v4 u;
  float w, s;
};

SK_INLINE QuatForm quat_form(v4 r) {
  const v4 sq = r * r;
  return {__builtin_shufflevector(r, r, 1, 2, 3, 0), r[0],
          1.0f / (sq[0] + sq[1] + sq[2] + sq[3])};  // >= (heaviest weight)^2 > 0
}

// R(r) v for a non-unit r: v + s (w t + u x t), t = 2 u x v.
SK_INLINE v4 rotate(const QuatForm& q, v4 v) {
  const v4 t = cross(q.u, v) * 2.0f;
  return v + (t * q.w + cross(q.u, t)) * q.s;
}

// Translation of a blended dual quaternion: 2 vec(d conj(r)) / |r|^2.
SK_INLINE v4 translation(const QuatForm& q, v4 d) {
  const v4 du = __builtin_shufflevector(d, d, 1, 2, 3, 0);
  return (du * q.w - q.u * d[0] + cross(q.u, du)) * (2.0f * q.s);
}

// --- 8 vertices at a time, for the rigid kernels ---------------------------
// The dual quaternions are blended per vertex (contiguous loads), then the
// eight blends are transposed so that normalization, rotation and
// translation run one vertex per lane, with no shuffles or horizontal sums.

typedef int32_t v8i __attribute__((vector_size(32)));

// In place: rows[i] lane c -> rows[c] lane i.
SK_INLINE void transpose8(v8* r) {
  const v8 t0 = __builtin_shufflevector(r[0], r[1], 0, 8, 1, 9, 4, 12, 5, 13);
  const v8 t1 = __builtin_shufflevector(r[0], r[1], 2, 10, 3, 11, 6, 14, 7, 15);
  const v8 t2 = __builtin_shufflevector(r[2], r[3], 0, 8, 1, 9, 4, 12, 5, 13);
  const v8 t3 = __builtin_shufflevector(r[2], r[3], 2, 10, 3, 11, 6, 14, 7, 15);
  const v8 t4 = __builtin_shufflevector(r[4], r[5], 0, 8, 1, 9, 4, 12, 5, 13);
  const v8 t5 = __builtin_shufflevector(r[4], r[5], 2, 10, 3, 11, 6, 14, 7, 15);
  const v8 t6 = __builtin_shufflevector(r[6], r[7], 0, 8, 1, 9, 4, 12, 5, 13);
  const v8 t7 = __builtin_shufflevector(r[6], r[7], 2, 10, 3, 11, 6, 14, 7, 15);
  const v8 u0 = __builtin_shufflevector(t0, t2, 0, 1, 8, 9, 4, 5, 12, 13);
  const v8 u1 = __builtin_shufflevector(t0, t2, 2, 3, 10, 11, 6, 7, 14, 15);
  const v8 u2 = __builtin_shufflevector(t1, t3, 0, 1, 8, 9, 4, 5, 12, 13);
  const v8 u3 = __builtin_shufflevector(t1, t3, 2, 3, 10, 11, 6, 7, 14, 15);
  const v8 u4 = __builtin_shufflevector(t4, t6, 0, 1, 8, 9, 4, 5, 12, 13);
  const v8 u5 = __builtin_shufflevector(t4, t6, 2, 3, 10, 11, 6, 7, 14, 15);
  const v8 u6 = __builtin_shufflevector(t5, t7, 0, 1, 8, 9, 4, 5, 12, 13);
  const v8 u7 = __builtin_shufflevector(t5, t7, 2, 3, 10, 11, 6, 7, 14, 15);
  r[0] = __builtin_shufflevector(u0, u4, 0, 1, 2, 3, 8, 9, 10, 11);
  r[4] = __builtin_shufflevector(u0, u4, 4, 5, 6, 7, 12, 13, 14, 15);
  r[1] = __builtin_shufflevector(u1, u5, 0, 1, 2, 3, 8, 9, 10, 11);
  r[5] = __builtin_shufflevector(u1, u5, 4, 5, 6, 7, 12, 13, 14, 15);
  r[2] = __builtin_shufflevector(u2, u6, 0, 1, 2, 3, 8, 9, 10, 11);
  r[6] = __builtin_shufflevector(u2, u6, 4, 5, 6, 7, 12, 13, 14, 15);
  r[3] = __builtin_shufflevector(u3, u7, 0, 1, 2, 3, 8, 9, 10, 11);
  r[7] = __builtin_shufflevector(u3, u7, 4, 5, 6, 7, 12, 13, 14, 15);
}

// x, y, z of 8 consecutive vertices of an (V,3) array.
struct Soa3 {
  v8 x, y, z;
};

// x, y, z of eight (x, y, z, -) vectors, by shuffles (scalar stores and a
// vector load of them would stall on store forwarding).
SK_INLINE Soa3 transpose3(const v4* c) {
  v4 x[2], y[2], z[2];
  for (int h = 0; h < 2; ++h) {
    const v4* q = c + 4 * h;
    const v4 t0 = __builtin_shufflevector(q[0], q[1], 0, 4, 1, 5);  // x0 x1 y0 y1
    const v4 t1 = __builtin_shufflevector(q[2], q[3], 0, 4, 1, 5);  // x2 x3 y2 y3
    const v4 t2 = __builtin_shufflevector(q[0], q[1], 2, 6, 2, 6);  // z0 z1
    const v4 t3 = __builtin_shufflevector(q[2], q[3], 2, 6, 2, 6);  // z2 z3
    x[h] = __builtin_shufflevector(t0, t1, 0, 1, 4, 5);
    y[h] = __builtin_shufflevector(t0, t1, 2, 3, 6, 7);
    z[h] = __builtin_shufflevector(t2, t3, 0, 1, 4, 5);
  }
  return {__builtin_shufflevector(x[0], x[1], 0, 1, 2, 3, 4, 5, 6, 7),
          __builtin_shufflevector(y[0], y[1], 0, 1, 2, 3, 4, 5, 6, 7),
          __builtin_shufflevector(z[0], z[1], 0, 1, 2, 3, 4, 5, 6, 7)};
}

// x, y, z of 8 vertices from six 16-byte loads (the second three into the
// upper halves) and five in-lane shuffles (vshufps); any two-input shuffle
// across the halves would be a permute and a blend per output register.
// Pure data movement: the same values as 24 scalar loads.
SK_INLINE v8 load_halves(const float* lo, const float* hi) {
  v4 a, b;
  __builtin_memcpy(&a, lo, sizeof a);
  __builtin_memcpy(&b, hi, sizeof b);
  return __builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7);
}

SK_INLINE Soa3 load_soa(const float* p) {
  const v8 m03 = load_halves(p, p + 12);      // x0 y0 z0 x1 | x4 y4 z4 x5
  const v8 m14 = load_halves(p + 4, p + 16);  // y1 z1 x2 y2 | y5 z5 x6 y6
  const v8 m25 = load_halves(p + 8, p + 20);  // z2 x3 y3 z3 | z6 x7 y7 z7
  const v8 xy = __builtin_shufflevector(m14, m25, 2, 3, 9, 10, 6, 7, 13, 14);  // x2 y2 x3 y3
  const v8 yz = __builtin_shufflevector(m03, m14, 1, 2, 8, 9, 5, 6, 12, 13);   // y0 z0 y1 z1
  return {__builtin_shufflevector(m03, xy, 0, 3, 8, 10, 4, 7, 12, 14),
          __builtin_shufflevector(yz, xy, 0, 2, 9, 11, 4, 6, 13, 15),
          __builtin_shufflevector(yz, m25, 1, 3, 8, 11, 5, 7, 12, 15)};
}

// The inverse of load_soa: five in-lane shuffles to the three registers
// x0 y0 z0 x1 | x4 y4 z4 x5, y1 z1 x2 y2 | ..., z2 x3 y3 z3 | ..., then
// six 16-byte stores (kStream: streaming stores, p 16-byte aligned), or
// three 32-byte ones after three half swaps.
template <bool kStream = false>
SK_INLINE void store_soa(float* p, const Soa3& s) {
  const v8 rxy = __builtin_shufflevector(s.x, s.y, 0, 2, 8, 10, 4, 6, 12, 14);  // x0 x2 y0 y2
  const v8 ryz = __builtin_shufflevector(s.y, s.z, 1, 3, 9, 11, 5, 7, 13, 15);  // y1 y3 z1 z3
  const v8 rzx = __builtin_shufflevector(s.z, s.x, 0, 2, 9, 11, 4, 6, 13, 15);  // z0 z2 x1 x3
  const v8 r03 = __builtin_shufflevector(rxy, rzx, 0, 2, 8, 10, 4, 6, 12, 14);
  const v8 r14 = __builtin_shufflevector(ryz, rxy, 0, 2, 9, 11, 4, 6, 13, 15);
  const v8 r25 = __builtin_shufflevector(rzx, ryz, 1, 3, 9, 11, 5, 7, 13, 15);
  if constexpr (kStream) {
    stream4(p, lo4(r03));
    stream4(p + 4, lo4(r14));
    stream4(p + 8, lo4(r25));
    stream4(p + 12, hi4(r03));
    stream4(p + 16, hi4(r14));
    stream4(p + 20, hi4(r25));
  } else {
    const v8 a = __builtin_shufflevector(r03, r14, 0, 1, 2, 3, 8, 9, 10, 11);
    const v8 b = __builtin_shufflevector(r25, r03, 0, 1, 2, 3, 12, 13, 14, 15);
    const v8 c = __builtin_shufflevector(r14, r25, 4, 5, 6, 7, 12, 13, 14, 15);
    __builtin_memcpy(p, &a, sizeof a);
    __builtin_memcpy(p + 8, &b, sizeof b);
    __builtin_memcpy(p + 16, &c, sizeof c);
  }
}

// R(q) a for 8 non-unit quaternions (w, u) with s = 1/|q|^2:
// a + s (w t + u x t), t = 2 u x a.
SK_INLINE Soa3 rotate8(v8 w, const Soa3& u, v8 s, const Soa3& a) {
  const v8 tx = 2.0f * (u.y * a.z - u.z * a.y);
  const v8 ty = 2.0f * (u.z * a.x - u.x * a.z);
  const v8 tz = 2.0f * (u.x * a.y - u.y * a.x);
  return {a.x + s * (w * tx + (u.y * tz - u.z * ty)), a.y + s * (w * ty + (u.z * tx - u.x * tz)),
          a.z + s * (w * tz + (u.x * ty - u.y * tx))};
}

// Lane-wise square root (correctly rounded, as sqrtss: the same bits as the
// scalar path's).
SK_INLINE v8 sqrt8(v8 x) {
#if defined(__AVX__)
  return __builtin_ia32_sqrtps256(x);
#elif !defined(__SSE__)
  for (int i = 0; i < 8; ++i) x[i] = __builtin_sqrtf(x[i]);
  return x;
#else
  const v4 lo = __builtin_ia32_sqrtps(__builtin_shufflevector(x, x, 0, 1, 2, 3));
  const v4 hi = __builtin_ia32_sqrtps(__builtin_shufflevector(x, x, 4, 5, 6, 7));
  return __builtin_shufflevector(lo, hi, 0, 1, 2, 3, 4, 5, 6, 7);
#endif
}

// As store_unit, one vertex per lane: a degenerate vector stays zero.
SK_INLINE Soa3 unit8(const Soa3& a) {
  const v8 len2 = a.x * a.x + a.y * a.y + a.z * a.z;
  const v8i nonzero = len2 > 0.0f;
  const v8 inv = (v8)((v8i)(1.0f / sqrt8(len2)) & nonzero);
  return {a.x * inv, a.y * inv, a.z * inv};
}

SK_INLINE Soa3 cross8(const Soa3& a, const Soa3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// The linear map with columns c0, c1, c2 applied to t, one vertex per lane.
SK_INLINE Soa3 linear8(const Soa3& c0, const Soa3& c1, const Soa3& c2, const Soa3& t) {
  return {c0.x * t.x + c1.x * t.y + c2.x * t.z, c0.y * t.x + c1.y * t.y + c2.y * t.z,
          c0.z * t.x + c1.z * t.y + c2.z * t.z};
}

// Its cofactor matrix (columns c1 x c2, c2 x c0, c0 x c1) applied to n: the
// normal's direction under the map, unnormalized.
SK_INLINE Soa3 cofactor8(const Soa3& c0, const Soa3& c1, const Soa3& c2, const Soa3& n) {
  return linear8(cross8(c1, c2), cross8(c2, c0), cross8(c0, c1), n);
}

SK_INLINE Soa3 sub(const Soa3& a, const Soa3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
SK_INLINE Soa3 add(const Soa3& a, const Soa3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }

enum class Dq { kRigid, kScaled, kPivot };

// Pivot mode's blend: as blend_dq, with each bone's dual part moved so that
// its rigid map takes the vertex a (DQ space) where the bone's scale takes
// p: d_k += 1/2 q_k (0, S_k p - a).
template <class Idx>
SK_INLINE v8 blend_dq_pivot(const SkinningJob& job, const Idx* bones, const float* weights,
                            int32_t k, const float* p, v4 a) {
  const v8 pivot = load8(job.dq_palette[bones[0]]);
  v8 acc = {0, 0, 0, 0, 0, 0, 0, 0};
  for (int32_t j = 0; j < k; ++j) {
    v8 q = load8(job.dq_palette[bones[j]]);
    const v8 prod = q * pivot;
    const float dot = prod[0] + prod[1] + prod[2] + prod[3];
    const v4 t = (point(to_mat(job.scale_palette[bones[j]]), p) - a) * 0.5f;
    const float qw = q[0], qx = q[1], qy = q[2], qz = q[3];
    // (qw, qv) (0, t) = (-qv.t, qw t + qv x t)
    q[4] += -(qx * t[0] + qy * t[1] + qz * t[2]);
    q[5] += qw * t[0] + qy * t[2] - qz * t[1];
    q[6] += qw * t[1] + qz * t[0] - qx * t[2];
    q[7] += qw * t[2] + qx * t[1] - qy * t[0];
    acc += q * __builtin_copysignf(weights[j], dot);
  }
  return acc;
}

SK_INLINE Mat linear_only(Mat m) {
  m.c3 = v4{0, 0, 0, 0};
  return m;
}

// DQS map of one vertex, object space.
template <Dq kMode, class Idx>
SK_INLINE Mat dqs_matrix(const SkinningJob& job, const Idx* bones, const float* weights,
                         int32_t k, const float* p) {
  if constexpr (kMode == Dq::kPivot) {
    const Mat pre = to_mat(job.pre), post = to_mat(job.post);
    const v4 a = point(pre, p);
    const Mat rigid = dq_affine(blend_dq_pivot(job, bones, weights, k, p, a));
    // Linear part P R S (normals and tangents); translation such that the
    // map takes p exactly where the pivoted blend puts it.
    Mat m = linear_only(compose(post, compose(rigid, blend(job.scale_palette, bones, weights, k))));
    const v4 out = point(post, point(rigid, a));
    m.c3 = out - linear(m, load3(p));
    return m;
  } else {
    const Mat rigid = dq_affine(blend_dq(job, bones, weights, k));
    if constexpr (kMode == Dq::kRigid) {
      return rigid;
    } else {
      const Mat scale = blend(job.scale_palette, bones, weights, k);
      return compose(to_mat(job.post), compose(rigid, scale));
    }
  }
}

// COR map of one vertex, object space: p -> P (R S (p - c) + L c).
template <bool kScaled, class Idx>
SK_INLINE Mat cor_matrix(const SkinningJob& job, const Idx* bones, const float* weights,
                         int32_t k, const float* center) {
  Mat lin;
  rotation_of(blend_dq(job, bones, weights, k), lin);
  lin.c3 = v4{0, 0, 0, 0};
  if constexpr (kScaled) lin = linear_only(compose(lin, blend(job.scale_palette, bones, weights, k)));
  const Mat full = blend(kScaled ? job.cor_palette : job.lbs_palette, bones, weights, k);
  const v4 c = load3(center);
  lin.c3 = point(full, c) - linear(lin, c);
  if constexpr (!kScaled) return lin;
  return compose(to_mat(job.post), lin);
}

template <Kernel kKernel, class Idx>
SK_INLINE Mat vertex_matrix(const SkinningJob& job, int64_t v, const Idx* bones,
                            const float* weights, int32_t k) {
  const float* p = job.rest_positions + 3 * v;
  if constexpr (kKernel == Kernel::kLBS) {
    return blend(job.lbs_palette, bones, weights, k);
  } else if constexpr (kKernel == Kernel::kDQSRigid) {
    return dqs_matrix<Dq::kRigid>(job, bones, weights, k, p);
  } else if constexpr (kKernel == Kernel::kDQSScaled) {
    return dqs_matrix<Dq::kScaled>(job, bones, weights, k, p);
  } else if constexpr (kKernel == Kernel::kDQSPivot) {
    return dqs_matrix<Dq::kPivot>(job, bones, weights, k, p);
  } else if constexpr (kKernel == Kernel::kCORRigid || kKernel == Kernel::kCORScaled) {
    return cor_matrix<kKernel == Kernel::kCORScaled>(job, bones, weights, k, job.centers + 3 * v);
  } else {
    constexpr Dq mode = kKernel == Kernel::kBlendRigid    ? Dq::kRigid
                        : kKernel == Kernel::kBlendScaled ? Dq::kScaled
                                                          : Dq::kPivot;
    const Mat a = blend(job.lbs_palette, bones, weights, k);
    const Mat b = dqs_matrix<mode>(job, bones, weights, k, p);
    const float f = job.blend_factors[v];
    return {a.c0 + (b.c0 - a.c0) * f, a.c1 + (b.c1 - a.c1) * f, a.c2 + (b.c2 - a.c2) * f,
            a.c3 + (b.c3 - a.c3) * f};
  }
}

template <Kernel kKernel, bool kNormals, bool kTangents, bool kOffsets, class Idx, int kK>
void run_range(const SkinningJob& shared_job, int64_t begin, int64_t end) {
  // A copy the stores cannot alias (the outputs are written through memcpy,
  // which may alias anything): its fields stay in registers instead of
  // being reloaded for every vertex.
  const SkinningJob job = shared_job;
  // kK > 0: the count of influences fixed at compile time (loops unrolled).
  const int32_t k = kK > 0 ? kK : job.influences_per_vertex;
  for (int64_t v = begin; v < end; ++v) {
    const size_t i3 = 3 * static_cast<size_t>(v);
    prefetch_out(job.out_positions, v, end);
    if (kNormals) prefetch_out(job.out_normals, v, end);
    const Idx* bones = bones_of<Idx>(job) + static_cast<size_t>(v) * k;
    const float* weights = job.weights + static_cast<size_t>(v) * k;
    const v4 p = load3(job.rest_positions + i3);
    v4 out;
    if constexpr (kKernel == Kernel::kDQSRigid || kKernel == Kernel::kCORRigid) {
      // Rigid blends in quaternion form: no matrix is built.
      const v8 dq = blend_dq(job, bones, weights, k);
      const QuatForm q = quat_form(lo4(dq));
      if constexpr (kKernel == Kernel::kDQSRigid) {
        out = rotate(q, p) + translation(q, hi4(dq));
      } else {
        const v4 c = load3(job.centers + i3);
        out = rotate(q, p - c) + point(blend(job.lbs_palette, bones, weights, k), c);
      }
      // The rest normals are unit (made so at bind time) and the rotation is
      // normalized (q.s): rotated, they stay unit to rounding.
      if (kNormals) store3(job.out_normals + i3, rotate(q, load3(job.rest_normals + i3)));
      if (kTangents) store_unit(job.out_tangents + i3, rotate(q, load3(job.rest_tangents + i3)));
    } else {
      const Mat m = vertex_matrix<kKernel>(job, v, bones, weights, k);
      out = point(m, job.rest_positions + i3);  // broadcasts from memory
      if (kNormals) store_unit(job.out_normals + i3, cofactor(m, job.rest_normals + i3));
      if (kTangents) store_unit(job.out_tangents + i3, linear(m, load3(job.rest_tangents + i3)));
    }
    if (kOffsets) out -= p;
    store3(job.out_positions + i3, out);
  }
}

// The rigid kernels (DQS, COR, BLEND), 8 vertices per step; the caller
// finishes the last (end - begin) % 8 with run_range. Returns where it
// stopped. BLEND mixes the LBS and DQS images of the position (the same as
// applying the mixed map), and builds the mixed linear map only for normals
// and tangents.
// kSigned: job.signed_dq is set (decided once per block, not per vertex).
template <Kernel kKernel, bool kNormals, bool kTangents, bool kOffsets, class Idx, int kK,
          bool kStream, bool kSigned>
int64_t run_rigid8(const SkinningJob& shared_job, int64_t begin, int64_t end) {
  // Only positions stream (stream_outputs): normals and tangents are plain.
  static_assert(!(kStream && (kNormals || kTangents)));
  // A copy the stores cannot alias (the outputs are written through memcpy,
  // which may alias anything): its fields stay in registers instead of
  // being reloaded for every vertex.
  const SkinningJob job = shared_job;
  constexpr bool kBlend = kKernel == Kernel::kBlendRigid;
  constexpr bool kLinear = kBlend && (kNormals || kTangents);
  // kK > 0: the count of influences fixed at compile time (loops unrolled).
  const int32_t k = kK > 0 ? kK : job.influences_per_vertex;
  int64_t v = begin;
  for (; v + 8 <= end; v += 8) {
    if (!kStream) prefetch_out(job.out_positions, v, end);
    if (kNormals) prefetch_out(job.out_normals, v, end);
    v8 q[8];
    // COR: the LBS image of each vertex's center; BLEND: of its position.
    v4 mc[8];
    // BLEND with normals or tangents: each vertex's LBS map, columns 0-1 and
    // 2-3, transposed below (as run_lbs8).
    v8 lo[kLinear ? 8 : 1], hi[kLinear ? 8 : 1];
    // Unrolled (GCC keeps the loop otherwise): constant offsets instead of
    // a counter and pointer updates per vertex, and the eight blends'
    // loads in flight together. 131k vertices, 1 thread: COR 0.92 -> 0.82 ms.
#pragma GCC unroll 8
    for (int i = 0; i < 8; ++i) {
      const size_t vi = static_cast<size_t>(v + i);
      const Idx* bones = bones_of<Idx>(job) + vi * k;
      const float* weights = job.weights + vi * k;
      if constexpr (kSigned && (kKernel == Kernel::kCORRigid || kBlend)) {
        v8 l, h;
        blend_signed_dq_and_lbs(job, bones, weights, k, q[i], l, h);
        if constexpr (kLinear) {
          lo[i] = l;
          hi[i] = h;
        } else {
          mc[i] = point(mat_of_halves(l, h), (kBlend ? job.rest_positions : job.centers) + 3 * vi);
        }
        continue;
      }
      q[i] = kSigned ? blend_signed_dq(job, bones, weights, k)
                     : blend_dq<kK == 0>(job, bones, weights, k);
      if constexpr (kLinear) {
        blend_rows(job.lbs_palette, bones, weights, k, lo[i], hi[i]);
      } else if constexpr (kKernel == Kernel::kCORRigid || kBlend) {
        const Mat a = blend(job.lbs_palette, bones, weights, k);
        mc[i] = point(a, (kBlend ? job.rest_positions : job.centers) + 3 * vi);
      }
    }
    transpose8(q);  // q[c] = component c of the 8 blends
    const v8 w = q[0];
    const Soa3 u{q[1], q[2], q[3]};
    const v8 s = 1.0f / (w * w + u.x * u.x + u.y * u.y + u.z * u.z);
    const size_t i3 = 3 * static_cast<size_t>(v);
    const Soa3 p = load_soa(job.rest_positions + i3);
    Soa3 out, moved;
    Soa3 a0{}, a1{}, a2{};  // BLEND, kLinear: the LBS linear part by columns
    if constexpr (kLinear) {
      transpose8(lo);
      transpose8(hi);
      a0 = {lo[0], lo[1], lo[2]};
      a1 = {lo[4], lo[5], lo[6]};
      a2 = {hi[0], hi[1], hi[2]};
      moved = {a0.x * p.x + a1.x * p.y + a2.x * p.z + hi[4],
               a0.y * p.x + a1.y * p.y + a2.y * p.z + hi[5],
               a0.z * p.x + a1.z * p.y + a2.z * p.z + hi[6]};
    } else if constexpr (kKernel == Kernel::kCORRigid || kBlend) {
      moved = transpose3(mc);
    }
    if constexpr (kKernel == Kernel::kDQSRigid || kBlend) {
      // Translation 2 s (w du - dw u + u x du).
      const v8 dw = q[4];
      const Soa3 du{q[5], q[6], q[7]};
      const Soa3 t{2.0f * s * (w * du.x - dw * u.x + (u.y * du.z - u.z * du.y)),
                   2.0f * s * (w * du.y - dw * u.y + (u.z * du.x - u.x * du.z)),
                   2.0f * s * (w * du.z - dw * u.z + (u.x * du.y - u.y * du.x))};
      out = add(rotate8(w, u, s, p), t);
    } else {
      const Soa3 c = load_soa(job.centers + i3);
      out = add(rotate8(w, u, s, sub(p, c)), moved);
    }
    v8 f{};
    if constexpr (kBlend) {
      __builtin_memcpy(&f, job.blend_factors + v, sizeof f);
      out = {moved.x + (out.x - moved.x) * f, moved.y + (out.y - moved.y) * f,
             moved.z + (out.z - moved.z) * f};
    }
    if (kOffsets) out = sub(out, p);
    store_soa<kStream>(job.out_positions + i3, out);
    if constexpr (kLinear) {
      // Columns of the mixed linear map A + f (R - A), R the rotation of q.
      const v8 ww = w * w, xx = u.x * u.x, yy = u.y * u.y, zz = u.z * u.z;
      const v8 xy = u.x * u.y, xz = u.x * u.z, yz = u.y * u.z;
      const v8 wx = w * u.x, wy = w * u.y, wz = w * u.z;
      const v8 r[9] = {(ww + xx - yy - zz) * s, 2.0f * (xy + wz) * s, 2.0f * (xz - wy) * s,
                       2.0f * (xy - wz) * s,   (ww - xx + yy - zz) * s, 2.0f * (yz + wx) * s,
                       2.0f * (xz + wy) * s,   2.0f * (yz - wx) * s,   (ww - xx - yy + zz) * s};
      const v8 lin[9] = {a0.x, a0.y, a0.z, a1.x, a1.y, a1.z, a2.x, a2.y, a2.z};
      v8 m[9];
      for (int j = 0; j < 9; ++j) m[j] = lin[j] + (r[j] - lin[j]) * f;
      const Soa3 c0{m[0], m[1], m[2]}, c1{m[3], m[4], m[5]}, c2{m[6], m[7], m[8]};
      if (kNormals)
        store_soa(job.out_normals + i3,
                  unit8(cofactor8(c0, c1, c2, load_soa(job.rest_normals + i3))));
      if (kTangents)
        store_soa(job.out_tangents + i3,
                  unit8(linear8(c0, c1, c2, load_soa(job.rest_tangents + i3))));
    } else {
      if (kNormals)
        // Unit rest normals, rotated (as run_range's).
        store_soa(job.out_normals + i3, rotate8(w, u, s, load_soa(job.rest_normals + i3)));
      if (kTangents)
        store_soa(job.out_tangents + i3, unit8(rotate8(w, u, s, load_soa(job.rest_tangents + i3))));
    }
  }
  return v;
}

// LBS with normals or tangents, 8 vertices per step: the blends per vertex
// (contiguous palette rows), then the 8 maps transposed so that positions,
// cofactor normals, tangents and their normalization run one vertex per
// lane (the same operations, in the same order, as run_range's).
template <bool kNormals, bool kTangents, bool kOffsets, class Idx, int kK>
int64_t run_lbs8(const SkinningJob& shared_job, int64_t begin, int64_t end) {
  // A copy the stores cannot alias (the outputs are written through memcpy,
  // which may alias anything): its fields stay in registers instead of
  // being reloaded for every vertex.
  const SkinningJob job = shared_job;
  // kK > 0: the count of influences fixed at compile time (loops unrolled).
  const int32_t k = kK > 0 ? kK : job.influences_per_vertex;
  int64_t v = begin;
  for (; v + 8 <= end; v += 8) {
    prefetch_out(job.out_positions, v, end);
    if (kNormals) prefetch_out(job.out_normals, v, end);
    v8 lo[8], hi[8];  // per vertex: columns 0-1, columns 2-3
#pragma GCC unroll 8
    for (int i = 0; i < 8; ++i) {
      const size_t vi = static_cast<size_t>(v + i);
      blend_rows(job.lbs_palette, bones_of<Idx>(job) + vi * k, job.weights + vi * k, k, lo[i],
                 hi[i]);
    }
    transpose8(lo);  // lo[0..2]: column 0, lo[4..6]: column 1
    transpose8(hi);  // hi[0..2]: column 2, hi[4..6]: translation
    const Soa3 c0{lo[0], lo[1], lo[2]}, c1{lo[4], lo[5], lo[6]};
    const Soa3 c2{hi[0], hi[1], hi[2]}, c3{hi[4], hi[5], hi[6]};
    const size_t i3 = 3 * static_cast<size_t>(v);
    const Soa3 p = load_soa(job.rest_positions + i3);
    Soa3 out{c0.x * p.x + c1.x * p.y + c2.x * p.z + c3.x, c0.y * p.x + c1.y * p.y + c2.y * p.z + c3.y,
             c0.z * p.x + c1.z * p.y + c2.z * p.z + c3.z};
    if (kOffsets) out = sub(out, p);
    store_soa(job.out_positions + i3, out);
    if (kNormals)
      store_soa(job.out_normals + i3, unit8(cofactor8(c0, c1, c2, load_soa(job.rest_normals + i3))));
    if (kTangents)
      store_soa(job.out_tangents + i3, unit8(linear8(c0, c1, c2, load_soa(job.rest_tangents + i3))));
  }
  return v;
}

// LBS positions, streaming stores: as run_range, 4 vertices per store.
template <bool kOffsets, class Idx, int kK>
int64_t run_lbs4(const SkinningJob& shared_job, int64_t begin, int64_t end) {
  // A copy the stores cannot alias (the outputs are written through memcpy,
  // which may alias anything): its fields stay in registers instead of
  // being reloaded for every vertex.
  const SkinningJob job = shared_job;
  // kK > 0: the count of influences fixed at compile time (loops unrolled).
  const int32_t k = kK > 0 ? kK : job.influences_per_vertex;
  int64_t v = begin;
  for (; v + 4 <= end; v += 4) {
    v4 out[4];
#pragma GCC unroll 4
    for (int i = 0; i < 4; ++i) {
      const size_t vi = static_cast<size_t>(v + i);
      const Mat m = blend(job.lbs_palette, bones_of<Idx>(job) + vi * k, job.weights + vi * k, k);
      const float* p = job.rest_positions + 3 * vi;
      out[i] = point(m, p);
      if (kOffsets) out[i] -= load3(p);
    }
    stream3x4(job.out_positions + 3 * static_cast<size_t>(v), out[0], out[1], out[2], out[3]);
  }
  return v;
}

// kStream: the whole steps with streaming stores, the rest (fewer than 8
// vertices) with plain ones.
template <Kernel kKernel, bool kNormals, bool kTangents, bool kOffsets, class Idx, int kK = 0,
          bool kStream = false>
void run_block(const SkinningJob& job, int64_t begin, int64_t end) {
  if constexpr (kKernel == Kernel::kDQSRigid || kKernel == Kernel::kCORRigid ||
                kKernel == Kernel::kBlendRigid) {
    // The unrolled steps (four influences) get the signed entries' path as
    // its own loop; the general ones test job.signed_dq per vertex.
    constexpr auto steps = run_rigid8<kKernel, kNormals, kTangents, kOffsets, Idx, kK, kStream,
                                      false>;
    if constexpr (kK > 0) {
      constexpr auto signed_steps = run_rigid8<kKernel, kNormals, kTangents, kOffsets, Idx, kK,
                                               kStream, true>;
      begin = job.signed_dq ? signed_steps(job, begin, end) : steps(job, begin, end);
    } else {
      begin = steps(job, begin, end);
    }
  }
  if constexpr (kKernel == Kernel::kLBS && (kNormals || kTangents))
    begin = run_lbs8<kNormals, kTangents, kOffsets, Idx, kK>(job, begin, end);
  if constexpr (kKernel == Kernel::kLBS && !kNormals && !kTangents && kStream)
    begin = run_lbs4<kOffsets, Idx, kK>(job, begin, end);
  run_range<kKernel, kNormals, kTangents, kOffsets, Idx, kK>(job, begin, end);
  if constexpr (kStream) stream_fence();
}

template <Kernel kKernel, class Idx>
void run_kernel_idx(const SkinningJob& job, int64_t begin, int64_t end) {
  const bool normals = job.out_normals && job.rest_normals;
  const bool tangents = job.out_tangents && job.rest_tangents;
  const int sel = (normals ? 4 : 0) | (tangents ? 2 : 0) | (job.output_offsets ? 1 : 0);
  // Positions far larger than the caches (of the kernels with whole-step
  // paths; not with normals or tangents, see stream_outputs): streaming
  // stores.
  constexpr bool kSteps = kKernel == Kernel::kLBS || kKernel == Kernel::kDQSRigid ||
                          kKernel == Kernel::kCORRigid || kKernel == Kernel::kBlendRigid;
  if constexpr (kSteps) {
    if (job.stream_outputs && sel == 0) {
      if (job.influences_per_vertex == 4)
        return run_block<kKernel, false, false, false, Idx, 4, true>(job, begin, end);
      return run_block<kKernel, false, false, false, Idx, 0, true>(job, begin, end);
    }
  }
  // Four influences (the game-engine and Blender-export norm), positions
  // with or without normals: the loops over influences unrolled. The same
  // operations in the same order as the general loop: the same bits.
  if (job.influences_per_vertex == 4 && (sel == 0 || sel == 4))
    return sel == 0 ? run_block<kKernel, false, false, false, Idx, 4>(job, begin, end)
                    : run_block<kKernel, true, false, false, Idx, 4>(job, begin, end);
  switch (sel) {
    case 0: return run_block<kKernel, false, false, false, Idx>(job, begin, end);
    case 1: return run_block<kKernel, false, false, true, Idx>(job, begin, end);
    case 2: return run_block<kKernel, false, true, false, Idx>(job, begin, end);
    case 3: return run_block<kKernel, false, true, true, Idx>(job, begin, end);
    case 4: return run_block<kKernel, true, false, false, Idx>(job, begin, end);
    case 5: return run_block<kKernel, true, false, true, Idx>(job, begin, end);
    case 6: return run_block<kKernel, true, true, false, Idx>(job, begin, end);
    default: return run_block<kKernel, true, true, true, Idx>(job, begin, end);
  }
}

// The bone slots as the job gives them: 1, 2 or 4 bytes each.
template <Kernel kKernel>
void run_kernel(const SkinningJob& job, int64_t begin, int64_t end) {
  if (job.bones_u8) return run_kernel_idx<kKernel, uint8_t>(job, begin, end);
  if (job.bones_u16) return run_kernel_idx<kKernel, uint16_t>(job, begin, end);
  run_kernel_idx<kKernel, int32_t>(job, begin, end);
}

// Each vertex's map as a row-major 3x4 (for inverting the skinning: the
// pose-space correctives), instead of the deformed positions.
template <Kernel kKernel>
void run_matrices(const SkinningJob& job, int64_t begin, int64_t end) {
  const int32_t k = job.influences_per_vertex;
  for (int64_t v = begin; v < end; ++v) {
    const int32_t* bones = job.bones + static_cast<size_t>(v) * k;
    const float* weights = job.weights + static_cast<size_t>(v) * k;
    const Mat m = vertex_matrix<kKernel>(job, v, bones, weights, k);
    float* out = job.out_matrices + 12 * static_cast<size_t>(v);
    const v4* cols[4] = {&m.c0, &m.c1, &m.c2, &m.c3};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) out[4 * r + c] = (*cols[c])[r];
  }
}

#undef SK_INLINE

}  // namespace

void run_vertex_matrices(const SkinningJob& job, int64_t begin, int64_t end) {
  switch (job.kernel) {
    case Kernel::kLBS: return run_matrices<Kernel::kLBS>(job, begin, end);
    case Kernel::kDQSRigid: return run_matrices<Kernel::kDQSRigid>(job, begin, end);
    case Kernel::kDQSScaled: return run_matrices<Kernel::kDQSScaled>(job, begin, end);
    case Kernel::kDQSPivot: return run_matrices<Kernel::kDQSPivot>(job, begin, end);
    case Kernel::kCORRigid: return run_matrices<Kernel::kCORRigid>(job, begin, end);
    case Kernel::kCORScaled: return run_matrices<Kernel::kCORScaled>(job, begin, end);
    case Kernel::kBlendRigid: return run_matrices<Kernel::kBlendRigid>(job, begin, end);
    case Kernel::kBlendScaled: return run_matrices<Kernel::kBlendScaled>(job, begin, end);
    case Kernel::kBlendPivot: return run_matrices<Kernel::kBlendPivot>(job, begin, end);
  }
}

void run(const SkinningJob& job, int64_t begin, int64_t end) {
  switch (job.kernel) {
    case Kernel::kLBS: return run_kernel<Kernel::kLBS>(job, begin, end);
    case Kernel::kDQSRigid: return run_kernel<Kernel::kDQSRigid>(job, begin, end);
    case Kernel::kDQSScaled: return run_kernel<Kernel::kDQSScaled>(job, begin, end);
    case Kernel::kDQSPivot: return run_kernel<Kernel::kDQSPivot>(job, begin, end);
    case Kernel::kCORRigid: return run_kernel<Kernel::kCORRigid>(job, begin, end);
    case Kernel::kCORScaled: return run_kernel<Kernel::kCORScaled>(job, begin, end);
    case Kernel::kBlendRigid: return run_kernel<Kernel::kBlendRigid>(job, begin, end);
    case Kernel::kBlendScaled: return run_kernel<Kernel::kBlendScaled>(job, begin, end);
    case Kernel::kBlendPivot: return run_kernel<Kernel::kBlendPivot>(job, begin, end);
  }
}

}  // namespace SKINKIT_ISA_NS
}  // namespace skinkit
